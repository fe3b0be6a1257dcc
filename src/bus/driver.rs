//! The TMCL driver: one transaction in flight, every reply checked
//! (checksum, host and module address, command), timeouts and damaged
//! replies retried a bounded number of times, then the drive is lost.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::RangeInclusive;
use std::path::Path;
use std::time::{Duration, Instant};

use super::tmcl::{self, op, param, status, Command, Reply, FRAME_LEN, HOST_ADDRESS};
use super::transport::{wire_time, Transport};

/// A bus failure, with the command and drive it happened on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BusError {
    /// No valid reply after every attempt (within `ms` milliseconds).
    #[error("drive {address} lost: no valid reply to {command} after {attempts} attempts in {ms} ms (last: {last})")]
    Lost { address: u8, command: String, attempts: u32, ms: u64, last: String },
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

/// Hard range of the baud rate (TMCL drives: 9600 to 1 Mbaud).
pub const BAUD_RANGE: RangeInclusive<u32> = 9_600..=1_000_000;
/// Hard range of the reply timeout, ms; at low baud rates the floor is
/// also the wire time of a frame each way plus 1 ms (see [`Policy::new`]).
/// The ceiling leaves room for at least one retry within [`GIVE_UP`], so
/// `--retries` always means something.
pub const TIMEOUT_MS_RANGE: RangeInclusive<u64> = 5..=120;
/// Hard range of the retries after a timeout or damaged reply.
pub const RETRIES_RANGE: RangeInclusive<u32> = 0..=50;
/// A transaction never retries past this time after its first frame,
/// whatever the retries left: a drive that stops answering is lost within
/// it (the motion is unsupervised while it is retried).
pub const GIVE_UP: Duration = Duration::from_millis(250);
/// Time a TMCL drive may take between the last byte of a command and the
/// first byte of its reply, allowed for in the stop timeout: the drives
/// answer at once (TMCL's telegram pause time, global parameter 75, is 0
/// by default) after well under a millisecond of processing.
pub const REPLY_LATENCY: Duration = Duration::from_millis(3);
/// Floor and ceiling of the stop timeout (see [`Policy::stop_timeout`]).
/// With the 5 ms floor, seven dead drives ahead of the eighth, healthy one
/// cost 35 ms: every answering drive has its MST within 50 ms.
pub const STOP_TIMEOUT_RANGE: RangeInclusive<Duration> = Duration::from_millis(5)..=Duration::from_millis(30);

/// Retry and timing policy, valid by construction ([`Policy::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Policy {
    baud: u32,
    timeout: Duration,
    retries: u32,
    /// After a retried transaction succeeds, wait this long and flush: the
    /// answer to an earlier attempt may still be on its way, and TMCL
    /// replies do not say which request (type, bank) they answer.
    settle: Duration,
}

impl Default for Policy {
    fn default() -> Policy {
        Policy { baud: 115_200, timeout: Duration::from_millis(50), retries: 3, settle: Duration::from_millis(5) }
    }
}

impl Policy {
    /// A policy within the hard ranges ([`BAUD_RANGE`], [`TIMEOUT_MS_RANGE`],
    /// [`RETRIES_RANGE`]); the error names the setting and its range.
    pub fn new(baud: u32, timeout: Duration, retries: u32) -> Result<Policy, String> {
        if !BAUD_RANGE.contains(&baud) {
            return Err(format!(
                "baud rate {baud} is out of range: valid {}..={}",
                BAUD_RANGE.start(),
                BAUD_RANGE.end()
            ));
        }
        // A reply cannot come sooner than the two frames take on the wire.
        let floor = ((2 * wire_time(FRAME_LEN, baud)).as_secs_f64() * 1e3).ceil() as u64 + 1;
        let lo = (*TIMEOUT_MS_RANGE.start()).max(floor);
        let ms = timeout.as_secs_f64() * 1e3;
        if !(lo as f64..=*TIMEOUT_MS_RANGE.end() as f64).contains(&ms) {
            return Err(format!(
                "reply timeout {} ms is out of range: valid {lo}..={} ms at {baud} baud",
                fmt_ms(ms),
                TIMEOUT_MS_RANGE.end()
            ));
        }
        if !RETRIES_RANGE.contains(&retries) {
            return Err(format!(
                "retries {retries} is out of range: valid {}..={}",
                RETRIES_RANGE.start(),
                RETRIES_RANGE.end()
            ));
        }
        Ok(Policy { baud, timeout, retries, ..Policy::default() })
    }

    pub fn baud(&self) -> u32 {
        self.baud
    }

    /// How long to wait for a reply.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Extra attempts after the first one (within [`GIVE_UP`]).
    pub fn retries(&self) -> u32 {
        self.retries
    }

    /// At most how long a transaction of a silent drive takes before the
    /// drive is lost: as many whole attempts as the retries allow and
    /// [`GIVE_UP`] holds (at least one); 200 ms at the defaults.
    pub fn give_up(&self) -> Duration {
        let fit = (GIVE_UP.as_secs_f64() / self.timeout.as_secs_f64()).floor().max(1.0) as u32;
        self.timeout * fit.min(self.retries + 1)
    }

    /// The wait for an MST reply in the first pass of an emergency stop:
    /// both frames' wire time plus [`REPLY_LATENCY`], within
    /// [`STOP_TIMEOUT_RANGE`], never longer than the reply timeout. A
    /// healthy drive's reply has begun by then (a begun one is waited out to
    /// its last byte), so the next frame cannot collide with it; 5 ms at
    /// 115200 baud, 22 ms at 9600.
    pub fn stop_timeout(&self) -> Duration {
        let t = 2 * wire_time(FRAME_LEN, self.baud) + REPLY_LATENCY;
        t.clamp(*STOP_TIMEOUT_RANGE.start(), *STOP_TIMEOUT_RANGE.end()).min(self.timeout)
    }
}

fn fmt_ms(ms: f64) -> String {
    if ms.fract() == 0.0 {
        format!("{ms:.0}")
    } else {
        format!("{ms:.3}")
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
    /// Drives whose latest transaction got no valid reply: the emergency
    /// stop addresses them last.
    silent: Vec<u8>,
}

/// A received frame: the answer to an attempt, or stale.
enum Judged {
    Done(Attempt),
    Stale(String),
}

enum Attempt {
    Good(Answer),
    /// Worth retrying: why.
    Retry(String),
}

impl<T: Transport> Driver<T> {
    pub fn new(link: T) -> Driver<T> {
        Driver { link, policy: Policy::default(), stats: Stats::default(), trace: None, silent: Vec::new() }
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

    /// One checked transaction, retried on timeouts and damaged replies
    /// while retries are left and the next attempt ends within
    /// [`GIVE_UP`] of the first frame. Error statuses (< 100) are not
    /// retried, except 1 (the drive saw a damaged command).
    pub fn transact(&mut self, cmd: Command) -> Result<Answer, BusError> {
        let started = Instant::now();
        let most = self.policy.retries + 1;
        let mut attempts = 0;
        let last = loop {
            if attempts > 0 {
                self.stats.retries += 1;
            }
            attempts += 1;
            match self.attempt(&cmd)? {
                Attempt::Good(a) => {
                    self.silent.retain(|x| *x != cmd.address);
                    if attempts > 1 {
                        std::thread::sleep(self.policy.settle);
                        self.link.clear_input().map_err(|e| BusError::Io(e.to_string()))?;
                    }
                    return Ok(a);
                }
                Attempt::Retry(why) => {
                    self.log("!!", &[], &format!("{why}; attempt {attempts} of at most {most}"));
                    if attempts >= most || started.elapsed() + self.policy.timeout > GIVE_UP {
                        break why;
                    }
                }
            }
        };
        let ms = started.elapsed().as_millis() as u64;
        if !self.silent.contains(&cmd.address) {
            self.silent.push(cmd.address);
        }
        self.log("!!", &[], &format!("drive {} lost: {attempts} attempts in {ms} ms", cmd.address));
        self.flush_trace();
        Err(BusError::Lost { address: cmd.address, command: cmd_text(&cmd), attempts, ms, last })
    }

    /// The emergency stop on the bus. One pass sends MST to every drive of
    /// `addresses` in turn (drives whose latest transaction went unanswered
    /// last), waiting for each reply at most [`Policy::stop_timeout`] and
    /// retrying nothing, so a drive that does not answer delays the next
    /// ones by one stop timeout at most; then up to `rounds - 1`
    /// more passes over the drives that did not confirm, each with the full
    /// reply timeout. An MST reply of any drive still to confirm counts for
    /// it whenever it arrives. `why`, the stop decision, goes into the trace
    /// first. Returns each address with `None` (confirmed) or why not.
    pub fn stop_all(&mut self, addresses: &[u8], rounds: u32, why: &str) -> Vec<(u8, Option<String>)> {
        self.log("!!", &[], &format!("stop decision: {why}"));
        let mut state: Vec<(u8, Option<String>)> =
            addresses.iter().map(|a| (*a, Some("not addressed".to_string()))).collect();
        let mut order: Vec<usize> = (0..state.len()).collect();
        order.sort_by_key(|i| self.silent.contains(&state[*i].0));
        for round in 0..rounds.max(1) {
            let wait = if round == 0 { self.policy.stop_timeout() } else { self.policy.timeout };
            for &i in &order {
                if state[i].1.is_none() {
                    continue;
                }
                if round > 0 {
                    self.stats.retries += 1;
                }
                let a = state[i].0;
                if let Err(e) = self.stop_attempt(a, wait, &mut state) {
                    state[i].1 = Some(e.to_string());
                }
            }
            if state.iter().all(|(_, w)| w.is_none()) {
                break;
            }
        }
        self.flush_trace();
        state
    }

    /// One MST to `a`, its reply awaited at most `wait`; marks in `state`
    /// the drives whose MST replies arrive meanwhile.
    fn stop_attempt(&mut self, a: u8, wait: Duration, state: &mut [(u8, Option<String>)]) -> std::io::Result<()> {
        let mark = |state: &mut [(u8, Option<String>)], addr: u8, why: Option<String>| {
            if let Some(s) = state.iter_mut().find(|s| s.0 == addr) {
                s.1 = why;
            }
        };
        let cmd = Command::stop(a);
        self.stats.transactions += 1;
        self.link.clear_input()?;
        let frame = cmd.encode();
        if self.trace.is_some() {
            self.log("->", &frame, &cmd.to_string());
        }
        self.link.send(&frame)?;
        let deadline = Instant::now() + wait;
        loop {
            let mut buf = [0u8; FRAME_LEN];
            let mut n = self.link.receive(&mut buf, deadline.saturating_duration_since(Instant::now()))?;
            if n > 0 && n < FRAME_LEN {
                // A reply has begun: wait out its last byte before anything
                // else goes on the half-duplex bus.
                let rest = wire_time(FRAME_LEN - n, self.policy.baud) + REPLY_LATENCY;
                n += self.link.receive(&mut buf[n..], rest)?;
            }
            if n < FRAME_LEN {
                self.stats.timeouts += 1;
                let why = format!("no MST reply within {} ms ({n} of 9 bytes)", wait.as_millis());
                self.log("<-", &buf[..n], &format!("timeout ({why})"));
                mark(state, a, Some(why));
                if !self.silent.contains(&a) {
                    self.silent.push(a);
                }
                return Ok(());
            }
            let reply = match Reply::decode(&buf) {
                Ok(r) => r,
                Err(e) => {
                    self.stats.bad_replies += 1;
                    self.log("<-", &buf, &e.to_string());
                    mark(state, a, Some(format!("damaged reply to MST: {e}")));
                    return Ok(());
                }
            };
            if self.trace.is_some() {
                self.log("<-", &buf, &format!("status {} value {}", reply.status, reply.value));
            }
            let pending = state.iter().any(|s| s.0 == reply.module && s.1.is_some());
            if reply.host == HOST_ADDRESS && reply.op == op::MST && reply.ok() && pending {
                mark(state, reply.module, None);
                self.silent.retain(|x| *x != reply.module);
                if reply.module == a {
                    return Ok(());
                }
                // A late reply of a drive stopped earlier: keep waiting.
                continue;
            }
            self.stats.bad_replies += 1;
            let why = if reply.module == a && reply.op == op::MST && !reply.ok() {
                format!("refused MST: status {} ({})", reply.status, tmcl::status_text(reply.status))
            } else {
                format!(
                    "unexpected reply (drive {}, command {}, status {}) to MST",
                    reply.module, reply.op, reply.status
                )
            };
            mark(state, a, Some(why));
            return Ok(());
        }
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
        let deadline = Instant::now() + self.policy.timeout;
        // Replies to other drives or commands are stale (the late answers of
        // earlier attempts): discarded, and the wait goes on, so the
        // replies cannot stay one behind their requests.
        loop {
            let mut buf = [0u8; FRAME_LEN];
            let mut n =
                self.link.receive(&mut buf[..], deadline.saturating_duration_since(Instant::now())).map_err(io)?;
            if n > 0 && n < FRAME_LEN {
                // A reply is on the wire: the bus is half-duplex, so it is
                // read to its last byte before anything else is sent.
                let rest = wire_time(FRAME_LEN - n, self.policy.baud) + REPLY_LATENCY;
                n += self.link.receive(&mut buf[n..], rest).map_err(io)?;
            }
            match self.judge(cmd, &buf, n)? {
                Judged::Stale(why) => {
                    self.stats.bad_replies += 1;
                    self.log("!!", &[], &format!("{why}: stale, discarded"));
                }
                Judged::Done(a) => return Ok(a),
            }
        }
    }

    /// What one received frame (`n` bytes of `buf`) means for `cmd`.
    fn judge(&mut self, cmd: &Command, buf: &[u8; FRAME_LEN], n: usize) -> Result<Judged, BusError> {
        let done = |a| Ok(Judged::Done(a));
        if n < FRAME_LEN {
            self.stats.timeouts += 1;
            if self.trace.is_some() {
                self.log("<-", &buf[..n], "timeout");
            }
            return done(Attempt::Retry(format!(
                "timeout after {} ms ({n} of 9 bytes)",
                self.policy.timeout.as_millis()
            )));
        }
        if cmd.expects_version_string() {
            let (host, text) = tmcl::decode_version(buf);
            if self.trace.is_some() {
                self.log("<-", buf, &format!("version {text}"));
            }
            if host != HOST_ADDRESS {
                self.stats.bad_replies += 1;
                return done(Attempt::Retry(format!("version reply to host {host}, expected {HOST_ADDRESS}")));
            }
            // No checksum here: the "NNNNVnnn" shape is the only check.
            if !plausible_version(&buf[1..]) {
                self.stats.bad_replies += 1;
                return done(Attempt::Retry(format!("damaged version reply `{text}`")));
            }
            return done(Attempt::Good(Answer::Version(text)));
        }
        let reply = match Reply::decode(buf) {
            Ok(r) => r,
            Err(e) => {
                self.stats.bad_replies += 1;
                self.log("<-", buf, &e.to_string());
                return done(Attempt::Retry(e.to_string()));
            }
        };
        if self.trace.is_some() {
            self.log("<-", buf, &format!("status {} value {}", reply.status, reply.value));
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
            return Ok(Judged::Stale(w));
        }
        if reply.status == status::BAD_CHECKSUM {
            self.stats.bad_replies += 1;
            return done(Attempt::Retry("drive saw a damaged command (status 1)".into()));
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
        done(Attempt::Good(Answer::Reply(reply)))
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

    /// SGP: global parameter `p` of `bank` to `v`.
    pub fn set_global(&mut self, address: u8, p: u8, bank: u8, v: i32) -> Result<(), BusError> {
        self.value(Command::set_global(address, p, bank, v)).map(|_| ())
    }

    /// GGP: global parameter `p` of `bank`.
    pub fn get_global(&mut self, address: u8, p: u8, bank: u8) -> Result<i32, BusError> {
        self.value(Command::get_global(address, p, bank))
    }

    /// RFS of type `kind` (`tmcl::rfs`): the reply value (STATUS: non-zero
    /// while the search runs).
    pub fn reference_search(&mut self, address: u8, kind: u8) -> Result<i32, BusError> {
        self.value(Command::reference(address, kind))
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
        op::GGP | op::SGP => {
            format!("{} {}, bank {} (value {})", tmcl::op_name(cmd.op), cmd.kind, cmd.motor, cmd.value)
        }
        op::RFS => format!("RFS {}", ["START", "STOP", "STATUS"].get(cmd.kind as usize).unwrap_or(&"?")),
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
        d.policy = Policy::new(115_200, Duration::from_millis(50), 2).unwrap();
        let e = d.move_to(5, 10).unwrap_err();
        assert!(matches!(e, BusError::Lost { address: 5, attempts: 3, .. }), "{e}");
        assert_eq!(d.stats.timeouts, 3);
    }

    #[test]
    fn a_stale_reply_is_discarded_and_the_right_one_awaited() {
        // The late answer of an earlier request to drive 2 comes first.
        let mut d = Driver::new(Loopback::new(|f: &[u8; 9]| {
            let c = Command::decode(f).unwrap();
            let mut out = Reply { host: 2, module: 2, status: 100, op: c.op, value: 9 }.encode().to_vec();
            out.extend(Reply { host: 2, module: c.address, status: 100, op: c.op, value: 7 }.encode());
            out
        }));
        assert_eq!(d.get_param(1, 1), Ok(7));
        assert_eq!((d.stats.retries, d.stats.bad_replies), (0, 1));
    }

    #[test]
    fn a_reply_from_another_drive_is_not_accepted() {
        let mut d = Driver::new(Loopback::new(|f: &[u8; 9]| {
            let c = Command::decode(f).unwrap();
            Reply { host: 2, module: c.address + 1, status: 100, op: c.op, value: 0 }.encode().to_vec()
        }));
        d.policy = Policy::new(115_200, Duration::from_millis(50), 0).unwrap();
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

    /// Silence that costs real time: `receive` waits out its timeout.
    struct Slow<F: FnMut(&[u8; 9]) -> Vec<u8> + Send> {
        inner: Loopback<F>,
        pending: bool,
    }

    impl<F: FnMut(&[u8; 9]) -> Vec<u8> + Send> Transport for Slow<F> {
        fn clear_input(&mut self) -> std::io::Result<()> {
            self.inner.clear_input()
        }
        fn send(&mut self, frame: &[u8; 9]) -> std::io::Result<()> {
            self.inner.send(frame)?;
            self.pending = true;
            Ok(())
        }
        fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
            let n = self.inner.receive(buf, timeout)?;
            if n == 0 && std::mem::take(&mut self.pending) {
                std::thread::sleep(timeout);
            }
            Ok(n)
        }
    }

    #[test]
    fn settings_out_of_range_are_refused_with_the_range() {
        let ms = Duration::from_millis;
        assert!(Policy::new(115_200, ms(50), 3).is_ok());
        assert!(Policy::new(115_200, ms(5), 50).is_ok());
        let e = Policy::new(115_200, ms(50), 51).unwrap_err();
        assert!(e.contains("0..=50"), "{e}");
        for t in [0, 4, 251, 100_000] {
            let e = Policy::new(115_200, ms(t), 3).unwrap_err();
            assert!(e.contains("5..=120 ms"), "{e}");
        }
        // At 9600 baud two frames take 18.75 ms on the wire.
        let e = Policy::new(9_600, ms(10), 3).unwrap_err();
        assert!(e.contains("20..=120 ms at 9600 baud"), "{e}");
        for b in [0, 9_599, 1_000_001] {
            assert!(Policy::new(b, ms(50), 3).unwrap_err().contains("9600..=1000000"));
        }
    }

    #[test]
    fn the_stop_timeout_is_short_and_derived_from_the_wire_time() {
        let ms = Duration::from_millis;
        assert_eq!(Policy::default().stop_timeout(), ms(5));
        let slow = Policy::new(9_600, ms(100), 3).unwrap();
        assert_eq!(slow.stop_timeout(), 2 * wire_time(9, 9_600) + REPLY_LATENCY);
        assert_eq!(Policy::new(115_200, ms(5), 3).unwrap().stop_timeout(), ms(5));
        assert_eq!(Policy::new(19_200, ms(100), 3).unwrap().stop_timeout(), 2 * wire_time(9, 19_200) + REPLY_LATENCY);
    }

    #[test]
    fn many_retries_still_give_up_within_the_give_up_time() {
        for (timeout, attempts) in [(50, 5), (100, 2), (120, 2), (20, 12)] {
            let link = Slow { inner: Loopback::new(|_: &[u8; 9]| Vec::new()), pending: false };
            let mut d = Driver::new(link);
            d.policy = Policy::new(115_200, Duration::from_millis(timeout), 50).unwrap();
            let t0 = Instant::now();
            let e = d.actual(1).unwrap_err();
            let took = t0.elapsed();
            assert!(took <= GIVE_UP + Duration::from_millis(30), "{timeout} ms: lost after {took:?}");
            assert!(took <= d.policy.give_up() + Duration::from_millis(30), "{timeout} ms: {took:?}");
            match e {
                BusError::Lost { attempts: n, .. } => assert!(n <= attempts && n >= attempts - 1, "{timeout}: {n}"),
                e => panic!("{e}"),
            }
        }
    }

    #[test]
    fn the_stop_addresses_every_drive_once_before_any_retry() {
        let sent = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let log = sent.clone();
        let link = Slow {
            inner: Loopback::new(move |f: &[u8; 9]| {
                log.lock().unwrap().push(f[0]);
                if f[0] == 2 {
                    Vec::new()
                } else {
                    echo_ok(f)
                }
            }),
            pending: false,
        };
        let mut d = Driver::new(link);
        d.policy = Policy::new(115_200, Duration::from_millis(100), 50).unwrap();
        let t0 = Instant::now();
        let r = d.stop_all(&[2, 1, 3], 3, "test");
        assert_eq!(r[0].0, 2);
        assert!(r[0].1.as_deref().unwrap().contains("no MST reply within"), "{r:?}");
        assert_eq!(&r[1..], &[(1, None), (3, None)]);
        // One pass (5 ms for the dead drive), then two more to it alone.
        assert_eq!(*sent.lock().unwrap(), vec![2, 1, 3, 2, 2]);
        assert!(t0.elapsed() < Duration::from_millis(400), "{:?}", t0.elapsed());
    }

    #[test]
    fn a_late_stop_reply_confirms_its_drive() {
        // Drive 1's reply comes only after the next frame went out.
        let mut held: Option<Vec<u8>> = None;
        let link = Loopback::new(move |f: &[u8; 9]| {
            let c = Command::decode(f).unwrap();
            if c.address == 1 && held.is_none() {
                held = Some(echo_ok(f));
                return Vec::new();
            }
            let mut out = held.take().unwrap_or_default();
            out.extend(echo_ok(f));
            out
        });
        let mut d = Driver::new(link);
        let r = d.stop_all(&[1, 2], 1, "test");
        assert_eq!(r, vec![(1, None), (2, None)]);
    }

    #[test]
    fn a_drive_already_lost_is_stopped_last() {
        let sent = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let log = sent.clone();
        let link = Loopback::new(move |f: &[u8; 9]| {
            log.lock().unwrap().push(f[0]);
            if f[0] == 1 {
                Vec::new()
            } else {
                echo_ok(f)
            }
        });
        let mut d = Driver::new(link);
        assert!(matches!(d.actual(1), Err(BusError::Lost { address: 1, .. })));
        sent.lock().unwrap().clear();
        let r = d.stop_all(&[1, 2, 3], 1, "test");
        assert_eq!(*sent.lock().unwrap(), vec![2, 3, 1]);
        assert_eq!(r[0].0, 1);
        assert!(r[0].1.is_some());
        assert_eq!(&r[1..], &[(2, None), (3, None)]);
    }
}
