//! The generated end of a scene module: `rc_nearest` and `rc_occluded`,
//! the intersection loops written for the scene's own objects, and
//! `rc_shade`, the surface of each object.
//!
//! A SIMD device that runs a group of invocations under masks (llvmpipe,
//! and GPUs when lanes diverge) runs every branch that some lane of the
//! group takes, and llvmpipe runs each branch and each loop body at least
//! once with an empty mask (its memory loads one lane at a time). A single
//! loop over all objects with a branch per shape kind therefore runs the
//! sphere, plane and BVH code for every object. Here consecutive objects of
//! one kind are one loop (one object: no loop) holding that kind's code
//! alone, in the objects' order, so the nearest hit, ties included, is the
//! one the CPU's loop over the objects finds.

use crate::plan::ObjectKind;

/// Above this many runs of one kind, the loops fall back to one loop over
/// every object with a branch per kind that the scene has, to bound the
/// module's size.
pub const MAX_RUNS: usize = 16;

/// Objects `start..end`, all of one kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Run {
    kind: ObjectKind,
    start: usize,
    end: usize,
}

/// The runs of consecutive objects of one kind; meshes without triangles
/// are never hit and are left out.
fn runs(kinds: &[ObjectKind]) -> Vec<Run> {
    let mut out: Vec<Run> = Vec::new();
    for (k, &kind) in kinds.iter().enumerate() {
        if kind == ObjectKind::EmptyMesh {
            continue;
        }
        match out.last_mut() {
            Some(r) if r.kind == kind && r.end == k => r.end = k + 1,
            _ => out.push(Run { kind, start: k, end: k + 1 }),
        }
    }
    out
}

/// A kind's name in the generated code's comments and constants.
fn kind_name(kind: ObjectKind) -> &'static str {
    match kind {
        ObjectKind::Sphere => "sphere",
        ObjectKind::Plane => "plane",
        ObjectKind::Mesh => "mesh",
        ObjectKind::EmptyMesh => "empty_mesh",
    }
}

/// The kinds the runs hold, each once, in code order.
fn kinds_present(runs: &[Run]) -> Vec<ObjectKind> {
    let mut present: Vec<ObjectKind> = runs.iter().map(|r| r.kind).collect();
    present.sort_by_key(|k| k.code());
    present.dedup();
    present
}

/// The statements that test object `k` (a WGSL expression) for the nearest
/// hit: they lower `t` and set `best` on a hit.
fn nearest_test(kind: ObjectKind, k: &str) -> String {
    match kind {
        ObjectKind::Sphere => format!(
            "let tk = rc_sphere_t(rc_objects[{k}].a.xyz, rc_objects[{k}].a.w, o, d, t);\n\
             if tk > 0.0 {{\n    t = tk;\n    best = {k};\n}}\n"
        ),
        ObjectKind::Plane => {
            format!(
                "let tk = rc_plane_t(rc_objects[{k}], o, d, t);\nif tk > 0.0 {{\n    t = tk;\n    best = {k};\n}}\n"
            )
        }
        ObjectKind::Mesh => format!(
            "var f: vec3<f32>;\nvar tri: u32;\n\
             if rc_mesh(rc_objects[{k}].root, rc_objects[{k}].end, o, d, t, false, &f, &tri) {{\n    \
             t = f.x;\n    best = {k};\n    mesh_found = f;\n    mesh_tri = tri;\n}}\n"
        ),
        ObjectKind::EmptyMesh => String::new(),
    }
}

/// The statements that return true when object `k` blocks the shadow ray.
fn occluded_test(kind: ObjectKind, k: &str) -> String {
    match kind {
        ObjectKind::Sphere => format!(
            "if rc_sphere_t(rc_objects[{k}].a.xyz, rc_objects[{k}].a.w, o, d, t_max) > 0.0 {{\n    return true;\n}}\n"
        ),
        ObjectKind::Plane => format!("if rc_plane_t(rc_objects[{k}], o, d, t_max) > 0.0 {{\n    return true;\n}}\n"),
        ObjectKind::Mesh => format!(
            "var f: vec3<f32>;\nvar tri: u32;\n\
             if rc_mesh(rc_objects[{k}].root, rc_objects[{k}].end, o, d, t_max, true, &f, &tri) {{\n    return true;\n}}\n"
        ),
        ObjectKind::EmptyMesh => String::new(),
    }
}

/// The hit record of the nearest object, `best`, of this kind.
fn record(kind: ObjectKind) -> &'static str {
    match kind {
        ObjectKind::Sphere => "rc_sphere_hit(rc_objects[best].a.xyz, rc_objects[best].a.w, o, d, t)",
        ObjectKind::Plane => "rc_plane_hit(rc_objects[best], o, d, t)",
        ObjectKind::Mesh | ObjectKind::EmptyMesh => "rc_mesh_hit(o, d, mesh_found, mesh_tri)",
    }
}

fn indent(text: &str, depth: usize) -> String {
    let pad = "    ".repeat(depth);
    text.lines().map(|l| if l.is_empty() { "\n".to_string() } else { format!("{pad}{l}\n") }).collect()
}

/// The loops over the objects, each object's statements from `test`.
fn loops(kinds: &[ObjectKind], test: fn(ObjectKind, &str) -> String) -> String {
    let runs = runs(kinds);
    let mut out = String::new();
    if runs.len() > MAX_RUNS {
        let mut body = String::new();
        for (i, kind) in kinds_present(&runs).iter().enumerate() {
            let open = if i == 0 { "if" } else { "} else if" };
            body.push_str(&format!("{open} rc_objects[k].kind == RC_KIND_{} {{\n", kind_name(*kind).to_uppercase()));
            body.push_str(&indent(&test(*kind, "k"), 1));
        }
        body.push_str("}\n");
        out.push_str(&format!("    for (var k = 0u; k < {}u; k++) {{\n", kinds.len()));
        out.push_str(&indent(&body, 2));
        out.push_str("    }\n");
        return out;
    }
    for r in runs {
        let kind = kind_name(r.kind);
        if r.end == r.start + 1 {
            out.push_str(&format!("    // object {}: {kind}\n", r.start));
            out.push_str("    {\n");
            out.push_str(&indent(&test(r.kind, &format!("{}u", r.start)), 2));
        } else {
            out.push_str(&format!("    // objects {} to {}: {kind}\n", r.start, r.end - 1));
            out.push_str(&format!("    for (var k = {}u; k < {}u; k++) {{\n", r.start, r.end));
            out.push_str(&indent(&test(r.kind, "k"), 2));
        }
        out.push_str("    }\n");
    }
    out
}

/// `rc_nearest` (the nearest hit over all objects: distances first, then
/// the hit record of the nearest object alone, the same values as a record
/// per object hit) and `rc_occluded` (any hit before `t_max`) for objects
/// of these kinds, in this order.
pub fn intersect_wgsl(kinds: &[ObjectKind]) -> String {
    let present = kinds_present(&runs(kinds));
    let mut s = String::from("// Generated: the values of RcObject::kind (plan.rs: ObjectKind).\n");
    for kind in ObjectKind::ALL {
        s.push_str(&format!("const RC_KIND_{}: u32 = {}u;\n", kind_name(kind).to_uppercase(), kind.code()));
    }
    s.push('\n');
    s.push_str(
        "// Generated: the nearest hit over the scene's objects (render.rs: nearest);\n\
         // the object's index or RC_NONE.\n\
         fn rc_nearest(o: vec3<f32>, d: vec3<f32>, hit: ptr<function, RcHit>) -> u32 {\n    \
         var t = 3.4e38;\n    var best = RC_NONE;\n",
    );
    if present.contains(&ObjectKind::Mesh) {
        s.push_str("    var mesh_found = vec3<f32>(0.0);\n    var mesh_tri = 0u;\n");
    }
    s.push_str(&loops(kinds, nearest_test));
    if !present.is_empty() {
        s.push_str("    if best != RC_NONE {\n");
        if let [kind] = present[..] {
            s.push_str(&format!("        *hit = {};\n", record(kind)));
        } else {
            s.push_str("        let kind = rc_objects[best].kind;\n");
            for (i, kind) in present.iter().enumerate() {
                let open = if i == 0 { "        if" } else { " else if" };
                s.push_str(&format!(
                    "{open} kind == RC_KIND_{} {{\n            *hit = {};\n        }}",
                    kind_name(*kind).to_uppercase(),
                    record(*kind)
                ));
            }
            s.push('\n');
        }
        s.push_str("    }\n");
    }
    s.push_str("    return best;\n}\n\n");
    s.push_str(
        "// Generated: whether any object blocks the ray before t_max (render.rs: occluded).\n\
         fn rc_occluded(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {\n",
    );
    s.push_str(&loops(kinds, occluded_test));
    s.push_str("    return false;\n}\n");
    s
}

/// `rc_shade`: a case per group of objects that share a surface function,
/// `(function, objects)`.
pub fn shade_wgsl(cases: &[(String, Vec<usize>)]) -> String {
    let mut s = String::from(
        "// Generated: the surface of each object.\n\
         fn rc_shade(surface: u32, input: ShadeInput) -> vec3<f32> {\n    switch surface {\n",
    );
    for (function, ks) in cases {
        let selectors: Vec<String> = ks.iter().map(|k| format!("{k}u")).collect();
        s.push_str(&format!(
            "        case {}: {{\n            return {function}(input).xyz;\n        }}\n",
            selectors.join(", ")
        ));
    }
    s.push_str("        default: {\n            return vec3<f32>(0.0);\n        }\n    }\n}\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use ObjectKind::*;

    #[test]
    fn runs_keep_order_and_drop_empty_meshes() {
        let r = runs(&[Sphere, Sphere, Plane, EmptyMesh, Plane, Mesh, Sphere]);
        let got: Vec<(ObjectKind, usize, usize)> = r.iter().map(|r| (r.kind, r.start, r.end)).collect();
        assert_eq!(got, vec![(Sphere, 0, 2), (Plane, 2, 3), (Plane, 4, 5), (Mesh, 5, 6), (Sphere, 6, 7)]);
    }

    #[test]
    fn only_the_kinds_present_are_emitted() {
        let spheres = intersect_wgsl(&[Sphere; 15]);
        assert!(spheres.contains("for (var k = 0u; k < 15u; k++)"));
        assert!(!spheres.contains("rc_mesh") && !spheres.contains("rc_plane"));
        let mixed = intersect_wgsl(&[Sphere, Mesh]);
        assert!(mixed.contains("rc_objects[0u]") && mixed.contains("rc_objects[1u].root, rc_objects[1u].end"));
        assert!(!mixed.contains("for (var k") && !mixed.contains("rc_plane"));
    }

    #[test]
    fn many_runs_fall_back_to_one_loop() {
        let kinds: Vec<ObjectKind> = (0..2 * MAX_RUNS + 2).map(|k| if k % 2 == 0 { Sphere } else { Plane }).collect();
        let s = intersect_wgsl(&kinds);
        assert_eq!(s.matches("for (var k = 0u;").count(), 2, "{s}");
        assert!(s.contains("rc_objects[k].kind == RC_KIND_SPHERE") && !s.contains("rc_mesh("));
    }
}
