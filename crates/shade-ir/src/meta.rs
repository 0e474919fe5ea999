//! What a host or a user interface needs to know about a surface parameter
//! beyond its type and default: the metadata written in `[[ ... ]]` after
//! the parameter (docs/language.md, section 7) and its `///` comments.
//!
//! The checker fills a [`ParamMeta`] per parameter and texture slot
//! ([`crate::ParamInfo::meta`], [`crate::TextureInfo::meta`]); nothing in the
//! tree depends on it, so metadata never changes what a surface computes.

use serde::{Deserialize, Serialize};

use crate::types::Type;

/// The metadata of one parameter. Every field is optional; an empty
/// `ParamMeta` is a parameter without `[[ ... ]]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParamMeta {
    /// A short name for a user interface (`label = "Vein colour"`).
    pub label: Option<String>,
    /// A sentence or two on what the parameter does (`help = "..."`).
    pub help: Option<String>,
    /// The smallest meaningful value, for every component (`min = 0`).
    pub min: Option<f64>,
    /// The largest meaningful value, for every component (`max = 1`).
    pub max: Option<f64>,
    /// The increment of a slider or spinner (`step = 0.1`), positive.
    pub step: Option<f64>,
    /// How a user interface should edit it (`widget = slider`).
    pub widget: Option<Widget>,
    /// The unit of the value, as text (`units = "1/m"`).
    pub units: Option<String>,
    /// For `widget = choice` (an `int`): the names of the values 0, 1, 2, ...
    /// in order (`choices = ["flat", "ridged"]`).
    pub choices: Vec<String>,
}

impl ParamMeta {
    /// True when no metadata was written.
    pub fn is_empty(&self) -> bool {
        *self == ParamMeta::default()
    }

    /// The first component of `value` outside `[min, max]` (its index and
    /// value), if any. A choice is also out of range when it names no entry
    /// of `choices`.
    pub fn out_of_range(&self, value: &[f64]) -> Option<(usize, f64)> {
        let max = match (self.max, self.widget, self.choices.len()) {
            (Some(m), _, _) => Some(m),
            (None, Some(Widget::Choice), n) if n > 0 => Some((n - 1) as f64),
            _ => None,
        };
        let min = match (self.min, self.widget) {
            (None, Some(Widget::Choice)) if !self.choices.is_empty() => Some(0.0),
            (m, _) => m,
        };
        value.iter().copied().enumerate().find(|&(_, v)| min.is_some_and(|m| v < m) || max.is_some_and(|m| v > m))
    }

    /// `[min, max]` as written for a message: `[0, 1]`, `[0, ..]`, `[.., 4]`.
    pub fn range_text(&self) -> String {
        let show = |x: Option<f64>| x.map_or_else(|| "..".to_string(), |v| format!("{v}"));
        format!("[{}, {}]", show(self.min), show(self.max))
    }
}

/// How a user interface edits a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Widget {
    /// A slider between `min` and `max` (`int`, `float`).
    Slider,
    /// A number field per component (`int`, `float`, `vec2..4`, `color`).
    Number,
    /// A colour picker (`color`).
    Color,
    /// A check box (`bool`).
    Checkbox,
    /// One of the named `choices`, stored as its index (`int`).
    Choice,
    /// A file chooser for an image (`texture`).
    File,
}

impl Widget {
    pub const ALL: [Widget; 6] =
        [Widget::Slider, Widget::Number, Widget::Color, Widget::Checkbox, Widget::Choice, Widget::File];

    /// The name written in `widget = NAME`.
    pub fn name(self) -> &'static str {
        match self {
            Widget::Slider => "slider",
            Widget::Number => "number",
            Widget::Color => "color",
            Widget::Checkbox => "checkbox",
            Widget::Choice => "choice",
            Widget::File => "file",
        }
    }

    pub fn from_name(name: &str) -> Option<Widget> {
        Widget::ALL.into_iter().find(|w| w.name() == name)
    }

    /// The parameter types the widget can edit.
    pub fn types(self) -> &'static [Type] {
        match self {
            Widget::Slider => &[Type::Int, Type::Float],
            Widget::Number => &[Type::Int, Type::Float, Type::Vec2, Type::Vec3, Type::Vec4, Type::Color],
            Widget::Color => &[Type::Color],
            Widget::Checkbox => &[Type::Bool],
            Widget::Choice => &[Type::Int, Type::Wrap],
            Widget::File => &[Type::Texture],
        }
    }

    pub fn fits(self, ty: Type) -> bool {
        self.types().contains(&ty)
    }
}

/// The keys of `[[ ... ]]`, with the kind of value each takes, in the order
/// docs/language.md lists them.
pub const KEYS: [(&str, MetaKind); 8] = [
    ("label", MetaKind::Text),
    ("help", MetaKind::Text),
    ("min", MetaKind::Number),
    ("max", MetaKind::Number),
    ("step", MetaKind::Number),
    ("widget", MetaKind::Widget),
    ("units", MetaKind::Text),
    ("choices", MetaKind::TextList),
];

/// The kind of value a metadata key takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetaKind {
    /// A string literal.
    Text,
    /// A number literal, possibly negative.
    Number,
    /// One of the [`Widget`] names.
    Widget,
    /// A list of string literals: `["a", "b"]`.
    TextList,
}

impl MetaKind {
    /// How messages name it.
    pub fn describe(self) -> &'static str {
        match self {
            MetaKind::Text => "a string",
            MetaKind::Number => "a number",
            MetaKind::Widget => "a widget name",
            MetaKind::TextList => "a list of strings",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_checks_every_component() {
        let m = ParamMeta { min: Some(0.0), max: Some(1.0), ..ParamMeta::default() };
        assert_eq!(m.out_of_range(&[0.5, 1.0, 0.0]), None);
        assert_eq!(m.out_of_range(&[0.5, 1.5, -1.0]), Some((1, 1.5)));
        let c =
            ParamMeta { widget: Some(Widget::Choice), choices: vec!["a".into(), "b".into()], ..ParamMeta::default() };
        assert_eq!(c.out_of_range(&[1.0]), None);
        assert_eq!(c.out_of_range(&[2.0]), Some((0, 2.0)));
        assert_eq!(ParamMeta::default().out_of_range(&[1e30]), None);
        assert_eq!(m.range_text(), "[0, 1]");
    }

    #[test]
    fn widgets_round_trip_by_name() {
        for w in Widget::ALL {
            assert_eq!(Widget::from_name(w.name()), Some(w));
        }
        assert!(Widget::Color.fits(Type::Color) && !Widget::Color.fits(Type::Float));
    }
}
