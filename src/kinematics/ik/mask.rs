//! Which pose components a solve (or a jog) must match, and in which axes.

/// Axes in which a twist or a mask is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axes {
    /// The world frame (z up).
    #[default]
    World,
    /// The tool frame (of the target pose, for IK masks; of the current
    /// pose, for differential steps).
    Tool,
}

/// Which pose components must be matched: `[x, y, z, rx, ry, rz]`, the
/// rotation components being those of the rotation vector (axis x angle)
/// of the remaining error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask {
    pub components: [bool; 6],
    pub axes: Axes,
}

impl Default for Mask {
    fn default() -> Self {
        Mask::FULL
    }
}

impl Mask {
    /// The full pose.
    pub const FULL: Mask = Mask { components: [true; 6], axes: Axes::World };
    /// Position only (any orientation).
    pub const POSITION: Mask = Mask { components: [true, true, true, false, false, false], axes: Axes::World };

    /// Parses six 0/1 flags `x y z rx ry rz` (spaces or commas).
    pub fn parse(text: &str, axes: Axes) -> Result<Mask, String> {
        let flags: Vec<&str> = text.split(|c: char| c.is_whitespace() || c == ',').filter(|t| !t.is_empty()).collect();
        if flags.len() != 6 {
            return Err(format!("a mask has 6 flags `x y z rx ry rz` (0 or 1), found {}", flags.len()));
        }
        let mut components = [false; 6];
        for (c, f) in components.iter_mut().zip(&flags) {
            *c = match *f {
                "1" => true,
                "0" => false,
                other => return Err(format!("mask flag `{other}` is not 0 or 1")),
            };
        }
        if !components.iter().any(|c| *c) {
            return Err("the mask selects no component; set at least one flag to 1".into());
        }
        Ok(Mask { components, axes })
    }

    /// True when any rotation component is constrained.
    pub fn has_rotation(&self) -> bool {
        self.components[3..].iter().any(|c| *c)
    }

    /// True when any position component is constrained.
    pub fn has_position(&self) -> bool {
        self.components[..3].iter().any(|c| *c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mask_parse() {
        assert_eq!(Mask::parse("1 1 1 0 0 0", Axes::World).unwrap(), Mask::POSITION);
        assert!(Mask::parse("1 1 1", Axes::World).is_err());
        assert!(Mask::parse("1 1 1 0 0 2", Axes::World).is_err());
        assert!(Mask::parse("0,0,0,0,0,0", Axes::World).is_err());
    }
}
