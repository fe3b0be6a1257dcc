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

/// A GIF being built chunk by chunk, so long animations never hold every
/// frame in memory.
pub struct GifWriter {
    enc: Encoder<Vec<u8>>,
    size: (u32, u32),
    delay: u16,
    frames: usize,
}

impl GifWriter {
    /// A looping GIF of `width` x `height` at `fps` (1..=100; GIF delays
    /// are whole hundredths of a second).
    pub fn new(width: u32, height: u32, fps: u32) -> Result<GifWriter, RenderError> {
        let (gw, gh) = (u16::try_from(width).map_err(encode_error)?, u16::try_from(height).map_err(encode_error)?);
        let mut enc = Encoder::new(Vec::new(), gw, gh, &[]).map_err(encode_error)?;
        enc.set_repeat(Repeat::Infinite).map_err(encode_error)?;
        Ok(GifWriter { enc, size: (width, height), delay: (100 / fps.clamp(1, 100)) as u16, frames: 0 })
    }

    /// Appends `frames` (quantised and compressed in parallel).
    pub fn push(&mut self, frames: &[Pixmap]) -> Result<(), RenderError> {
        let (w, h) = self.size;
        let delay = self.delay;
        let encoded: Vec<Frame<'static>> = frames
            .par_iter()
            .map(|pm| {
                if (pm.width(), pm.height()) != (w, h) {
                    return Err(RenderError::Encode("frames differ in size".into()));
                }
                let mut frame = Frame::from_rgb_speed(w as u16, h as u16, &super::png::rgb(pm), SPEED);
                frame.delay = delay;
                frame.make_lzw_pre_encoded();
                Ok(frame)
            })
            .collect::<Result<_, _>>()?;
        for f in &encoded {
            self.enc.write_lzw_pre_encoded_frame(f).map_err(encode_error)?;
        }
        self.frames += encoded.len();
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The finished file.
    pub fn finish(self) -> Result<Vec<u8>, RenderError> {
        if self.frames == 0 {
            return Err(RenderError::Empty("no frames".into()));
        }
        self.enc.into_inner().map_err(encode_error)
    }
}

/// Encodes `frames` (all the same size) as a looping GIF at `fps`.
pub fn encode(frames: &[Pixmap], fps: u32) -> Result<Vec<u8>, RenderError> {
    let first = frames.first().ok_or_else(|| RenderError::Empty("no frames".into()))?;
    let mut w = GifWriter::new(first.width(), first.height(), fps)?;
    w.push(frames)?;
    w.finish()
}

/// Encodes `frames` and writes them to `path` through a temporary file.
pub fn write(path: &Path, frames: &[Pixmap], fps: u32) -> Result<(), RenderError> {
    let bytes = encode(frames, fps)?;
    crate::fsutil::write_atomic(path, &bytes)
        .map_err(|e| RenderError::Write { path: path.to_path_buf(), message: e.to_string() })
}
