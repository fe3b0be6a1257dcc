//! The TMCL driver: one transaction in flight, every reply checked
//! (checksum, host and module address, command), timeouts and damaged
//! replies retried a bounded number of times, then the drive is lost.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use super::tmcl::{self, op, param, status, Command, Reply, FRAME_LEN, HOST_ADDRESS};
use super::transport::Transport;

/// A bus failure, with the command and drive it happened on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BusError {
    /// No valid reply after every attempt.
    #[error("drive {address} lost: no valid reply to {command} after {attempts} attempts (last: {last})")]
    Lost { address: u8, command: String, attempts: u32, last: String },
    /// The drive answered with an error status.
    #[error("drive {address} refused {command}: status {status} ({text})")]
    Protocol { address: u8, command: String, status: u8, text: &'static str },
    /// The port itself failed.
    #[error("serial port: {0}")]
    Io(String),
}

impl BusError {
    /// The drive concerned, when there is one.
    pub fn address(&self) -> Option<u8> {
        match self {
            BusError::Lost { address, .. } | BusError::Protocol { address, .. } => Some(*address),
            BusError::Io(_) => None,
        }
    }
}

/// Retry and timing policy.
#[derive(Debug, Clone, Copy)]
pub struct Policy {
    /// How long to wait for a reply.
    pub timeout: Duration,
    /// Extra attempts after the first one.
    pub retries: u32,
    /// After a retried transaction succeeds, wait this long and flush: the
    /// answer to an earlier attempt may still be on its way, and TMCL
    /// replies do not say which request (type, bank) they answer.
    pub settle: Duration,
}

impl Default for Policy {
    fn default() -> Policy {
        Policy { timeout: Duration::from_millis(100), retries: 3, settle: Duration::from_millis(5) }
    }
}

/// Counters, for reports and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub transactions: u64,
    pub retries: u64,
    pub timeouts: u64,
    pub bad_replies: u64,
}

/// The answer to a transaction.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    Reply(Reply),
    Version(String),
}

pub struct Driver<T: Transport> {
    link: T,
    pub policy: Policy,
    pub stats: Stats,
    trace: Option<(BufWriter<File>, Instant)>,
}

enum Attempt {
    Good(Answer),
    /// Worth retrying: why.
    Retry(String),
}

impl<T: Transport> Driver<T> {
    pub fn new(link: T) -> Driver<T> {
        Driver { link, policy: Policy::default(), stats: Stats::default(), trace: None }
    }

    /// Writes every frame sent and received to `path`, one line each.
    pub fn trace_to(&mut self, path: &Path) -> std::io::Result<()> {
        let mut w = BufWriter::new(File::create(path)?);
        writeln!(w, "# modarm TMCL trace: seconds, direction, 9 bytes hex, meaning")?;
        self.trace = Some((w, Instant::now()));
        Ok(())
    }

    pub fn link(&mut self) -> &mut T {
        &mut self.link
    }

    fn log(&mut self, dir: &str, bytes: &[u8], what: &str) {
        if let Some((w, t0)) = &mut self.trace {
            let _ = writeln!(w, "{:10.6} {dir} {:<26} {what}", t0.elapsed().as_secs_f64(), tmcl::hex(bytes));
            if dir == "!!" {
                let _ = w.flush();
            }
        }
    }

    /// Flushes the trace file.
    pub fn flush_trace(&mut self) {
        if let Some((w, _)) = &mut self.trace {
            let _ = w.flush();
        }
    }

    /// One checked transaction, retried on timeouts and damaged replies.
    /// Error statuses (< 100) are not retried, except 1 (the drive saw a
    /// damaged command).
    pub fn transact(&mut self, cmd: Command) -> Result<Answer, BusError> {
        let attempts = self.policy.retries + 1;
        let mut last = String::new();
        for attempt in 0..attempts {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            match self.attempt(&cmd)? {
                Attempt::Good(a) => {
                    if attempt > 0 {
                        std::thread::sleep(self.policy.settle);
                        self.link.clear_input().map_err(|e| BusError::Io(e.to_string()))?;
                    }
                    return Ok(a);
                }
                Attempt::Retry(why) => {
                    self.log("!!", &[], &format!("{why}; attempt {} of {attempts}", attempt + 1));
                    last = why;
                }
            }
        }
        self.flush_trace();
        Err(BusError::Lost { address: cmd.address, command: cmd_text(&cmd), attempts, last })
    }

    fn attempt(&mut self, cmd: &Command) -> Result<Attempt, BusError> {
        let io = |e: std::io::Error| BusError::Io(e.to_string());
        self.stats.transactions += 1;
        self.link.clear_input().map_err(io)?;
        let frame = cmd.encode();
        if self.trace.is_some() {
            self.log("->", &frame, &cmd.to_string());
        }
        self.link.send(&frame).map_err(io)?;
        let mut buf = [0u8; FRAME_LEN];
        let n = self.link.receive(&mut buf, self.policy.timeout).map_err(io)?;
        if n < FRAME_LEN {
            self.stats.timeouts += 1;
            if self.trace.is_some() {
                self.log("<-", &buf[..n], "timeout");
            }
            return Ok(Attempt::Retry(format!(
                "timeout after {} ms ({n} of 9 bytes)",
                self.policy.timeout.as_millis()
            )));
        }
        if cmd.expects_version_string() {
            let (host, text) = tmcl::decode_version(&buf);
            if self.trace.is_some() {
                self.log("<-", &buf, &format!("version {text}"));
            }
            if host != HOST_ADDRESS {
                self.stats.bad_replies += 1;
                return Ok(Attempt::Retry(format!("version reply to host {host}, expected {HOST_ADDRESS}")));
            }
            // No checksum here: the "NNNNVnnn" shape is the only check.
            if !plausible_version(&buf[1..]) {
                self.stats.bad_replies += 1;
                return Ok(Attempt::Retry(format!("damaged version reply `{text}`")));
            }
            return Ok(Attempt::Good(Answer::Version(text)));
        }
        let reply = match Reply::decode(&buf) {
            Ok(r) => r,
            Err(e) => {
                self.stats.bad_replies += 1;
                self.log("<-", &buf, &e.to_string());
                return Ok(Attempt::Retry(e.to_string()));
            }
        };
        if self.trace.is_some() {
            self.log("<-", &buf, &format!("status {} value {}", reply.status, reply.value));
        }
        let wrong = if reply.host != HOST_ADDRESS {
            Some(format!("reply to host {}, expected {HOST_ADDRESS}", reply.host))
        } else if reply.module != cmd.address {
            Some(format!("reply from drive {}, expected {}", reply.module, cmd.address))
        } else if reply.op != cmd.op && reply.status != status::BAD_CHECKSUM {
            Some(format!("reply for command {}, expected {}", reply.op, cmd.op))
        } else {
            None
        };
        if let Some(w) = wrong {
            self.stats.bad_replies += 1;
            return Ok(Attempt::Retry(w));
        }
        if reply.status == status::BAD_CHECKSUM {
            self.stats.bad_replies += 1;
            return Ok(Attempt::Retry("drive saw a damaged command (status 1)".into()));
        }
        if !reply.ok() {
            self.flush_trace();
            return Err(BusError::Protocol {
                address: cmd.address,
                command: cmd_text(cmd),
                status: reply.status,
                text: tmcl::status_text(reply.status),
            });
        }
        Ok(Attempt::Good(Answer::Reply(reply)))
    }

    fn value(&mut self, cmd: Command) -> Result<i32, BusError> {
        match self.transact(cmd)? {
            Answer::Reply(r) => Ok(r.value),
            Answer::Version(v) => Err(BusError::Io(format!("unexpected version string `{v}` to {cmd}"))),
        }
    }

    /// The firmware version string (136 type 0).
    pub fn firmware(&mut self, address: u8) -> Result<String, BusError> {
        match self.transact(Command::firmware(address, false))? {
            Answer::Version(v) => Ok(v),
            Answer::Reply(r) => Ok(format!("{:#010x}", r.value)),
        }
    }

    /// The binary firmware version (136 type 1); also proves the address,
    /// which the string reply does not carry.
    pub fn firmware_binary(&mut self, address: u8) -> Result<i32, BusError> {
        self.value(Command::firmware(address, true))
    }

    pub fn move_to(&mut self, address: u8, position: i32) -> Result<(), BusError> {
        self.value(Command::move_to(address, position)).map(|_| ())
    }

    pub fn stop(&mut self, address: u8) -> Result<(), BusError> {
        self.value(Command::stop(address)).map(|_| ())
    }

    pub fn set_param(&mut self, address: u8, p: u8, v: i32) -> Result<(), BusError> {
        self.value(Command::set_param(address, p, v)).map(|_| ())
    }

    pub fn get_param(&mut self, address: u8, p: u8) -> Result<i32, BusError> {
        self.value(Command::get_param(address, p))
    }

    pub fn actual(&mut self, address: u8) -> Result<i32, BusError> {
        self.get_param(address, param::ACTUAL)
    }

    pub fn reached(&mut self, address: u8) -> Result<bool, BusError> {
        Ok(self.get_param(address, param::REACHED)? != 0)
    }

    pub fn set_output(&mut self, address: u8, port: u8, on: bool) -> Result<(), BusError> {
        self.value(Command::set_output(address, port, on)).map(|_| ())
    }

    pub fn input(&mut self, address: u8, port: u8) -> Result<bool, BusError> {
        Ok(self.value(Command::get_io(address, port, 0))? != 0)
    }

    /// Reads back digital output `port` (GIO bank 2).
    pub fn output(&mut self, address: u8, port: u8) -> Result<bool, BusError> {
        Ok(self.value(Command::get_io(address, port, 2))? != 0)
    }
}

/// Trinamic version strings are 4 digits (module), `V`, 3 digits.
fn plausible_version(b: &[u8]) -> bool {
    b.len() == 8 && b[..4].iter().all(u8::is_ascii_digit) && b[4] == b'V' && b[5..].iter().all(u8::is_ascii_digit)
}

fn cmd_text(cmd: &Command) -> String {
    match cmd.op {
        op::GAP | op::SAP => format!("{} {} (value {})", tmcl::op_name(cmd.op), cmd.kind, cmd.value),
        op::FIRMWARE => format!("firmware version (136 type {})", cmd.kind),
        _ => format!("{} {}", tmcl::op_name(cmd.op), cmd.value),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::transport::Loopback;

    fn echo_ok(f: &[u8; 9]) -> Vec<u8> {
        let c = Command::decode(f).unwrap();
        Reply { host: 2, module: c.address, status: 100, op: c.op, value: c.value }.encode().to_vec()
    }

    #[test]
    fn a_damaged_reply_is_retried_and_recovers() {
        let mut n = 0;
        let link = Loopback::new(move |f: &[u8; 9]| {
            n += 1;
            let mut r = echo_ok(f);
            if n == 1 {
                r[8] ^= 0x55;
            }
            r
        });
        let mut d = Driver::new(link);
        assert_eq!(d.get_param(1, 1), Ok(0));
        assert_eq!(d.stats.retries, 1);
        assert_eq!(d.stats.bad_replies, 1);
    }

    #[test]
    fn silence_declares_the_drive_lost_after_the_retries() {
        let mut d = Driver::new(Loopback::new(|_: &[u8; 9]| Vec::new()));
        d.policy.retries = 2;
        let e = d.move_to(5, 10).unwrap_err();
        assert!(matches!(e, BusError::Lost { address: 5, attempts: 3, .. }), "{e}");
        assert_eq!(d.stats.timeouts, 3);
    }

    #[test]
    fn a_reply_from_another_drive_is_not_accepted() {
        let mut d = Driver::new(Loopback::new(|f: &[u8; 9]| {
            let c = Command::decode(f).unwrap();
            Reply { host: 2, module: c.address + 1, status: 100, op: c.op, value: 0 }.encode().to_vec()
        }));
        d.policy.retries = 0;
        assert!(matches!(d.stop(1), Err(BusError::Lost { .. })));
    }

    #[test]
    fn an_error_status_names_the_command_and_drive() {
        let mut d = Driver::new(Loopback::new(|f: &[u8; 9]| {
            let c = Command::decode(f).unwrap();
            Reply { host: 2, module: c.address, status: 3, op: c.op, value: 0 }.encode().to_vec()
        }));
        let e = d.get_param(4, 200).unwrap_err();
        assert_eq!(e.to_string(), "drive 4 refused GAP 200 (value 0): status 3 (wrong type)");
        assert_eq!(d.stats.retries, 0);
    }
}
