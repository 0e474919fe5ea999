//! The point lines `shadec eval` reads: whitespace-separated numbers, one
//! group per input column, blank lines and `#` comments skipped.

use crate::interp::ShadingPoint;
use crate::kernels::Real;
use crate::kernels::vec::{V2, V3};

/// Which global a group of input columns sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    P,
    Po,
    N,
    Ng,
    Uv,
    T,
    B,
    I,
    Time,
    DPdx,
    DPdy,
    DUvdx,
    DUvdy,
}

impl Column {
    pub fn parse(name: &str) -> Option<Column> {
        Some(match name {
            "P" => Column::P,
            "Po" => Column::Po,
            "N" => Column::N,
            "Ng" => Column::Ng,
            "uv" => Column::Uv,
            "T" => Column::T,
            "B" => Column::B,
            "I" => Column::I,
            "time" => Column::Time,
            "dPdx" => Column::DPdx,
            "dPdy" => Column::DPdy,
            "duvdx" => Column::DUvdx,
            "duvdy" => Column::DUvdy,
            _ => return None,
        })
    }

    /// How many numbers the column takes.
    pub fn width(self) -> usize {
        match self {
            Column::Uv | Column::DUvdx | Column::DUvdy => 2,
            Column::Time => 1,
            _ => 3,
        }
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

/// Parses one input line: `Ok(None)` for a blank or comment line, else the
/// point whose globals `columns` set (the others keep their defaults).
pub fn parse_line<R: Real>(line: &str, columns: &[Column]) -> Result<Option<ShadingPoint<R>>, LineError> {
    let trimmed = line.trim();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return Ok(None);
    }
    let mut values = Vec::new();
    for f in trimmed.split_whitespace() {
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
    let r = |k: usize| R::from_f64(v[k]);
    let v3 = || V3::new(r(0), r(1), r(2));
    let v2 = || V2::new(r(0), r(1));
    match col {
        Column::P => {
            p.p = v3();
            p.po = v3();
        }
        Column::Po => p.po = v3(),
        Column::N => p.n = v3(),
        Column::Ng => p.ng = v3(),
        Column::Uv => p.uv = v2(),
        Column::T => p.t = v3(),
        Column::B => p.b = v3(),
        Column::I => p.i = v3(),
        Column::Time => p.time = r(0),
        Column::DPdx => p.dpdx = v3(),
        Column::DPdy => p.dpdy = v3(),
        Column::DUvdx => p.duvdx = v2(),
        Column::DUvdy => p.duvdy = v2(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines() {
        let cols = [Column::P, Column::Time];
        assert_eq!(parse_line::<f64>("  # a comment", &cols), Ok(None));
        assert_eq!(parse_line::<f64>(" \t ", &cols), Ok(None));
        let p = parse_line::<f64>("1 2 3 0.5", &cols).unwrap().unwrap();
        assert_eq!((p.p.x, p.p.y, p.p.z, p.po.z, p.time), (1.0, 2.0, 3.0, 3.0, 0.5));
        assert_eq!(parse_line::<f32>("1 2 3", &cols), Err(LineError::Count { expected: 4, found: 3 }));
        assert_eq!(parse_line::<f32>("1 2 x 4", &cols), Err(LineError::NotANumber("x".into())));
        assert_eq!(Column::parse("duvdy").map(Column::width), Some(2));
        assert_eq!(Column::parse("p"), None);
    }
}
