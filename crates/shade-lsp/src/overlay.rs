//! A loader whose open documents override the disk.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use shade_check::{Loader, normalize};

/// Reads a file from the open documents if it is one of them, else from
/// the disk.
pub struct OverlayLoader<'a> {
    pub open: &'a HashMap<PathBuf, String>,
}

impl Loader for OverlayLoader<'_> {
    fn read(&mut self, path: &Path) -> Result<String, String> {
        if let Some(text) = self.open.get(&normalize(path)) {
            return Ok(text.clone());
        }
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}
