//! Loading the textures a surface samples, once per file and colour space.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use shade_diag::Span;
use shade_ir::{ShadeTree, TextureId};

use crate::interp::{SlotTextures, texture_usage};
use crate::kernels::texture::{ColorSpace, Texture, TextureError};

/// Why a texture slot has no image.
#[derive(Clone, Debug)]
pub struct TextureLoadError {
    pub slot: TextureId,
    /// The parameter or literal that named the file.
    pub span: Span,
    /// The file as written, if any.
    pub written: Option<String>,
    pub path: Option<PathBuf>,
    pub error: Option<TextureError>,
}

impl std::fmt::Display for TextureLoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.path, &self.error) {
            (Some(p), Some(e)) => write!(f, "cannot load texture `{}`: {e}", p.display()),
            _ => write!(f, "texture has no file"),
        }
    }
}

impl TextureLoadError {
    /// The error as a diagnostic at the `.shade` location that named the
    /// file (E0501), or that sampled a slot with no file (E0502).
    pub fn to_diagnostic(&self) -> shade_diag::Diagnostic {
        use shade_diag::{Code, Diagnostic};
        match (&self.path, &self.error) {
            (Some(path), Some(err)) => {
                Diagnostic::error(Code("E0501"), format!("cannot load texture `{}`", path.display()))
                    .with_primary(self.span, err.to_string())
                    .with_note("texture paths are relative to the .shade file that names them")
            }
            _ => Diagnostic::error(Code("E0502"), "texture has no file")
                .with_primary(self.span, "sampled here, but no file was given")
                .with_help("give the parameter a default (`texture t = \"file.png\"`) or set it in the scene"),
        }
    }
}

/// Textures shared by every surface of a run, keyed by file and colour space.
#[derive(Default)]
pub struct TextureCache {
    loaded: HashMap<(PathBuf, bool), Arc<Texture>>,
}

impl TextureCache {
    pub fn new() -> TextureCache {
        TextureCache::default()
    }

    /// How many distinct images are loaded.
    pub fn len(&self) -> usize {
        self.loaded.len()
    }

    pub fn is_empty(&self) -> bool {
        self.loaded.is_empty()
    }

    fn get(&mut self, path: &Path, space: ColorSpace) -> Result<Arc<Texture>, TextureError> {
        let key = (path.to_path_buf(), space == ColorSpace::Srgb);
        if let Some(t) = self.loaded.get(&key) {
            return Ok(t.clone());
        }
        let t = Arc::new(Texture::load(path, space)?);
        self.loaded.insert(key, t.clone());
        Ok(t)
    }

    /// Loads every texture `tree` samples. `paths` gives, per slot, the file
    /// to read (the scene's override or the default resolved against the
    /// slot's directory); `None` means the slot has no file.
    pub fn load_for(
        &mut self,
        tree: &ShadeTree,
        paths: &[Option<PathBuf>],
    ) -> Result<Vec<SlotTextures>, Vec<TextureLoadError>> {
        let usage = texture_usage(tree);
        let mut slots = vec![SlotTextures::default(); tree.textures.len()];
        let mut errors = Vec::new();
        for (k, info) in tree.textures.iter().enumerate() {
            let (srgb, linear) = usage.get(k).copied().unwrap_or((false, false));
            if !srgb && !linear {
                continue;
            }
            let err = |path: Option<PathBuf>, error: Option<TextureError>| TextureLoadError {
                slot: TextureId(k as u32),
                span: info.span,
                written: info.default_path.clone(),
                path,
                error,
            };
            let Some(path) = paths.get(k).cloned().flatten() else {
                errors.push(err(None, None));
                continue;
            };
            for (wanted, space) in [(srgb, ColorSpace::Srgb), (linear, ColorSpace::Linear)] {
                if !wanted {
                    continue;
                }
                match self.get(&path, space) {
                    Ok(t) => match space {
                        ColorSpace::Srgb => slots[k].srgb = Some(t),
                        ColorSpace::Linear => slots[k].linear = Some(t),
                    },
                    Err(e) => {
                        errors.push(err(Some(path.clone()), Some(e)));
                        break;
                    }
                }
            }
        }
        if errors.is_empty() { Ok(slots) } else { Err(errors) }
    }
}

/// The default file of each slot, resolved against the directory of the
/// `.shade` file that named it.
pub fn default_paths(tree: &ShadeTree) -> Vec<Option<PathBuf>> {
    tree.textures.iter().map(|t| t.default_path.as_ref().map(|p| t.base_dir.join(p))).collect()
}
