//! Parameter metadata: `[[ key = value, ... ]]` as written to the
//! [`ParamMeta`] the tree keeps, with a diagnostic for every key that is
//! unknown, repeated, of the wrong kind or unfit for the parameter's type,
//! for a range whose `min` exceeds its `max` or whose `step` is not
//! positive, and for a default outside the range.

use shade_diag::{Diagnostic, Span, suggest::did_you_mean};
use shade_ir::meta::{KEYS, MetaKind};
use shade_ir::{Constant, ParamInfo, ParamMeta, Type, Widget};
use shade_syntax::ast::{Meta, MetaValue, MetaValueKind, Param};

use crate::codes;

/// The metadata of `param` (of type `ty`, default `default` when it is a
/// constant written at `default_span`), with its problems in `out`.
pub(crate) fn check_param_meta(
    param: &Param,
    ty: Type,
    default: Option<(&Constant, Span)>,
    out: &mut Vec<Diagnostic>,
) -> ParamMeta {
    let mut m = check_written_meta(param, ty, default, out);
    if ty == Type::Wrap {
        // A wrap mode is a choice among the modes, in the order of their
        // run-time codes.
        m.choices = shade_ir::Wrap::ALL.iter().map(|w| w.name().to_string()).collect();
        m.widget = Some(Widget::Choice);
    }
    m
}

fn check_written_meta(
    param: &Param,
    ty: Type,
    default: Option<(&Constant, Span)>,
    out: &mut Vec<Diagnostic>,
) -> ParamMeta {
    let Some(meta) = &param.meta else { return ParamMeta::default() };
    let mut m = ParamMeta::default();
    // Where each key was given, for "first given here" and range messages.
    let mut seen: Vec<(&str, Span)> = Vec::new();
    for entry in &meta.entries {
        let key = entry.key.name.as_str();
        let Some(&(key, kind)) = KEYS.iter().find(|(k, _)| *k == key) else {
            let mut d = Diagnostic::error(codes::UNKNOWN_META_KEY, format!("unknown metadata key `{key}`"))
                .with_primary(entry.key.span, "not a metadata key");
            d = match did_you_mean(key, KEYS.iter().map(|(k, _)| *k)) {
                Some(best) => d.with_help(format!("did you mean `{best}`?")),
                None => d.with_help(format!("the keys are {}", key_list())),
            };
            out.push(d);
            continue;
        };
        if let Some(&(_, first)) = seen.iter().find(|(k, _)| *k == key) {
            out.push(
                Diagnostic::error(codes::DUPLICATE_META_KEY, format!("metadata key `{key}` is given twice"))
                    .with_primary(entry.key.span, "given again here")
                    .with_secondary(first, "first given here")
                    .with_help("keep one of them"),
            );
            continue;
        }
        seen.push((key, entry.value.span));
        let Some(value) = read_value(key, kind, &entry.value, out) else { continue };
        match (key, value) {
            ("label", Read::Text(s)) => m.label = Some(s),
            ("help", Read::Text(s)) => m.help = Some(s),
            ("units", Read::Text(s)) => m.units = Some(s),
            ("min", Read::Number(x)) => m.min = Some(x),
            ("max", Read::Number(x)) => m.max = Some(x),
            ("step", Read::Number(x)) => m.step = Some(x),
            ("widget", Read::Widget(w)) => m.widget = Some(w),
            ("choices", Read::List(v)) => m.choices = v,
            _ => {}
        }
    }
    let span_of = |key: &str| seen.iter().find(|(k, _)| *k == key).map(|&(_, s)| s);
    fits_type(&mut m, ty, &span_of, meta, out);
    if let (Some(lo), Some(hi)) = (m.min, m.max)
        && lo > hi
    {
        let (lo_span, hi_span) = (span_of("min"), span_of("max"));
        let mut d = Diagnostic::error(codes::INVALID_META_RANGE, format!("`min` ({lo}) is greater than `max` ({hi})"))
            .with_help(format!("swap them: `min = {hi}, max = {lo}`"));
        if let Some(s) = hi_span {
            d = d.with_primary(s, "less than `min`");
        }
        if let Some(s) = lo_span {
            d = d.with_secondary(s, "`min` is given here");
        }
        out.push(d);
        m.min = None;
        m.max = None;
    }
    if let Some(step) = m.step
        && step <= 0.0
    {
        let mut d = Diagnostic::error(codes::INVALID_META_RANGE, format!("`step` must be positive, found {step}"))
            .with_help("write the increment of one slider notch, as in `step = 0.1`");
        if let Some(s) = span_of("step") {
            d = d.with_primary(s, "not greater than 0");
        }
        out.push(d);
        m.step = None;
    }
    if m.widget.is_none() && !m.choices.is_empty() && ty == Type::Int {
        m.widget = Some(Widget::Choice);
    }
    if let Some((c, span)) = default
        && let Some(comps) = c.components()
        && let Some((i, v)) = m.out_of_range(&comps)
    {
        let which = if comps.len() > 1 { format!("component {i} of ") } else { String::new() };
        let range = declared_range(&m);
        let mut d = Diagnostic::error(
            codes::DEFAULT_OUT_OF_RANGE,
            format!("the default of `{}` is outside its range {range}", param.name.name),
        )
        .with_primary(span, format!("{which}the default is {v}"))
        .with_help(format!("give a default inside {range}, or widen the range"));
        for key in ["min", "max"] {
            if let Some(s) = span_of(key) {
                d = d.with_secondary(s, format!("`{key}` is given here"));
            }
        }
        out.push(d);
    }
    m
}

/// The range a value must lie in, as messages write it: `[min, max]`, or
/// `[0, n - 1]` for `n` choices.
fn declared_range(m: &ParamMeta) -> String {
    if m.min.is_none() && m.max.is_none() {
        format!("[0, {}]", m.choices.len().saturating_sub(1))
    } else {
        m.range_text()
    }
}

/// W0006: the warning for `value`, given to `param` by a scene or by
/// `--set`, when it lies outside the declared range (`None` inside it, or
/// when no range is declared). The caller adds the location it knows.
pub fn range_warning(param: &ParamInfo, value: &Constant) -> Option<Diagnostic> {
    let comps = value.components()?;
    let (i, v) = param.meta.out_of_range(&comps)?;
    let range = declared_range(&param.meta);
    let which = if comps.len() > 1 { format!("component {i} of ") } else { String::new() };
    Some(
        Diagnostic::warning(
            codes::VALUE_OUT_OF_RANGE,
            format!("{which}`{}` = {v} is outside its declared range {range}", param.name),
        )
        .with_help(format!("use a value inside {range}; the range is declared in the shader")),
    )
}

/// Reports metadata on a parameter of a plain function, where no host
/// sees it.
pub(crate) fn refuse_function_meta(param: &Param, function: &str, out: &mut Vec<Diagnostic>) {
    if let Some(meta) = &param.meta {
        out.push(
            Diagnostic::error(
                codes::META_ON_FUNCTION,
                format!("metadata on parameter `{}` of plain function `{function}`", param.name.name),
            )
            .with_primary(meta.span, "only surface parameters take metadata")
            .with_help("describe the surface's parameter instead, and document this one with `///`"),
        );
    }
}

enum Read {
    Text(String),
    Number(f64),
    Widget(Widget),
    List(Vec<String>),
}

fn key_list() -> String {
    KEYS.iter().map(|(k, _)| format!("`{k}`")).collect::<Vec<_>>().join(", ")
}

fn widget_list(ws: &[Widget]) -> String {
    ws.iter().map(|w| format!("`{}`", w.name())).collect::<Vec<_>>().join(", ")
}

fn found(v: &MetaValue) -> &'static str {
    match v.kind {
        MetaValueKind::Number(_) => "a number",
        MetaValueKind::Str(_) => "a string",
        MetaValueKind::Bool(_) => "a bool",
        MetaValueKind::Name(_) => "a name",
        MetaValueKind::List(_) => "a list",
        MetaValueKind::Error => "an error",
    }
}

fn example(key: &str, kind: MetaKind) -> String {
    match kind {
        MetaKind::Text => format!("{key} = \"...\""),
        MetaKind::Number => format!("{key} = 0.5"),
        MetaKind::Widget => format!("{key} = slider"),
        MetaKind::TextList => format!("{key} = [\"first\", \"second\"]"),
    }
}

fn read_value(key: &str, kind: MetaKind, v: &MetaValue, out: &mut Vec<Diagnostic>) -> Option<Read> {
    let wrong = |out: &mut Vec<Diagnostic>, v: &MetaValue| {
        let help = match (&v.kind, kind) {
            (MetaValueKind::Name(n), MetaKind::Text) => format!("write it as a string: `{key} = \"{n}\"`"),
            (MetaValueKind::Str(s), MetaKind::Number) if s.trim().parse::<f64>().is_ok() => {
                format!("write the number without quotes: `{key} = {}`", s.trim())
            }
            (MetaValueKind::Number(n), MetaKind::TextList) => format!("write each choice as a string, as in `\"{n}\"`"),
            _ => format!("write it as `{}`", example(key, kind)),
        };
        out.push(
            Diagnostic::error(codes::META_WRONG_TYPE, format!("`{key}` takes {}, found {}", kind.describe(), found(v)))
                .with_primary(v.span, format!("expected {}", kind.describe()))
                .with_help(help),
        );
        None
    };
    match (&v.kind, kind) {
        (MetaValueKind::Error, _) => None,
        (MetaValueKind::Str(s), MetaKind::Text) => Some(Read::Text(s.clone())),
        (MetaValueKind::Number(text), MetaKind::Number) => match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Some(Read::Number(x)),
            _ => {
                out.push(
                    Diagnostic::error(codes::META_WRONG_TYPE, format!("`{key}` = {text} is not a finite number"))
                        .with_primary(v.span, "too large for a float")
                        .with_help("write a number of at most 1.7e308 in magnitude"),
                );
                None
            }
        },
        (MetaValueKind::Name(name), MetaKind::Widget) => match Widget::from_name(name) {
            Some(w) => Some(Read::Widget(w)),
            None => {
                let mut d = Diagnostic::error(codes::META_WRONG_TYPE, format!("unknown widget `{name}`"))
                    .with_primary(v.span, "not a widget");
                d = match did_you_mean(name, Widget::ALL.iter().map(|w| w.name())) {
                    Some(best) => d.with_help(format!("did you mean `{best}`?")),
                    None => d.with_help(format!("the widgets are {}", widget_list(&Widget::ALL))),
                };
                out.push(d);
                None
            }
        },
        (MetaValueKind::List(items), MetaKind::TextList) => {
            let mut names = Vec::new();
            for item in items {
                match &item.kind {
                    MetaValueKind::Str(s) => names.push(s.clone()),
                    MetaValueKind::Error => return None,
                    _ => return wrong(out, item),
                }
            }
            Some(Read::List(names))
        }
        _ => wrong(out, v),
    }
}

/// Checks that every key given suits a parameter of type `ty`; keys that
/// do not are reported and dropped.
fn fits_type(
    m: &mut ParamMeta,
    ty: Type,
    span_of: &dyn Fn(&str) -> Option<Span>,
    meta: &Meta,
    out: &mut Vec<Diagnostic>,
) {
    let kw = ty.keyword();
    let numeric = matches!(ty, Type::Int | Type::Float | Type::Vec2 | Type::Vec3 | Type::Vec4 | Type::Color);
    let unfit = |out: &mut Vec<Diagnostic>, key: &str, help: String| {
        let span = span_of(key).unwrap_or(meta.span);
        out.push(
            Diagnostic::error(codes::META_UNFIT, format!("`{key}` does not apply to a `{kw}` parameter"))
                .with_primary(span, format!("given for a `{kw}`"))
                .with_help(help),
        );
    };
    if !numeric {
        for key in ["min", "max", "step"] {
            if span_of(key).is_some() {
                unfit(out, key, "a range applies to `int`, `float`, vector and `color` parameters; remove it".into());
            }
        }
        m.min = None;
        m.max = None;
        m.step = None;
    }
    if !m.choices.is_empty() && ty != Type::Int {
        unfit(out, "choices", "choices name the values 0, 1, 2, ... of an `int` parameter; remove them".into());
        m.choices.clear();
    }
    if let Some(w) = m.widget {
        if !w.fits(ty) {
            let fitting: Vec<Widget> = Widget::ALL.into_iter().filter(|w| w.fits(ty)).collect();
            let help = if fitting.is_empty() {
                format!("no widget edits a `{kw}`; remove `widget`")
            } else {
                format!(
                    "for a `{kw}`, write `widget = {}`",
                    fitting.iter().map(|w| w.name()).collect::<Vec<_>>().join("` or `widget = ")
                )
            };
            let span = span_of("widget").unwrap_or(meta.span);
            out.push(
                Diagnostic::error(codes::META_UNFIT, format!("a `{}` widget cannot edit a `{kw}` parameter", w.name()))
                    .with_primary(span, format!("edits {}", type_list(w.types())))
                    .with_help(help),
            );
            m.widget = None;
        } else if w == Widget::Choice && m.choices.is_empty() {
            let span = span_of("widget").unwrap_or(meta.span);
            out.push(
                Diagnostic::error(codes::META_UNFIT, "a `choice` widget needs `choices`")
                    .with_primary(span, "no names to choose among")
                    .with_help("name the values 0, 1, ...: `choices = [\"first\", \"second\"]`"),
            );
            m.widget = None;
        }
    }
}

fn type_list(tys: &[Type]) -> String {
    let names: Vec<String> = tys.iter().map(|t| format!("`{}`", t.keyword())).collect();
    match names.split_last() {
        Some((last, [])) => format!("{last} parameters"),
        Some((last, rest)) => format!("{} and {last} parameters", rest.join(", ")),
        None => "nothing".into(),
    }
}
