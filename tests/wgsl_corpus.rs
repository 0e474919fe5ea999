//! The generated corpus: well-typed programs built at random from the
//! built-in table (every callable overload, nested calls, arithmetic,
//! globals, parameters and literals), each checked, then compiled to WGSL
//! plain and specialized, every module parsed again by naga's WGSL front
//! end and validated.
//!
//! `SHADEC_CORPUS_CASES` (default 1000) sets how many programs must check
//! clean and compile; the seed of a failing case is in the message.

use shade_ir::Type;
use shade_ir::builtins::{self, Lowering, Overload};
use shade_wgsl::{Entry, Options};

use crate::common::{check_text, rendered};

fn cases() -> usize {
    std::env::var("SHADEC_CORPUS_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(1000)
}

/// xorshift64*: small, deterministic, good enough to pick shapes.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() >> 33) as usize % n.max(1)
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const FLOATS: [&str; 10] = ["0.0", "0.5", "1.0", "2.0", "-1.5", "0.37", "3.25", "0.001", "8.0", "-0.25"];

/// Builds one program: a surface with a few parameters whose body returns
/// a generated material.
struct Gen<'t> {
    rng: Rng,
    table: &'t [Overload],
    params: Vec<(String, Type)>,
    textures: usize,
}

impl<'t> Gen<'t> {
    fn overloads(&self, ret: Type) -> Vec<&'t Overload> {
        let table: &'t [Overload] = self.table;
        table
            .iter()
            .filter(|o| o.ret == ret && o.lowering != Lowering::Internal)
            .filter(|o| o.params.iter().all(|p| p.implicit || p.ty != Type::Material || ret == Type::Material))
            .collect()
    }

    fn param(&mut self, ty: Type) -> String {
        if let Some((name, _)) = self.params.iter().find(|(_, t)| *t == ty).filter(|_| self.rng.below(3) == 0) {
            return name.clone();
        }
        let name = format!("p{}", self.params.len());
        self.params.push((name.clone(), ty));
        name
    }

    fn literal(&mut self, ty: Type) -> String {
        let mut f = || self.rng.pick(&FLOATS).to_string();
        match ty {
            Type::Bool => if self.rng.below(2) == 0 { "true" } else { "false" }.into(),
            Type::Int => format!("{}", self.rng.below(9)),
            Type::Float => f(),
            Type::Vec2 => format!("vec2({}, {})", f(), f()),
            Type::Vec3 => format!("vec3({}, {}, {})", f(), f(), f()),
            Type::Vec4 => format!("vec4({}, {}, {}, {})", f(), f(), f(), f()),
            Type::Color => format!("color({}, {}, {})", f(), f(), f()),
            Type::Wrap => self.rng.pick(&["repeat", "clamp", "mirror"]).to_string(),
            Type::Str => self.rng.pick(&["\"left\"", "\"right\""]).to_string(),
            Type::Texture => {
                self.textures += 1;
                let name = format!("tex{}", self.textures);
                self.params.push((name.clone(), Type::Texture));
                name
            }
            Type::Material => "phong(kd: color(0.5))".into(),
        }
    }

    fn global(&mut self, ty: Type) -> Option<String> {
        let names: &[&str] = match ty {
            Type::Vec3 => &["P", "Po", "N", "Ng", "T", "B", "I", "dPdx", "dPdu"],
            Type::Vec2 => &["uv", "duvdx"],
            Type::Float => &["time"],
            _ => return None,
        };
        Some(self.rng.pick(names).to_string())
    }

    fn expr(&mut self, ty: Type, depth: u32) -> String {
        let choice = if depth == 0 { self.rng.below(3) } else { self.rng.below(10) };
        match choice {
            0 => self.literal(ty),
            1 if ty != Type::Material && !ty.is_static() => self.param(ty),
            2 => self.global(ty).unwrap_or_else(|| self.literal(ty)),
            3 | 4 if ty.is_float_like() => {
                let op = self.rng.pick(&["+", "-", "*", "/"]);
                let a = self.expr(ty, depth - 1);
                let b = self.expr(ty, depth - 1);
                format!("({a} {op} {b})")
            }
            5 if ty.is_float_like() => format!("(-{})", self.expr(ty, depth - 1)),
            _ if ty.is_static() => self.literal(ty),
            _ => self.call(ty, depth).unwrap_or_else(|| self.literal(ty)),
        }
    }

    fn call(&mut self, ty: Type, depth: u32) -> Option<String> {
        let candidates = self.overloads(ty);
        if candidates.is_empty() {
            return None;
        }
        let o = *self.rng.pick(&candidates);
        let explicit: Vec<Type> = o.params.iter().filter(|p| !p.implicit).map(|p| p.ty).collect();
        let mut tys = explicit.clone();
        if o.lowering == Lowering::Variadic && explicit.len() >= 2 {
            for _ in 0..self.rng.below(3) {
                tys.push(explicit[1]);
            }
        }
        let args: Vec<String> = tys.iter().map(|t| self.expr(*t, depth.saturating_sub(1))).collect();
        Some(format!("{}({})", o.name, args.join(", ")))
    }

    fn program(&mut self) -> String {
        let depth = 1 + self.rng.below(4) as u32;
        let body = self.expr(Type::Material, depth);
        let params: Vec<String> = self
            .params
            .iter()
            .map(|(name, ty)| match ty {
                Type::Texture => format!("texture {name} = \"../examples/textures/slide.png\""),
                _ => format!("{} {name} = {}", ty.name(), self.clone_literal(*ty)),
            })
            .collect();
        format!("surface generated({}) {{\n    return {body};\n}}\n", params.join(", "))
    }

    fn clone_literal(&self, ty: Type) -> String {
        match ty {
            Type::Bool => "true".into(),
            Type::Int => "4".into(),
            Type::Float => "0.625".into(),
            Type::Vec2 => "vec2(0.25, 0.75)".into(),
            Type::Vec3 => "vec3(0.25, 0.5, 0.75)".into(),
            Type::Vec4 => "vec4(0.25, 0.5, 0.75, 1.0)".into(),
            Type::Color => "color(0.25, 0.5, 0.75)".into(),
            _ => unreachable!("parameters are numeric or textures"),
        }
    }
}

fn reparse(text: &str, what: &str) {
    let module =
        naga::front::wgsl::parse_str(text).unwrap_or_else(|e| panic!("{what}: {}\n{text}", e.emit_to_string(text)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{what}: does not validate: {e:?}"));
}

#[test]
fn generated_well_typed_programs_compile_and_validate() {
    let table = builtins::table();
    let want = cases();
    let (mut clean, mut rejected, mut seed) = (0usize, 0usize, 0u64);
    let mut called = vec![false; table.len()];
    while clean < want {
        assert!(seed < 4 * want as u64 + 100, "only {clean} of {seed} generated programs check clean");
        let mut g = Gen { rng: Rng::new(seed), table, params: Vec::new(), textures: 0 };
        let text = g.program();
        seed += 1;
        let checked = check_text(&text);
        if checked.has_errors() {
            // Generated programs may fold to a non-finite constant (e.g.
            // `pow(0.0, -1.5)`) or hit a documented restriction; those are
            // user errors, reported as such.
            let report = rendered(&checked);
            assert!(!report.contains("internal compiler error"), "seed {}: {report}\n{text}", seed - 1);
            rejected += 1;
            continue;
        }
        clean += 1;
        for (k, o) in table.iter().enumerate() {
            if text.contains(&format!("{}(", o.name)) {
                called[k] = true;
            }
        }
        let program = &checked.program;
        let entry = [Entry::None, Entry::Compute, Entry::Fragment][clean % 3];
        let options = Options { surfaces: None, entry, ..Default::default() };
        let out = shade_wgsl::compile(program, &options).unwrap_or_else(|e| panic!("seed {}: {e}\n{text}", seed - 1));
        reparse(out.code.text().expect("WGSL is text"), &format!("seed {}", seed - 1));
        // Specialized: every parameter fixed at its default.
        let tree = &program.surfaces[0];
        let special = match shade_opt::specialize(tree, &shade_opt::Specialization::all_defaults(tree)) {
            Ok((t, _)) => t,
            Err(d) => {
                // Folding may meet a non-finite value only through E0701.
                assert!(d.iter().all(|d| d.code.0 == "E0701"), "seed {}: {d:?}", seed - 1);
                continue;
            }
        };
        shade_ir::verify(&special).unwrap_or_else(|e| panic!("seed {}: specialized tree: {e}\n{text}", seed - 1));
        let program = shade_ir::Program { surfaces: vec![special] };
        let out = shade_wgsl::compile(&program, &options)
            .unwrap_or_else(|e| panic!("seed {} (specialized): {e}\n{text}", seed - 1));
        reparse(out.code.text().expect("WGSL is text"), &format!("seed {} (specialized)", seed - 1));
    }
    let names: std::collections::BTreeSet<&str> = table
        .iter()
        .zip(&called)
        .filter(|(o, c)| !**c && o.lowering != Lowering::Internal)
        .map(|(o, _)| o.name)
        .collect();
    eprintln!(
        "corpus: {clean} programs compiled, {rejected} rejected by the checker; built-ins never called: {names:?}"
    );
    assert!(rejected <= clean, "the generator should mostly produce clean programs ({rejected} rejected)");
}
