//! PNG output: RGB, fast compression (the pictures are flat-shaded and
//! compress well anyway), written atomically.

use std::path::Path;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use tiny_skia::Pixmap;

use super::RenderError;

/// The pixmap's pixels as straight RGB (the background is opaque, so
/// premultiplied and straight colour agree).
pub fn rgb(pm: &Pixmap) -> Vec<u8> {
    let mut out = Vec::with_capacity(pm.width() as usize * pm.height() as usize * 3);
    for px in pm.pixels() {
        let c = px.demultiply();
        out.extend_from_slice(&[c.red(), c.green(), c.blue()]);
    }
    out
}

/// Encodes `pm` as PNG.
pub fn encode(pm: &Pixmap) -> Result<Vec<u8>, RenderError> {
    let mut buf = Vec::new();
    PngEncoder::new_with_quality(&mut buf, CompressionType::Fast, FilterType::Sub)
        .write_image(&rgb(pm), pm.width(), pm.height(), ExtendedColorType::Rgb8)
        .map_err(|e| RenderError::Encode(e.to_string()))?;
    Ok(buf)
}

/// Encodes `pm` and writes it to `path` through a temporary file.
pub fn write(path: &Path, pm: &Pixmap) -> Result<(), RenderError> {
    let bytes = encode(pm)?;
    crate::fsutil::write_atomic(path, &bytes)
        .map_err(|e| RenderError::Write { path: path.to_path_buf(), message: e.to_string() })
}
