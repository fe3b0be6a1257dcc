//! The jog vocabulary: coordinates (modes), what a jog moves (axes), speeds
//! and the largest jog one command may ask for.

use serde::Serialize;

/// Jog coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// One joint at a time.
    Joint,
    /// Translations and rotations along the world axes (rotations about
    /// the tool point).
    World,
    /// Along the axes fixed to the last link.
    Tool,
}

impl Mode {
    pub fn parse(text: &str) -> Option<Mode> {
        match text.to_ascii_lowercase().as_str() {
            "joint" | "j" => Some(Mode::Joint),
            "world" | "w" => Some(Mode::World),
            "tool" | "t" => Some(Mode::Tool),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::Joint => "JOINT",
            Mode::World => "WORLD",
            Mode::Tool => "TOOL",
        }
    }

    /// The next mode (JOINT -> WORLD -> TOOL -> JOINT).
    pub fn next(self) -> Mode {
        match self {
            Mode::Joint => Mode::World,
            Mode::World => Mode::Tool,
            Mode::Tool => Mode::Joint,
        }
    }
}

/// Speed: 1/4, 1/2, 3/4 or 1 of maximum, held as quarters 1..=4.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Speed(u8);

impl Speed {
    pub const FULL: Speed = Speed(4);
    pub const VALID: &'static str = "1/4, 1/2, 3/4 or 1";

    pub fn parse(text: &str) -> Option<Speed> {
        match text.trim() {
            "1/4" | "0.25" | ".25" | "25%" => Some(Speed(1)),
            "1/2" | "2/4" | "0.5" | ".5" | "50%" => Some(Speed(2)),
            "3/4" | "0.75" | ".75" | "75%" => Some(Speed(3)),
            "1" | "1/1" | "4/4" | "1.0" | "100%" | "full" => Some(Speed(4)),
            _ => None,
        }
    }

    pub fn fraction(self) -> f64 {
        f64::from(self.0) / 4.0
    }

    pub fn name(self) -> &'static str {
        ["1/4", "1/2", "3/4", "1"][usize::from(self.0.clamp(1, 4)) - 1]
    }

    /// The next speed, 1 wrapping to 1/4.
    pub fn next(self) -> Speed {
        Speed(self.0 % 4 + 1)
    }
}

/// What a jog moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JogAxis {
    /// Joint k (0-based).
    Joint(usize),
    /// Translation along x, y, z (0..3) of the mode's axes, mm.
    Move(usize),
    /// Rotation about x, y, z (0..3) of the mode's axes, deg.
    Turn(usize),
}

impl JogAxis {
    pub const CARTESIAN: &'static str = "x, y, z, rx, ry, rz";

    /// `j3`, `x`, `rz`, ...
    pub fn parse(text: &str) -> Option<JogAxis> {
        let t = text.to_ascii_lowercase();
        let cart = ["x", "y", "z"];
        if let Some(i) = cart.iter().position(|c| *c == t) {
            return Some(JogAxis::Move(i));
        }
        if let Some(i) = ["rx", "ry", "rz"].iter().position(|c| *c == t) {
            return Some(JogAxis::Turn(i));
        }
        let k: usize = t.strip_prefix('j')?.parse().ok()?;
        k.checked_sub(1).map(JogAxis::Joint)
    }

    pub fn name(self) -> String {
        match self {
            JogAxis::Joint(k) => format!("J{}", k + 1),
            JogAxis::Move(i) => ["X", "Y", "Z"][i].into(),
            JogAxis::Turn(i) => ["RX", "RY", "RZ"][i].into(),
        }
    }
}

/// Largest jog of one command, mm (translations, prismatic joints) / deg
/// (rotations, revolute joints): a full turn, a metre.
pub const MAX_JOG_MM: f64 = 1000.0;
pub const MAX_JOG_DEG: f64 = 360.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_speeds_modes_and_axes() {
        assert_eq!(Speed::parse("3/4").map(Speed::fraction), Some(0.75));
        assert_eq!(Speed::parse("2"), None);
        assert_eq!(Speed(4).next().name(), "1/4");
        assert_eq!(Mode::parse("TOOL"), Some(Mode::Tool));
        assert_eq!(JogAxis::parse("j3"), Some(JogAxis::Joint(2)));
        assert_eq!(JogAxis::parse("RZ"), Some(JogAxis::Turn(2)));
        assert_eq!(JogAxis::parse("j0"), None);
        assert_eq!(JogAxis::parse("w"), None);
    }
}
