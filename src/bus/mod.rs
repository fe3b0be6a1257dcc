//! The serial bus: TMCL codec, transports, the driver with retries, joint
//! mapping, the drive emulator and the motion executor behind `modarm run`.

pub mod driver;
pub mod emulator;
pub mod executor;
pub mod mapping;
pub mod tmcl;
pub mod transport;
