//! Writing output files without ever losing one: `shade_write` (through a
//! temporary file in the destination's folder and a rename, never over one
//! of the command's inputs), and images encoded for it.

pub use shade_write::write_atomically;

use std::path::{Path, PathBuf};

use shade_write::check_not_input;

/// Encodes an image in the format `format` and writes it atomically.
pub fn write_image(
    path: &Path,
    image: &image::DynamicImage,
    format: image::ImageFormat,
    inputs: &[PathBuf],
) -> Result<(), String> {
    check_not_input(path, inputs)?;
    let mut bytes = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut bytes), format)
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    write_atomically(path, &bytes, inputs)
}
