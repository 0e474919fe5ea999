//! `shadec info`: what a host needs to know of a file's surfaces, from
//! `shade_info::describe` (the one description, also read by code
//! generators), as text or as JSON (docs/info.schema.json).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

use shade_info::{Info, Meta, ResourceInfo, SurfaceInfo};

pub const AFTER_HELP: &str = "\
Examples:
  shadec info examples/shaders/marble.shade
  shadec info examples/shaders/bricks.shade --surface bricks --format json

For each surface: its doc, parameters (language and WGSL types, uniform
offsets and sizes, defaults, metadata, docs), texture slots, the scene,
lights and projectors it reads, entry points, globals and built-ins.
The JSON's schema is docs/info.schema.json.";

/// Output format of `shadec info`.
#[derive(Clone, Copy, clap::ValueEnum, PartialEq, Eq)]
pub enum InfoFormat {
    /// readable text
    Human,
    /// one JSON document (docs/info.schema.json)
    Json,
}

pub fn run(path: &Path, surface: Option<&str>, format: InfoFormat, root: Option<&Path>, color: bool) -> ExitCode {
    let checked = match crate::load(path, root) {
        Ok(c) => c,
        Err(msg) => {
            eprintln!("error: {msg}");
            return ExitCode::from(2);
        }
    };
    eprint!("{}", shade_diag::render(&checked.diagnostics, &checked.sources, color));
    if checked.has_errors() {
        return ExitCode::from(1);
    }
    let names: Vec<&str> = checked.program.surfaces.iter().map(|s| s.name.as_str()).collect();
    if let Some(name) = surface
        && !names.contains(&name)
    {
        let mut msg = format!("error: no surface `{name}` in `{}`", path.display());
        if names.is_empty() {
            msg.push_str(" (it defines no surface that can be shaded on its own)");
        } else {
            msg.push_str(&format!(" (it has: {})", names.join(", ")));
            if let Some(best) = shade_diag::suggest::did_you_mean(name, names.iter().copied()) {
                msg.push_str(&format!("\n  help: did you mean `{best}`?"));
            }
        }
        eprintln!("{msg}");
        return ExitCode::from(2);
    }
    let info =
        match shade_info::describe_surfaces(&checked.program, surface.map(|s| vec![s.to_string()]), &checked.sources) {
            Ok(info) => info,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        };
    let text = match format {
        InfoFormat::Json => format!("{}\n", info.to_json()),
        InfoFormat::Human => human(&info),
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    ExitCode::SUCCESS
}

/// The text form: one block per surface.
pub fn human(info: &Info) -> String {
    let mut out = String::new();
    if info.surfaces.is_empty() {
        out.push_str("no surface that can be shaded on its own\n");
    }
    for (k, s) in info.surfaces.iter().enumerate() {
        if k > 0 {
            out.push('\n');
        }
        surface(&mut out, s);
    }
    out
}

fn surface(out: &mut String, s: &SurfaceInfo) {
    let _ = writeln!(out, "surface {} ({}:{})", s.name, s.file, s.line);
    for line in s.doc.lines() {
        let _ = writeln!(out, "  {line}");
    }
    let _ = writeln!(out, "  function: fn {}(input: ShadeInput) -> vec4<f32>", s.function);
    let entries: Vec<String> = s.entry_points.iter().map(|e| format!("{} (--entry {})", e.name, e.stage)).collect();
    let _ = writeln!(out, "  entry points: {}", entries.join(", "));
    let block = s.bindings.iter().find(|b| matches!(&b.resource, ResourceInfo::Params { .. }));
    match block {
        Some(b) => {
            let _ = writeln!(
                out,
                "  parameters: {} bytes, @group({}) @binding({}) var<uniform> {}",
                s.params_size, b.group, b.binding, b.name
            );
        }
        None => out.push_str("  parameters: none\n"),
    }
    for p in &s.params {
        let _ = writeln!(
            out,
            "    {} {} = {}    {} at byte {}, {} bytes",
            p.ty, p.name, p.default, p.wgsl_type, p.offset, p.size
        );
        meta(out, &p.meta);
        for line in p.doc.lines() {
            let _ = writeln!(out, "        /// {line}");
        }
    }
    if s.textures.is_empty() {
        out.push_str("  textures: none\n");
    } else {
        out.push_str("  textures:\n");
    }
    for t in &s.textures {
        let file = t.default_file.as_deref().map_or_else(|| "no default file".to_string(), |f| format!("{f:?}"));
        let wrap = if t.wrap.is_empty() { String::new() } else { format!(", wrap {}", t.wrap.join(", ")) };
        let _ = writeln!(out, "    slot {} {}: {file}{wrap}", t.slot, t.name);
        for r in &t.reads {
            let space = match r.color_space {
                shade_info::ColorSpace::Srgb => "colour (sRGB decoded on upload)",
                shade_info::ColorSpace::Linear => "data (linear, as stored)",
            };
            let _ = writeln!(
                out,
                "        by {}: {space}, @group({}) @binding({}) var {}: texture_2d<f32>",
                r.sampled_by, r.group, r.binding, r.name
            );
        }
        meta(out, &t.meta);
        for line in t.doc.lines() {
            let _ = writeln!(out, "        /// {line}");
        }
    }
    let mut needs = Vec::new();
    if s.needs.scene {
        needs.push("scene (group 0, binding 0)".to_string());
    }
    if s.needs.lights {
        needs.push("lights (group 0, binding 1)".to_string());
    }
    if !s.needs.projectors.is_empty() {
        needs.push(format!("projectors {} (group 0, binding 2)", s.needs.projectors.join(", ")));
    }
    let _ =
        writeln!(out, "  needs: {}", if needs.is_empty() { "nothing from the scene".into() } else { needs.join(", ") });
    let _ = writeln!(out, "  globals: {}", list(&s.globals));
    let _ = writeln!(out, "  built-ins: {}", list(&s.builtins));
}

fn list(items: &[String]) -> String {
    if items.is_empty() { "none".into() } else { items.join(", ") }
}

fn meta(out: &mut String, m: &Meta) {
    let mut parts = Vec::new();
    if let Some(l) = &m.label {
        parts.push(format!("label {l:?}"));
    }
    if m.min.is_some() || m.max.is_some() {
        parts.push(format!("range {}", m.range_text()));
    }
    if let Some(s) = m.step {
        parts.push(format!("step {s}"));
    }
    if let Some(u) = &m.units {
        parts.push(format!("units {u:?}"));
    }
    if let Some(w) = m.widget {
        parts.push(format!("widget {}", w.name()));
    }
    if !m.choices.is_empty() {
        let c: Vec<String> = m.choices.iter().enumerate().map(|(i, c)| format!("{i} {c:?}")).collect();
        parts.push(format!("choices {}", c.join(", ")));
    }
    if !parts.is_empty() {
        let _ = writeln!(out, "        {}", parts.join("; "));
    }
    if let Some(h) = &m.help {
        let _ = writeln!(out, "        help: {h}");
    }
}
