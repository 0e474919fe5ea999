//! The point lines `shadec eval` reads: whitespace-separated numbers, one
//! group per input column; blank lines are skipped and `#` starts a
//! comment, also after the numbers.

use shade_ir::Global;

use crate::interp::ShadingPoint;
use crate::kernels::Real;

/// Which global a group of input columns sets: any global of the shading
/// point except the surface derivatives `dPdu` and `dPdv` (which the
/// renderer derives), named and sized as [`Global`] says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column(pub Global);

impl Column {
    pub fn parse(name: &str) -> Option<Column> {
        Global::from_name(name).filter(|g| !matches!(g, Global::DPdu | Global::DPdv)).map(Column)
    }

    /// Every column name, in the order of [`Global::ALL`].
    pub fn names() -> Vec<&'static str> {
        Global::ALL.iter().filter(|g| Column::parse(g.name()).is_some()).map(|g| g.name()).collect()
    }

    /// The name the language gives the global.
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// How many numbers the column takes.
    pub fn width(self) -> usize {
        self.0.ty().width()
    }
}

/// Why a line is not a point.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LineError {
    /// A field that does not parse as a number.
    NotANumber(String),
    /// The line has `found` numbers where the columns take `expected`.
    Count { expected: usize, found: usize },
}

impl LineError {
    /// The message `shadec eval` prints, naming the columns.
    pub fn message(&self, columns: &[Column]) -> String {
        match self {
            LineError::NotANumber(f) => format!("`{f}` is not a number"),
            LineError::Count { expected, found } => {
                let names: Vec<&str> = columns.iter().map(|c| c.name()).collect();
                format!("expected {expected} numbers ({}), found {found}", names.join(" "))
            }
        }
    }
}

/// The part of a line before its comment, trimmed.
pub fn data_of(line: &str) -> &str {
    line.split('#').next().unwrap_or("").trim()
}

/// Parses one input line: `Ok(None)` for a blank or comment line, else the
/// point whose globals `columns` set (the others keep their defaults).
pub fn parse_line<R: Real>(line: &str, columns: &[Column]) -> Result<Option<ShadingPoint<R>>, LineError> {
    let data = data_of(line);
    if data.is_empty() {
        return Ok(None);
    }
    let mut values = Vec::new();
    for f in data.split_whitespace() {
        match f.parse::<f64>() {
            Ok(v) => values.push(v),
            Err(_) => return Err(LineError::NotANumber(f.to_string())),
        }
    }
    let expected: usize = columns.iter().map(|c| c.width()).sum();
    if values.len() != expected {
        return Err(LineError::Count { expected, found: values.len() });
    }
    let mut point = ShadingPoint::default();
    let mut k = 0;
    for c in columns {
        set(&mut point, *c, &values[k..k + c.width()]);
        k += c.width();
    }
    Ok(Some(point))
}

fn set<R: Real>(p: &mut ShadingPoint<R>, col: Column, v: &[f64]) {
    for (c, x) in v.iter().enumerate().take(col.0.components()) {
        *p.component_mut(col.0, c) = R::from_f64(*x);
    }
    // A P column also sets Po (object space is world space for eval).
    if col.0 == Global::P {
        p.po = p.p;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines() {
        let cols = [Column(Global::P), Column(Global::Time)];
        assert_eq!(parse_line::<f64>("  # a comment", &cols), Ok(None));
        assert_eq!(parse_line::<f64>(" \t ", &cols), Ok(None));
        let p = parse_line::<f64>("1 2 3 0.5", &cols).unwrap().unwrap();
        assert_eq!((p.p.x, p.p.y, p.p.z, p.po.z, p.time), (1.0, 2.0, 3.0, 3.0, 0.5));
        let p = parse_line::<f64>("1 2 3 0.5 # after the numbers", &cols).unwrap().unwrap();
        assert_eq!(p.time, 0.5);
        assert_eq!(parse_line::<f32>("1 2 3", &cols), Err(LineError::Count { expected: 4, found: 3 }));
        assert_eq!(parse_line::<f32>("1 2 x 4", &cols), Err(LineError::NotANumber("x".into())));
        assert_eq!(Column::parse("duvdy").map(Column::width), Some(2));
        assert_eq!(Column::parse("p"), None);
        assert_eq!(Column::parse("dPdu"), None);
        assert_eq!(LineError::Count { expected: 4, found: 3 }.message(&cols), "expected 4 numbers (P time), found 3");
    }
}
