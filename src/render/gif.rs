//! Animated GIF output: one frame per pixmap at a fixed frame rate,
//! looping, written atomically. Palette quantisation and LZW compression
//! run per frame in parallel (the gif crate, which the image crate's
//! encoder wraps, exposes both steps); only the final write is sequential.

use std::path::Path;

use gif::{Encoder, Frame, Repeat};
use rayon::prelude::*;
use tiny_skia::Pixmap;

use super::RenderError;

/// Palette quantisation speed (1 best .. 30 fastest); flat-shaded frames
/// have few colours, so the fast end looks the same.
const SPEED: i32 = 20;

fn encode_error(e: impl std::fmt::Display) -> RenderError {
    RenderError::Encode(e.to_string())
}

/// Encodes `frames` (all the same size) as a looping GIF at `fps`
/// (1..=100; GIF delays are whole hundredths of a second).
pub fn encode(frames: &[Pixmap], fps: u32) -> Result<Vec<u8>, RenderError> {
    let first = frames.first().ok_or_else(|| RenderError::Empty("no frames".into()))?;
    let (w, h) = (first.width(), first.height());
    let (gw, gh) = (u16::try_from(w).map_err(encode_error)?, u16::try_from(h).map_err(encode_error)?);
    let delay = (100 / fps.clamp(1, 100)) as u16;
    let encoded: Vec<Frame<'static>> = frames
        .par_iter()
        .map(|pm| {
            if (pm.width(), pm.height()) != (w, h) {
                return Err(RenderError::Encode("frames differ in size".into()));
            }
            let mut frame = Frame::from_rgb_speed(gw, gh, &super::png::rgb(pm), SPEED);
            frame.delay = delay;
            frame.make_lzw_pre_encoded();
            Ok(frame)
        })
        .collect::<Result<_, _>>()?;
    let mut buf = Vec::new();
    {
        let mut enc = Encoder::new(&mut buf, gw, gh, &[]).map_err(encode_error)?;
        enc.set_repeat(Repeat::Infinite).map_err(encode_error)?;
        for f in &encoded {
            enc.write_lzw_pre_encoded_frame(f).map_err(encode_error)?;
        }
    }
    Ok(buf)
}

/// Encodes `frames` and writes them to `path` through a temporary file.
pub fn write(path: &Path, frames: &[Pixmap], fps: u32) -> Result<(), RenderError> {
    let bytes = encode(frames, fps)?;
    crate::fsutil::write_atomic(path, &bytes)
        .map_err(|e| RenderError::Write { path: path.to_path_buf(), message: e.to_string() })
}
