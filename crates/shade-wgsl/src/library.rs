//! The built-in library: WGSL items in `src/builtins/*.wgsl`, instantiated
//! and pruned to what a module uses.
//!
//! An item starts at a line `//@ KEY [uses DEP ...]` and runs to the next
//! one. `KEY` is a plain name (`perm`), a template over the float types
//! (`pow<T>`, instantiated as `pow<f>`, `pow<vec3f>`, ...), a template over a
//! type and a knot count (`spline<T,N>`, instantiated as `spline<f,6>`), or a
//! concrete instance that overrides a template (`maxc<vec3f>`). Inside a
//! template `$T` is the WGSL type, `$S` its name suffix, `$B` and `$U` the
//! bool and u32 types of the same width, `$N` the count. `DEP`s name other
//! items; `<T>` in a dependency stands for the item's own type.
//!
//! A module gets the closure of the items its surfaces call, in library
//! order, and nothing else.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::OnceLock;

/// The library sources, in the order their items are emitted.
const SOURCES: [(&str, &str); 7] = [
    ("interface.wgsl", include_str!("builtins/interface.wgsl")),
    ("math.wgsl", include_str!("builtins/math.wgsl")),
    ("noise.wgsl", include_str!("builtins/noise.wgsl")),
    ("pattern.wgsl", include_str!("builtins/pattern.wgsl")),
    ("texture.wgsl", include_str!("builtins/texture.wgsl")),
    ("mapping.wgsl", include_str!("builtins/mapping.wgsl")),
    ("shading.wgsl", include_str!("builtins/shading.wgsl")),
];

/// The float types a `<T>` template is instantiated for: (suffix, type,
/// bool type, u32 type).
pub const FLOAT_TYPES: [(&str, &str, &str, &str); 4] = [
    ("f", "f32", "bool", "u32"),
    ("vec2f", "vec2<f32>", "vec2<bool>", "vec2<u32>"),
    ("vec3f", "vec3<f32>", "vec3<bool>", "vec3<u32>"),
    ("vec4f", "vec4<f32>", "vec4<bool>", "vec4<u32>"),
];

#[derive(Debug)]
struct Item {
    /// `pow`, `maxc`, `spline`, `perm`.
    base: String,
    /// `None` for a plain item, `Some("T")`, `Some("T,N")` for templates,
    /// `Some("vec3f")` for a concrete instance.
    param: Option<String>,
    uses: Vec<String>,
    body: String,
    /// Position in the library (emission order).
    order: usize,
}

struct Library {
    items: Vec<Item>,
}

fn split_key(key: &str) -> (String, Option<String>) {
    match key.find('<') {
        Some(i) if key.ends_with('>') => (key[..i].to_string(), Some(key[i + 1..key.len() - 1].to_string())),
        _ => (key.to_string(), None),
    }
}

fn library() -> &'static Library {
    static LIB: OnceLock<Library> = OnceLock::new();
    LIB.get_or_init(|| {
        let mut items: Vec<Item> = Vec::new();
        for (_, text) in SOURCES {
            let mut current: Option<Item> = None;
            for line in text.lines() {
                if let Some(header) = line.strip_prefix("//@ ") {
                    if let Some(item) = current.take() {
                        items.push(item);
                    }
                    let mut words = header.split_whitespace();
                    let key = words.next().unwrap_or_default();
                    let mut uses = Vec::new();
                    if words.next() == Some("uses") {
                        uses = words.map(str::to_string).collect();
                    }
                    let (base, param) = split_key(key);
                    current = Some(Item { base, param, uses, body: String::new(), order: items.len() });
                } else if let Some(item) = current.as_mut() {
                    item.body.push_str(line);
                    item.body.push('\n');
                }
            }
            if let Some(item) = current.take() {
                items.push(item);
            }
        }
        for (k, item) in items.iter_mut().enumerate() {
            item.order = k;
            if item.base == "shade_input" {
                item.body.push_str(&shade_ir::shade_input_wgsl());
            }
        }
        Library { items }
    })
}

/// An instance of a library item: `pow<vec3f>`, `spline<f,6>`, `perm`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Key(pub String);

impl Key {
    pub fn plain(name: &str) -> Key {
        Key(name.to_string())
    }
    pub fn typed(name: &str, suffix: &str) -> Key {
        Key(format!("{name}<{suffix}>"))
    }
    pub fn spline(suffix: &str, knots: usize) -> Key {
        Key(format!("spline<{suffix},{knots}>"))
    }
}

/// An item instantiated for a key.
struct Instance {
    order: usize,
    body: String,
    uses: Vec<Key>,
}

fn float_type(suffix: &str) -> Option<(&'static str, &'static str, &'static str, &'static str)> {
    FLOAT_TYPES.iter().copied().find(|t| t.0 == suffix)
}

fn instantiate(key: &Key) -> Option<Instance> {
    let lib = library();
    let (base, param) = split_key(&key.0);
    // A concrete item (plain, or an instance that overrides a template).
    if let Some(item) = lib.items.iter().find(|i| i.base == base && i.param == param) {
        let own = param.as_deref().unwrap_or("");
        let uses = item.uses.iter().map(|u| Key(u.replace("<T>", &format!("<{own}>")))).collect();
        return Some(Instance { order: item.order, body: item.body.clone(), uses });
    }
    let param = param?;
    let mut parts = param.split(',');
    let suffix = parts.next()?;
    let count = parts.next();
    let template = if count.is_some() { "T,N" } else { "T" };
    let item = lib.items.iter().find(|i| i.base == base && i.param.as_deref() == Some(template))?;
    let (s, t, b, u) = float_type(suffix)?;
    let mut body = item.body.replace("$T", t).replace("$S", s).replace("$B", b).replace("$U", u);
    if let Some(n) = count {
        n.parse::<usize>().ok()?;
        body = body.replace("$N", n);
    }
    let uses = item.uses.iter().map(|d| Key(d.replace("<T>", &format!("<{suffix}>")))).collect();
    Some(Instance { order: item.order, body, uses })
}

/// The closure of `roots` under `uses`, as WGSL text in library order, and
/// the number of functions it defines. `Err` names a key the library does
/// not have (a compiler bug).
pub fn closure(roots: &BTreeSet<Key>) -> Result<(String, usize), String> {
    closure_with(roots, &[])
}

/// The item that stands for `perm` with a uniform permutation table
/// (`PermTable::Uniform`): `(perm, perm_uniform)`.
pub const PERM_UNIFORM: (&str, &str) = ("perm", "perm_uniform");

/// Whether the closure of `roots` holds the plain item `item`.
pub fn uses(roots: &BTreeSet<Key>, item: &str) -> bool {
    let mut seen: BTreeSet<Key> = BTreeSet::new();
    let mut todo: Vec<Key> = roots.iter().cloned().collect();
    while let Some(key) = todo.pop() {
        if key.0 == item {
            return true;
        }
        if seen.insert(key.clone())
            && let Some(inst) = instantiate(&key)
        {
            todo.extend(inst.uses);
        }
    }
    false
}

/// [`closure`] with items replaced: `(key, by)` puts item `by` wherever
/// `key` is used ([`PERM_UNIFORM`]).
pub fn closure_with(roots: &BTreeSet<Key>, replace: &[(&str, &str)]) -> Result<(String, usize), String> {
    let mut done: BTreeMap<Key, Instance> = BTreeMap::new();
    let mut todo: Vec<Key> = roots.iter().cloned().collect();
    while let Some(key) = todo.pop() {
        let key = match replace.iter().find(|(k, _)| *k == key.0) {
            Some((_, by)) => Key::plain(by),
            None => key,
        };
        if done.contains_key(&key) {
            continue;
        }
        let inst = instantiate(&key).ok_or_else(|| format!("the built-in library has no item `{}`", key.0))?;
        todo.extend(inst.uses.iter().cloned());
        done.insert(key, inst);
    }
    let mut ordered: Vec<(&Key, &Instance)> = done.iter().collect();
    ordered.sort_by(|a, b| (a.1.order, a.0).cmp(&(b.1.order, b.0)));
    let mut text = String::new();
    let mut functions = 0;
    for (_, inst) in ordered {
        functions += inst.body.lines().filter(|l| l.starts_with("fn ")).count();
        text.push_str(&inst.body);
    }
    Ok((text, functions))
}

/// Every key the library can instantiate (each template for every float
/// type; splines for 4 to 8 knots), for tests; not the items that replace
/// others (`perm_uniform` defines `sh_perm` as `perm` does).
pub fn all_keys() -> Vec<Key> {
    let mut keys = Vec::new();
    for item in library().items.iter().filter(|i| i.base != PERM_UNIFORM.1) {
        match item.param.as_deref() {
            None => keys.push(Key(item.base.clone())),
            Some("T") => keys.extend(FLOAT_TYPES.iter().map(|t| Key::typed(&item.base, t.0))),
            Some("T,N") => {
                for t in ["f", "vec3f"] {
                    keys.extend((4..=8).map(|n| Key::spline(t, n)));
                }
            }
            Some(p) => keys.push(Key::typed(&item.base, p)),
        }
    }
    keys
}

/// Perlin's permutation as `perm_uniform`'s `sh_perm_table` holds it: 256
/// little-endian u32, four to a 16-byte vector. Read from the library's
/// `perm` item, the one copy of the table on the WGSL side.
pub fn perm_table_bytes() -> Vec<u8> {
    let item = library().items.iter().find(|i| i.base == "perm" && i.param.is_none());
    let body = item.map(|i| i.body.as_str()).unwrap_or_default();
    let start = body.find("array<u32, 256>(").map_or(body.len(), |k| k + "array<u32, 256>(".len());
    let end = body[start..].find(')').map_or(body.len(), |k| start + k);
    body[start..end]
        .split(',')
        .filter_map(|w| w.trim().strip_suffix('u')?.parse::<u32>().ok())
        .flat_map(u32::to_le_bytes)
        .collect()
}
