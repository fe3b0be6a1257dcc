//! The teach pendant: jog the arm in JOINT, WORLD or TOOL axes at 1/4..1
//! speed and HOLD positions into the program's COORD arrays. One core
//! ([`pendant`]) with two front ends: a full-screen terminal UI ([`tui`])
//! and a line mode for scripts ([`line`]).

pub mod drives;
pub mod line;
pub mod pendant;

pub use pendant::{Declared, Drives, JogAxis, JogOutcome, Mode, Pendant, Speed, State, TeachError};
pub mod tui;
