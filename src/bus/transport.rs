//! Byte transports under the driver: a real serial port (`serialport`), or
//! an in-memory loopback to a frame handler (tests, benches, the emulator's
//! own checks). One frame out, up to one frame back.

use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use super::tmcl::FRAME_LEN;

/// What the driver needs from a link to the drives.
pub trait Transport: Send {
    /// Discards bytes received and not yet read (stale or late replies).
    fn clear_input(&mut self) -> io::Result<()>;
    /// Sends one frame.
    fn send(&mut self, frame: &[u8; FRAME_LEN]) -> io::Result<()>;
    /// Reads up to `buf.len()` bytes (one frame, or the rest of one);
    /// returns how many arrived before `timeout` (fewer means the reply
    /// timed out).
    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;
}

/// A serial port (RS-232/RS-485 adapter or a pseudo-terminal).
pub struct SerialTransport {
    port: serialport::TTYPort,
}

impl SerialTransport {
    /// Opens `path` at `baud`, 8N1, no flow control, exclusive.
    pub fn open(path: &str, baud: u32) -> io::Result<SerialTransport> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(50))
            .open_native()
            .map_err(|e| io::Error::other(format!("cannot open {path}: {e}")))?;
        Ok(SerialTransport { port })
    }
}

impl Drop for SerialTransport {
    fn drop(&mut self) {
        // TIOCEXCL outlives us on a pseudo-terminal whose other side stays
        // open; release it so the next host can open the port.
        let _ = self.port.set_exclusive(false);
    }
}

impl Transport for SerialTransport {
    fn clear_input(&mut self) -> io::Result<()> {
        serialport::SerialPort::clear(&self.port, serialport::ClearBuffer::Input).map_err(io::Error::from)
    }

    fn send(&mut self, frame: &[u8; FRAME_LEN]) -> io::Result<()> {
        self.port.write_all(frame)
    }

    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let deadline = Instant::now() + timeout;
        let mut got = 0;
        while got < buf.len() {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            serialport::SerialPort::set_timeout(&mut self.port, deadline - now).map_err(io::Error::from)?;
            match self.port.read(&mut buf[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
        }
        Ok(got)
    }
}

/// Something that answers command frames in memory.
pub trait FrameHandler: Send {
    /// Handles one frame; returns the reply bytes (possibly none, possibly
    /// a damaged or short frame).
    fn handle(&mut self, frame: &[u8; FRAME_LEN]) -> Vec<u8>;
}

impl<F: FnMut(&[u8; FRAME_LEN]) -> Vec<u8> + Send> FrameHandler for F {
    fn handle(&mut self, frame: &[u8; FRAME_LEN]) -> Vec<u8> {
        self(frame)
    }
}

/// An in-memory link: every frame sent goes straight to the handler, whose
/// answer is queued for `receive`. No wire time, no threads.
pub struct Loopback<H: FrameHandler> {
    pub handler: H,
    pending: VecDeque<u8>,
}

impl<H: FrameHandler> Loopback<H> {
    pub fn new(handler: H) -> Loopback<H> {
        Loopback { handler, pending: VecDeque::with_capacity(64) }
    }
}

impl<H: FrameHandler> Transport for Loopback<H> {
    fn clear_input(&mut self) -> io::Result<()> {
        self.pending.clear();
        Ok(())
    }

    fn send(&mut self, frame: &[u8; FRAME_LEN]) -> io::Result<()> {
        let reply = self.handler.handle(frame);
        self.pending.extend(reply);
        Ok(())
    }

    fn receive(&mut self, buf: &mut [u8], _timeout: Duration) -> io::Result<usize> {
        let n = self.pending.len().min(buf.len());
        for (i, b) in self.pending.drain(..n).enumerate() {
            buf[i] = b;
        }
        Ok(n)
    }
}

/// Time on the wire for `bytes` at `baud` (8N1: 10 bits a byte).
pub fn wire_time(bytes: usize, baud: u32) -> Duration {
    Duration::from_secs_f64(bytes as f64 * 10.0 / baud as f64)
}
