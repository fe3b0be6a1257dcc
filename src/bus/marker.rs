//! Referenced since power-up, or not. A stepper drive's position counter
//! starts at 0 wherever the joint stands, so after a power cycle the
//! counts no longer say where the joint is. `bus zero` and `bus reference`
//! leave a marker on every drive that a power cycle erases, and the
//! commands that move the arm refuse drives without it.
//!
//! The marker is TMCL user variable 255 (global parameter 255 of bank 2,
//! SGP/GGP) set to [`VALUE`]. User variables live in RAM and read 0 after
//! power-up; only the lowest ones can be stored in EEPROM (STGP) to be
//! restored at start-up, and modarm never stores it, so a restarted drive
//! always reads 0 there. An axis parameter would not do: their power-up
//! values can be stored too (STAP) and every one of them means something
//! to the motion.

use super::driver::{BusError, Driver};
use super::tmcl::bank;
use super::transport::Transport;

/// The user variable holding the marker.
pub const VARIABLE: u8 = 255;
/// Its value when referenced ("moda" in ASCII): 0 is what power-up leaves.
pub const VALUE: i32 = 0x6d6f_6461;

/// Sets the marker on drive `address` and reads it back.
pub fn set<T: Transport>(d: &mut Driver<T>, address: u8) -> Result<(), BusError> {
    d.set_global(address, VARIABLE, bank::USER, VALUE)?;
    let back = d.get_global(address, VARIABLE, bank::USER)?;
    if back == VALUE {
        Ok(())
    } else {
        Err(BusError::Io(format!("drive {address} reads user variable {VARIABLE} as {back} right after SGP {VALUE}")))
    }
}

/// The drives among `addresses` that answer without the marker: restarted
/// (or never referenced) since `bus zero` / `bus reference`. A drive that
/// refuses GGP counts as not referenced; one that does not answer is left
/// to the caller's preflight, which names it as missing.
pub fn unreferenced<T: Transport>(d: &mut Driver<T>, addresses: &[u8]) -> Vec<u8> {
    addresses
        .iter()
        .copied()
        .filter(|a| match d.get_global(*a, VARIABLE, bank::USER) {
            Ok(v) => v != VALUE,
            Err(BusError::Protocol { .. }) => true,
            Err(_) => false,
        })
        .collect()
}
