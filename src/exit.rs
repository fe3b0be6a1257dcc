//! Exit codes, public and stable (documented in README.md and the man pages).

/// Everything went as asked.
pub const OK: u8 = 0;
/// The input was read and found wrong: invalid scheme, parse or validation
/// errors, out-of-limit joints, collisions, unreachable targets.
pub const INVALID: u8 = 1;
/// Usage error or unreadable file.
pub const USAGE: u8 = 2;
/// Hardware or bus fault.
pub const BUS: u8 = 3;
/// Stopped for safety (emergency stop).
pub const SAFETY: u8 = 4;
