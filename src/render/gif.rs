//! Animated GIF output: one frame per pixmap at a fixed frame rate,
//! looping, written atomically.

use std::path::Path;

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};
use tiny_skia::Pixmap;

use super::RenderError;

/// Palette quantisation speed (1 best .. 30 fastest); flat-shaded frames
/// have few colours, so the fast end looks the same.
const SPEED: i32 = 20;

/// Encodes `frames` (all the same size) as a looping GIF at `fps`.
pub fn encode(frames: &[Pixmap], fps: u32) -> Result<Vec<u8>, RenderError> {
    let fps = fps.max(1);
    let mut buf = Vec::new();
    {
        let mut enc = GifEncoder::new_with_speed(&mut buf, SPEED);
        enc.set_repeat(Repeat::Infinite)
            .map_err(|e| RenderError::Encode(e.to_string()))?;
        for pm in frames {
            let img = RgbaImage::from_raw(pm.width(), pm.height(), pm.data().to_vec())
                .ok_or_else(|| RenderError::Encode("frame buffer size".into()))?;
            let frame = Frame::from_parts(img, 0, 0, Delay::from_numer_denom_ms(1000, fps));
            enc.encode_frame(frame)
                .map_err(|e| RenderError::Encode(e.to_string()))?;
        }
    }
    Ok(buf)
}

/// Encodes `frames` and writes them to `path` through a temporary file.
pub fn write(path: &Path, frames: &[Pixmap], fps: u32) -> Result<(), RenderError> {
    let bytes = encode(frames, fps)?;
    crate::fsutil::write_atomic(path, &bytes).map_err(|e| RenderError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}
