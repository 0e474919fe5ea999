//! Byte offsets and LSP positions (lines and UTF-16 code units).

use lsp_types::{Position, Range};

/// Line starts of one text, for converting between byte offsets and
/// positions. Offsets past the end or inside a character are clamped.
pub struct LineIndex<'t> {
    text: &'t str,
    starts: Vec<usize>,
}

impl<'t> LineIndex<'t> {
    pub fn new(text: &'t str) -> LineIndex<'t> {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { text, starts }
    }

    /// The position of a byte offset.
    pub fn position(&self, offset: usize) -> Position {
        let offset = floor_boundary(self.text, offset.min(self.text.len()));
        let line = self.starts.partition_point(|&s| s <= offset).saturating_sub(1);
        let start = self.starts[line];
        let col: usize = self.text[start..offset].chars().map(char::len_utf16).sum();
        Position { line: line as u32, character: col as u32 }
    }

    pub fn range(&self, start: usize, end: usize) -> Range {
        Range { start: self.position(start), end: self.position(end.max(start)) }
    }

    /// The byte offset of a position; a column past the end of its line
    /// gives the end of the line, a line past the end the end of the text.
    pub fn offset(&self, pos: Position) -> usize {
        let Some(&start) = self.starts.get(pos.line as usize) else { return self.text.len() };
        let end = self.starts.get(pos.line as usize + 1).map_or(self.text.len(), |&e| e - 1);
        let end = end.max(start);
        let mut units = 0usize;
        for (i, ch) in self.text[start..end].char_indices() {
            if units >= pos.character as usize {
                return start + i;
            }
            units += ch.len_utf16();
        }
        end
    }
}

fn floor_boundary(text: &str, mut offset: usize) -> usize {
    while offset > 0 && !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Applies one content change: `range` in positions of the current text,
/// or the whole text when there is none.
pub fn apply_change(text: &mut String, range: Option<Range>, new_text: &str) {
    match range {
        None => *text = new_text.to_string(),
        Some(range) => {
            let index = LineIndex::new(text);
            let start = index.offset(range.start);
            let end = index.offset(range.end).max(start);
            text.replace_range(start..end, new_text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_utf16_units() {
        let text = "ab\ncé😀d\n";
        let index = LineIndex::new(text);
        assert_eq!(index.position(0), Position { line: 0, character: 0 });
        assert_eq!(index.position(3), Position { line: 1, character: 0 });
        let d = text.find('d').unwrap();
        assert_eq!(index.position(d), Position { line: 1, character: 4 });
        assert_eq!(index.offset(Position { line: 1, character: 4 }), d);
        assert_eq!(index.offset(Position { line: 1, character: 99 }), text.len() - 1);
        assert_eq!(index.offset(Position { line: 9, character: 0 }), text.len());
        // Inside a character: clamped to its start.
        assert_eq!(index.position(d - 1).character, 2);
    }

    #[test]
    fn changes_apply_by_range() {
        let mut text = "float x = 1;\nfloat y = 2;\n".to_string();
        let r = Range { start: Position { line: 1, character: 6 }, end: Position { line: 1, character: 7 } };
        apply_change(&mut text, Some(r), "zz");
        assert_eq!(text, "float x = 1;\nfloat zz = 2;\n");
        apply_change(&mut text, None, "x");
        assert_eq!(text, "x");
    }
}
