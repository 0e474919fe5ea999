//! Reading Wavefront OBJ meshes: the one reader the renderer, the GPU
//! renderer and the normal-map baker use.
//!
//! It reads the file it is given and nothing else: the material libraries
//! an OBJ names (`mtllib`) are never opened (shadec does not use
//! materials, and opening them would let a mesh reach files outside the
//! asset root), the file must be a regular file (not a FIFO or a device),
//! and it may be at most [`MAX_MESH_BYTES`] long, checked before reading.

use std::io::Read;
use std::path::Path;

use glam::{DVec2, DVec3};

/// The largest OBJ file read, in bytes.
pub const MAX_MESH_BYTES: u64 = 1 << 30;

/// A triangulated mesh as read, in its own coordinates. `normals` and
/// `uvs` are empty unless every vertex has one.
#[derive(Clone, Debug, Default)]
pub struct ObjMesh {
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    pub uvs: Vec<DVec2>,
    pub triangles: Vec<[u32; 3]>,
}

/// Reads the OBJ file at `path` (see the module docs for what is refused).
pub fn read_obj(path: &Path) -> Result<ObjMesh, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read it: {e}"))?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_MESH_BYTES {
        return Err(format!("{} bytes is more than the limit of {MAX_MESH_BYTES} bytes", meta.len()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_MESH_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read it: {e}"))?;
    if bytes.len() as u64 > MAX_MESH_BYTES {
        return Err(format!("more than the limit of {MAX_MESH_BYTES} bytes"));
    }
    parse_obj(&bytes)
}

/// Parses OBJ text. Faces are triangulated; a face of fewer than three
/// vertices is an error naming its line; `mtllib` is ignored.
pub fn parse_obj(bytes: &[u8]) -> Result<ObjMesh, String> {
    for (n, line) in bytes.split(|b| *b == b'\n').enumerate() {
        let line = String::from_utf8_lossy(line);
        let mut words = line.split_whitespace();
        if words.next() == Some("f") {
            let count = words.count();
            if count < 3 {
                return Err(format!("line {}: a face needs at least 3 vertices, this one has {count}", n + 1));
            }
        }
    }
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Ok((Vec::new(), Default::default()))).map_err(|e| e.to_string())?;
    let mut out = ObjMesh::default();
    let (mut all_normals, mut all_uvs) = (true, true);
    for m in &models {
        let mesh = &m.mesh;
        let base = out.positions.len();
        let nv = mesh.positions.len() / 3;
        let at = |v: &[f32], k: usize| v[k] as f64;
        for k in 0..nv {
            let p = &mesh.positions;
            out.positions.push(DVec3::new(at(p, 3 * k), at(p, 3 * k + 1), at(p, 3 * k + 2)));
        }
        if mesh.normals.len() == 3 * nv {
            for k in 0..nv {
                let n = &mesh.normals;
                out.normals.push(DVec3::new(at(n, 3 * k), at(n, 3 * k + 1), at(n, 3 * k + 2)));
            }
        } else {
            all_normals = false;
        }
        if mesh.texcoords.len() == 2 * nv && nv > 0 {
            for k in 0..nv {
                out.uvs.push(DVec2::new(at(&mesh.texcoords, 2 * k), at(&mesh.texcoords, 2 * k + 1)));
            }
        } else {
            all_uvs = false;
        }
        let base = u32::try_from(base).map_err(|_| "more than 2^32 vertices".to_string())?;
        for t in mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= nv) {
                return Err("a face names a vertex that does not exist".into());
            }
            out.triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }
    if out.triangles.is_empty() {
        return Err("it has no triangles".into());
    }
    if !out.positions.iter().all(|p| p.is_finite())
        || !out.normals.iter().all(|n| n.is_finite())
        || !out.uvs.iter().all(|t| t.is_finite())
    {
        return Err("it has non-finite vertex data".into());
    }
    if !all_normals {
        out.normals.clear();
    }
    if !all_uvs {
        out.uvs.clear();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

    #[test]
    fn a_quad_is_two_triangles() {
        let m = parse_obj(QUAD.as_bytes()).unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.triangles.len(), 2);
    }

    #[test]
    fn mtllib_is_never_opened() {
        // A material library that would hang (a FIFO) or abort (/dev/zero)
        // if it were opened; the loader is never called.
        let text = format!("mtllib /dev/zero\nusemtl x\n{QUAD}");
        let m = parse_obj(text.as_bytes()).unwrap();
        assert_eq!(m.triangles.len(), 2);
    }

    #[test]
    fn a_two_vertex_face_is_an_error_with_its_line() {
        let text = format!("{QUAD}f 1 2\n");
        let e = parse_obj(text.as_bytes()).unwrap_err();
        assert!(e.starts_with("line 6:"), "{e}");
    }

    #[test]
    fn only_regular_files_are_read() {
        let e = read_obj(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e, "not a regular file");
    }
}
