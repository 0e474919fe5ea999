//! A generator of well-typed `.shade` programs, built at random from the
//! built-in table: every callable overload, nested calls, arithmetic,
//! selects and comparisons, locals assigned in an `if`, globals, surface
//! parameters (textures included), literals, materials, and calls to
//! functions of an imported module ([`library`]).
//!
//! The same seed always gives the same program. [`Gen::constant_globals`]
//! gives the same program with every global replaced by a literal (the
//! values of a [`ConstPoint`]), so that the checker folds what it can:
//! evaluating it must give the bits of the plain program at that point.

use std::collections::HashMap;
use std::path::Path;

use shade_ir::builtins::{Lowering, Overload};
use shade_ir::{Global, Type};

/// The path the generated programs import their library by.
pub const LIBRARY: &str = "generated_lib.shade";

/// xorshift64*: small, deterministic, good enough to pick shapes.
#[derive(Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() >> 33) as usize % n.max(1)
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const FLOATS: [&str; 10] = ["0.0", "0.5", "1.0", "2.0", "-1.5", "0.37", "3.25", "0.001", "8.0", "-0.25"];

/// Values of the globals for a program's constant form: every global is
/// written as a literal of these (f32 numbers, so both precisions read the
/// same input); the footprint globals are zero, as a constant's footprint is.
#[derive(Clone, Copy, Debug)]
pub struct ConstPoint {
    pub values: [[f64; 3]; Global::ALL.len()],
}

impl ConstPoint {
    /// A point drawn from `seed`: coordinates that are multiples of 1/64 in
    /// [-4, 4], unit frames, zero footprint.
    pub fn new(seed: u64) -> ConstPoint {
        let mut rng = Rng::new(seed ^ 0x5eed);
        let mut values = [[0.0; 3]; Global::ALL.len()];
        for (k, g) in Global::ALL.iter().enumerate() {
            values[k] = match g {
                Global::DPdx | Global::DPdy | Global::DUvdx | Global::DUvdy => [0.0; 3],
                Global::N | Global::Ng | Global::T | Global::B | Global::I => {
                    *rng.pick(&[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.6, 0.0, 0.8], [0.0, -0.8, 0.6], [-1.0, 0.0, 0.0]])
                }
                Global::Uv => [rng.below(64) as f64 / 64.0, rng.below(64) as f64 / 64.0, 0.0],
                Global::Time => [rng.below(256) as f64 / 64.0, 0.0, 0.0],
                _ => [0, 1, 2].map(|_| (rng.below(513) as f64 - 256.0) / 64.0),
            };
        }
        ConstPoint { values }
    }

    fn of(&self, g: Global) -> [f64; 3] {
        self.values[Global::ALL.iter().position(|x| *x == g).expect("a global")]
    }

    fn literal(&self, g: Global) -> String {
        let v = self.of(g);
        let f = |x: f64| if x < 0.0 { format!("(-{:?})", -x) } else { format!("{x:?}") };
        match g.ty() {
            Type::Float => f(v[0]),
            Type::Vec2 => format!("vec2({}, {})", f(v[0]), f(v[1])),
            _ => format!("vec3({}, {}, {})", f(v[0]), f(v[1]), f(v[2])),
        }
    }

    /// The shading point with these values (f64; every value is an f32).
    pub fn point(&self) -> shade_eval::ShadingPoint<f64> {
        use shade_eval::kernels::vec::{V2, V3};
        let v3 = |g| {
            let v = self.of(g);
            V3::new(v[0], v[1], v[2])
        };
        let v2 = |g| {
            let v = self.of(g);
            V2::new(v[0], v[1])
        };
        shade_eval::ShadingPoint {
            p: v3(Global::P),
            po: v3(Global::Po),
            n: v3(Global::N),
            ng: v3(Global::Ng),
            uv: v2(Global::Uv),
            t: v3(Global::T),
            b: v3(Global::B),
            i: v3(Global::I),
            time: self.of(Global::Time)[0],
            dpdx: v3(Global::DPdx),
            dpdy: v3(Global::DPdy),
            duvdx: v2(Global::DUvdx),
            duvdy: v2(Global::DUvdy),
            dpdu: v3(Global::DPdu),
            dpdv: v3(Global::DPdv),
            visible: u64::MAX,
        }
    }
}

/// A function of the imported module.
#[derive(Clone, Debug)]
pub struct LibFn {
    pub name: String,
    pub params: Vec<Type>,
    pub ret: Type,
}

/// The imported module of a batch: a few functions with generated bodies
/// over their parameters; the text and the signatures.
pub fn library(table: &[Overload], seed: u64) -> (String, Vec<LibFn>) {
    let shapes: [(&[Type], Type); 4] = [
        (&[Type::Float], Type::Float),
        (&[Type::Vec3, Type::Float], Type::Float),
        (&[Type::Vec3], Type::Color),
        (&[Type::Vec2, Type::Float], Type::Vec2),
    ];
    let mut text = String::from("// Functions for generated programs.\n");
    let mut fns = Vec::new();
    for (k, (params, ret)) in shapes.iter().enumerate() {
        let mut g = Gen::new(table, seed.wrapping_mul(31).wrapping_add(k as u64));
        g.globals = false;
        g.uniforms = false;
        let names: Vec<String> = (0..params.len()).map(|i| format!("a{i}")).collect();
        g.vars = names.iter().cloned().zip(params.iter().copied()).collect();
        let body = g.expr(*ret, 2);
        let sig: Vec<String> = params.iter().zip(&names).map(|(t, n)| format!("{} {n}", t.name())).collect();
        let name = format!("lib{k}");
        text.push_str(&format!("{} {name}({}) {{\n    return {body};\n}}\n", ret.name(), sig.join(", ")));
        fns.push(LibFn { name, params: params.to_vec(), ret: *ret });
    }
    (text, fns)
}

/// The first library from `seed` on (seeds `seed`, `seed + 2^32`, ...)
/// that checks clean: a body may fold to a value that is not finite, which
/// would reject every program that imports it.
pub fn checked_library(table: &[Overload], seed: u64) -> (String, Vec<LibFn>) {
    let mut s = seed;
    loop {
        let (text, fns) = library(table, s);
        let checked =
            shade_check::check_source(LIBRARY, Path::new(LIBRARY), text.clone(), &mut LibraryLoader::new(&text));
        if !checked.has_errors() {
            return (text, fns);
        }
        s = s.wrapping_add(1 << 32);
    }
}

/// Serves the library (and nothing else) to the checker.
pub struct LibraryLoader {
    files: HashMap<String, String>,
}

impl LibraryLoader {
    pub fn new(library: &str) -> LibraryLoader {
        LibraryLoader { files: HashMap::from([(LIBRARY.to_string(), library.to_string())]) }
    }
}

impl shade_check::Loader for LibraryLoader {
    fn read(&mut self, path: &Path) -> Result<String, String> {
        let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        self.files.get(&name).cloned().ok_or_else(|| format!("no generated file `{name}`"))
    }
}

/// Builds one program.
pub struct Gen<'t> {
    rng: Rng,
    table: &'t [Overload],
    /// Surface parameters made so far.
    pub params: Vec<(String, Type)>,
    textures: usize,
    /// Locals and function parameters in scope.
    vars: Vec<(String, Type)>,
    library: Vec<LibFn>,
    globals: bool,
    uniforms: bool,
    constants: Option<ConstPoint>,
    /// An overload every program of this generator calls.
    forced: Option<&'t Overload>,
    /// Perturbation sites made so far ([`Gen::perturbing`]).
    sites: usize,
    perturb: bool,
}

impl<'t> Gen<'t> {
    pub fn new(table: &'t [Overload], seed: u64) -> Gen<'t> {
        Gen {
            rng: Rng::new(seed),
            table,
            params: Vec::new(),
            textures: 0,
            vars: Vec::new(),
            library: Vec::new(),
            globals: true,
            uniforms: true,
            constants: None,
            forced: None,
            sites: 0,
            perturb: false,
        }
    }

    /// Every float-valued subexpression `e` of the program is written
    /// `(e * (1.0 + q<k>))`, with `q<k>` a new `float` parameter (default 0),
    /// after it is generated (the same seed gives the same program): setting
    /// one `q` perturbs that one intermediate value by a relative amount,
    /// which is how [`crate::differential`] measures the program's
    /// sensitivity to the rounding of each operation.
    pub fn perturbing(mut self) -> Gen<'t> {
        self.perturb = true;
        self
    }

    /// Names of the perturbation parameters, in order.
    pub fn site_names(&self) -> Vec<String> {
        (0..self.sites).map(|k| format!("q{k}")).collect()
    }

    /// The program calls the `k`-th callable overload (modulo their count),
    /// so that consecutive seeds cover the whole table.
    pub fn calling(mut self, k: usize) -> Gen<'t> {
        let table: &'t [Overload] = self.table;
        let callable: Vec<&'t Overload> = table.iter().filter(|o| o.lowering != Lowering::Internal).collect();
        self.forced = Some(callable[k % callable.len()]);
        self
    }

    /// Calls to these functions of the imported module may be generated.
    pub fn with_library(mut self, library: &[LibFn]) -> Gen<'t> {
        self.library = library.to_vec();
        self
    }

    /// Every global is written as its value at `point`.
    pub fn constant_globals(mut self, point: ConstPoint) -> Gen<'t> {
        self.constants = Some(point);
        self
    }

    fn overloads(&self, ret: Type) -> Vec<&'t Overload> {
        let table: &'t [Overload] = self.table;
        table
            .iter()
            .filter(|o| o.ret == ret && o.lowering != Lowering::Internal)
            .filter(|o| o.params.iter().all(|p| p.implicit || p.ty != Type::Material || ret == Type::Material))
            .filter(|o| self.uniforms || o.params.iter().all(|p| p.ty != Type::Texture))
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
        let names: Vec<Global> = Global::ALL.into_iter().filter(|g| g.ty() == ty).collect();
        if names.is_empty() || !self.globals {
            return None;
        }
        let g = *self.rng.pick(&names);
        Some(match &self.constants {
            Some(c) => c.literal(g),
            None => g.name().to_string(),
        })
    }

    fn var(&mut self, ty: Type) -> Option<String> {
        let names: Vec<String> = self.vars.iter().filter(|(_, t)| *t == ty).map(|(n, _)| n.clone()).collect();
        if names.is_empty() { None } else { Some(self.rng.pick(&names).clone()) }
    }

    /// An expression of type `ty`, nested at most `depth` calls deep.
    pub fn expr(&mut self, ty: Type, depth: u32) -> String {
        let e = self.expr_inner(ty, depth);
        if self.perturb && ty.is_float_like() {
            let k = self.sites;
            self.sites += 1;
            format!("({e} * (1.0 + q{k}))")
        } else {
            e
        }
    }

    fn expr_inner(&mut self, ty: Type, depth: u32) -> String {
        let choice = if depth == 0 { self.rng.below(4) } else { self.rng.below(13) };
        match choice {
            0 => self.literal(ty),
            1 if ty != Type::Material && !ty.is_static() && self.uniforms => self.param(ty),
            2 => self.global(ty).or_else(|| self.var(ty)).unwrap_or_else(|| self.literal(ty)),
            3 => self.var(ty).unwrap_or_else(|| self.literal(ty)),
            4 | 5 if ty.is_float_like() => {
                let op = self.rng.pick(&["+", "-", "*", "/"]);
                let a = self.expr(ty, depth - 1);
                let b = self.expr(ty, depth - 1);
                format!("({a} {op} {b})")
            }
            6 if ty.is_float_like() => format!("(-{})", self.expr(ty, depth - 1)),
            7 if !ty.is_static() => {
                let c = self.expr(Type::Bool, depth - 1);
                let a = self.expr(ty, depth - 1);
                let b = self.expr(ty, depth - 1);
                format!("({c} ? {a} : {b})")
            }
            8 if ty == Type::Bool => {
                let op = self.rng.pick(&["<", "<=", ">", ">=", "==", "!="]);
                let a = self.expr(Type::Float, depth - 1);
                let b = self.expr(Type::Float, depth - 1);
                format!("({a} {op} {b})")
            }
            9 if !self.library.is_empty() => self.library_call(ty, depth).unwrap_or_else(|| self.literal(ty)),
            _ if ty.is_static() => self.literal(ty),
            _ => self.call(ty, depth).unwrap_or_else(|| self.literal(ty)),
        }
    }

    fn library_call(&mut self, ty: Type, depth: u32) -> Option<String> {
        let fns: Vec<LibFn> = self.library.iter().filter(|f| f.ret == ty).cloned().collect();
        if fns.is_empty() {
            return None;
        }
        let f = self.rng.pick(&fns).clone();
        let args: Vec<String> = f.params.iter().map(|t| self.expr(*t, depth.saturating_sub(1))).collect();
        Some(format!("{}({})", f.name, args.join(", ")))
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

    /// One surface `name`: a few parameters, perhaps a local assigned in an
    /// `if`, returning a generated material. With a library, the module
    /// imports [`LIBRARY`].
    pub fn program(&mut self, name: &str) -> String {
        let depth = 1 + self.rng.below(4) as u32;
        let mut stmts = String::new();
        if self.rng.below(2) == 0 {
            let ty = *self.rng.pick(&[Type::Float, Type::Vec3, Type::Color]);
            let init = self.expr(ty, depth.min(2));
            stmts.push_str(&format!("    {} v0 = {init};\n", ty.name()));
            if self.rng.below(2) == 0 {
                let c = self.expr(Type::Bool, 1);
                let other = self.expr(ty, depth.min(2));
                stmts.push_str(&format!("    if ({c}) {{ v0 = {other}; }}\n"));
            }
            self.vars.push(("v0".into(), ty));
        }
        let mut body = self.expr(Type::Material, depth);
        if let Some(o) = self.forced {
            let explicit: Vec<Type> = o.params.iter().filter(|p| !p.implicit).map(|p| p.ty).collect();
            let args: Vec<String> = explicit.iter().map(|t| self.expr(*t, depth.saturating_sub(1))).collect();
            let call = format!("{}({})", o.name, args.join(", "));
            let shown = match o.ret {
                Type::Material => Some(call),
                Type::Float => Some(format!("emission(color({call}))")),
                Type::Vec2 => Some(format!("emission(color(vec3({call}, 0.5)))")),
                Type::Vec3 | Type::Color => Some(format!("emission(color({call}))")),
                Type::Vec4 => Some(format!("emission(color({call}.xyz))")),
                Type::Bool => Some(format!("emission(({call}) ? color(1.0) : color(0.25))")),
                Type::Int => Some(format!("emission(color(float({call})))")),
                _ => None,
            };
            if let Some(m) = shown {
                let t = self.expr(Type::Float, 0);
                body = format!("layer({body}, {m}, {t})");
            }
        }
        let params: Vec<String> = self
            .params
            .iter()
            .map(|(name, ty)| match ty {
                Type::Texture => format!("texture {name} = \"../examples/textures/slide.png\""),
                _ => format!("{} {name} = {}", ty.name(), default_literal(*ty)),
            })
            .chain(self.site_names().into_iter().map(|q| format!("float {q} = 0.0")))
            .collect();
        let import = if self.library.is_empty() { String::new() } else { format!("import \"{LIBRARY}\";\n") };
        format!("{import}surface {name}({}) {{\n{stmts}    return {body};\n}}\n", params.join(", "))
    }
}

fn default_literal(ty: Type) -> String {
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
