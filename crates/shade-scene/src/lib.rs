//! The scene format (TOML; docs/scenes.md), without the renderer.
//!
//! [`read`] parses a scene file with spans ([`schema`]), checks every
//! number where it is written ([`validate`]), resolves every path inside
//! the scene's asset root (the [`Sandbox`] shared with the checker's
//! imports), checks each object's `.shade` file and sets its surface's
//! parameters from the scene by type (numbers, vectors, booleans, named
//! choices, nested `instance.param` names). The result, a [`SceneDesc`],
//! says everything the file says, with values ready to use, but loads no
//! texture or mesh and builds no surface: a build script, a preview server
//! or `shadec compile --scene` reads a scene's values through this crate
//! alone. The reference ray caster (shade-render) builds a renderable scene
//! from a [`SceneDesc`].
//!
//! Problems are values: every diagnostic found in one pass, grouped with
//! the source map it points into ([`LoadError`]).

mod read;
pub mod schema;
pub mod validate;

use std::ops::Range;
use std::path::PathBuf;
use std::sync::Arc;

use glam::DVec3;
use shade_diag::{Diagnostic, FileId, SourceMap, Span};
use shade_ir::{Constant, ShadeTree};

pub use read::{load, read};
pub use shade_check::sandbox::{PathError, Sandbox, SandboxLoader};

/// Codes of scene diagnostics.
pub mod codes {
    use shade_diag::Code;
    pub const SYNTAX: Code = Code("E0601");
    pub const MISSING_KEY: Code = Code("E0602");
    pub const BAD_VALUE: Code = Code("E0603");
    pub const UNKNOWN_SURFACE: Code = Code("E0604");
    pub const UNKNOWN_PARAMETER: Code = Code("E0605");
    pub const PARAMETER_TYPE: Code = Code("E0606");
    pub const PATH_OUTSIDE_ROOT: Code = shade_check::sandbox::PATH_OUTSIDE_ROOT;
    pub const CANNOT_READ: Code = shade_check::sandbox::CANNOT_READ;
    pub const BAD_MESH: Code = Code("E0609");
    pub const UNKNOWN_PROJECTOR: Code = Code("E0610");
}

/// Problems, grouped with the sources they point into (the scene file and
/// each `.shade` file have their own source maps).
#[derive(Default, Debug)]
pub struct LoadError {
    pub groups: Vec<(Vec<Diagnostic>, SourceMap)>,
}

impl LoadError {
    pub fn render(&self, color: bool) -> String {
        self.groups.iter().map(|(d, m)| shade_diag::render(d, m, color)).collect()
    }
}

/// The camera, its frame made orthonormal.
#[derive(Clone, Copy, Debug)]
pub struct CameraSetup {
    pub position: DVec3,
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub tan_half_fov: f64,
    pub width: u32,
    pub height: u32,
    pub background: DVec3,
}

/// A slide projector of the scene, as written (validated).
#[derive(Clone, Debug)]
pub struct ProjectorDesc {
    pub name: String,
    pub position: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    /// Vertical field of view in radians.
    pub fov_y: f64,
    /// Width over height of the slide.
    pub aspect: f64,
}

/// An object's shape with the scene's defaults applied.
#[derive(Clone, Debug)]
pub enum ShapeDesc {
    Sphere {
        center: DVec3,
        radius: f64,
    },
    /// `normal` as written (not zero); the renderer builds its frame.
    Plane {
        point: DVec3,
        normal: DVec3,
        uv_scale: f64,
    },
    Quad {
        corner: DVec3,
        edge_u: DVec3,
        edge_v: DVec3,
    },
    /// Its two corners, in any order.
    Box {
        min: DVec3,
        max: DVec3,
    },
    /// An OBJ file (resolved in the sandbox, not read), placed by
    /// `p * scale + translate`; `written` and `at` are the `file` value as
    /// written and its place.
    Mesh {
        file: PathBuf,
        written: String,
        at: Range<usize>,
        translate: DVec3,
        scale: f64,
    },
}

/// One object: its shape, the surface it wears and the values the scene
/// gives that surface.
#[derive(Clone)]
pub struct ObjectDesc {
    pub shape: ShapeDesc,
    /// The `.shade` file, as resolved in the sandbox.
    pub shader: PathBuf,
    /// Where the scene names the shader (for problems found later).
    pub shader_at: Range<usize>,
    /// The checked file (shared by every object wearing it).
    pub checked: Arc<shade_check::Checked>,
    /// Which surface of `checked.program` the object wears.
    pub surface: usize,
    /// A value per parameter of the surface, in order: the scene's, else
    /// the declared default.
    pub params: Vec<Constant>,
    /// A file per texture slot: the scene's, else the declared default;
    /// `None` where there is neither, an empty path where the scene's
    /// could not be resolved (already reported).
    pub textures: Vec<Option<PathBuf>>,
    /// Default texture files that could not be resolved, per slot: an
    /// error only for a slot the surface samples, which the caller knows.
    pub unresolved_textures: Vec<(usize, Diagnostic)>,
    /// Per projector the surface reads (in the order of its tree's
    /// `projectors`), the index of the scene's projector of that name.
    pub projectors: Vec<usize>,
}

impl ObjectDesc {
    /// The surface's tree, as checked.
    pub fn tree(&self) -> &ShadeTree {
        &self.checked.program.surfaces[self.surface]
    }
}

/// A scene as its file says it, checked. See [`read`].
#[derive(Clone)]
pub struct SceneDesc {
    pub camera: CameraSetup,
    pub ambient: DVec3,
    /// (position, radiant intensity) per light.
    pub lights: Vec<(DVec3, DVec3)>,
    pub projectors: Vec<ProjectorDesc>,
    /// The objects that could be read (all of them when `errors` and
    /// `other` are empty).
    pub objects: Vec<ObjectDesc>,
    /// Every file the scene was made from (the scene, its shaders and
    /// their imports, textures, meshes), as real paths: outputs may not
    /// overwrite them.
    pub files: Vec<PathBuf>,
    /// The scene file's source map and its id there.
    pub map: SourceMap,
    pub file: FileId,
    /// Errors at the scene's lines.
    pub errors: Vec<Diagnostic>,
    /// Errors in other files (the shaders), with their source maps.
    pub other: Vec<(Vec<Diagnostic>, SourceMap)>,
    /// Warnings at the scene's lines (W0006: a parameter value outside its
    /// declared range).
    pub warnings: Vec<Diagnostic>,
    /// The asset root every path is confined to, and the scene's folder
    /// that relative paths start from.
    pub sandbox: Sandbox,
    pub dir: PathBuf,
}

impl SceneDesc {
    /// A span of the scene file.
    pub fn span(&self, at: Range<usize>) -> Span {
        Span::new(self.file, at)
    }

    /// Whether anything went wrong.
    pub fn has_errors(&self) -> bool {
        !self.errors.is_empty() || !self.other.is_empty()
    }

    /// Every error (the scene's in source order first, then the shaders'),
    /// the warnings among the scene's; `None` when there is none.
    pub fn error(&self) -> Option<LoadError> {
        if !self.has_errors() {
            return None;
        }
        let mut diags: Vec<Diagnostic> = self.errors.iter().chain(&self.warnings).cloned().collect();
        diags.sort_by_key(|d| d.primary_span().map(|s| (s.file, s.start, s.end)));
        let mut groups = Vec::new();
        if !diags.is_empty() {
            groups.push((diags, self.map.clone()));
        }
        groups.extend(self.other.iter().cloned());
        Some(LoadError { groups })
    }

    /// The warnings as groups, as [`LoadError`] holds errors.
    pub fn warning_groups(&self) -> Vec<(Vec<Diagnostic>, SourceMap)> {
        if self.warnings.is_empty() { Vec::new() } else { vec![(self.warnings.clone(), self.map.clone())] }
    }

    /// The warnings as text, as [`LoadError::render`] writes errors.
    pub fn render_warnings(&self, color: bool) -> String {
        self.warning_groups().iter().map(|(d, m)| shade_diag::render(d, m, color)).collect()
    }
}
