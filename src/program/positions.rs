//! The positions file (RON): the arrays filled by teaching (COORD + HOLD),
//! each element with its joint values (deg / mm) and the world pose they
//! give, plus the matrix of the scheme they were taught on, so a program
//! checked on another scheme is warned. Taught positions live here, never
//! in the program text. Written atomically: the teach pendant rewrites it
//! after every HOLD.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::kinematics::{Chain, Pose};
use crate::scheme::{matrix::Matrix, Scheme};

/// One taught position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Taught {
    /// Joint values, deg (revolute) / mm (prismatic).
    pub joints: Vec<f64>,
    /// Tool pose they give: x, y, z (mm), rx, ry, rz (deg).
    pub world: [f64; 6],
}

/// The whole file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Positions {
    /// Name of the scheme taught on (informative).
    #[serde(default)]
    pub scheme: String,
    /// The scheme's matrix rows (types, places, orientations).
    #[serde(default)]
    pub matrix: Vec<Vec<u8>>,
    /// Array name (upper case) -> elements, `None` = not taught yet.
    #[serde(default)]
    pub arrays: BTreeMap<String, Vec<Option<Taught>>>,
}

impl Positions {
    /// Which positions file a program uses: `--positions` when given, else
    /// the program's `USES "file"`, relative to the program's directory.
    pub fn path_for(explicit: Option<&Path>, program: &Path, uses: Option<&str>) -> Option<std::path::PathBuf> {
        explicit.map(Path::to_path_buf).or_else(|| uses.map(|f| program.parent().unwrap_or(Path::new("")).join(f)))
    }

    /// An empty file for `scheme`.
    pub fn for_scheme(scheme: &Scheme) -> Positions {
        Positions { scheme: scheme.name.clone(), matrix: Matrix::of(scheme).rows().to_vec(), arrays: BTreeMap::new() }
    }

    /// Parses RON text; the error carries line:col.
    pub fn parse(text: &str) -> Result<Positions, String> {
        ron::from_str(text).map_err(|e| format!("{}:{}: {}", e.position.line, e.position.col, e.code))
    }

    pub fn load(path: &Path) -> Result<Positions, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Positions::parse(&text).map_err(|e| format!("{}:{e}", path.display()))
    }

    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new().depth_limit(4).indentor("  ".into());
        ron::ser::to_string_pretty(self, cfg).expect("positions serialize")
    }

    /// Writes the file atomically (readers never see half a file).
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        crate::fsutil::write_atomic(path, self.to_ron().as_bytes())
    }

    /// True when the file was taught on a scheme with the same matrix.
    pub fn matches(&self, scheme: &Scheme) -> bool {
        self.matrix == Matrix::of(scheme).rows().to_vec()
    }

    /// Element `index` (1-based) of array `name`, if taught.
    pub fn get(&self, name: &str, index: usize) -> Option<&Taught> {
        self.arrays.get(&name.to_ascii_uppercase())?.get(index.checked_sub(1)?)?.as_ref()
    }

    /// Makes sure array `name` has at least `size` elements.
    pub fn declare(&mut self, name: &str, size: usize) {
        let a = self.arrays.entry(name.to_ascii_uppercase()).or_default();
        if a.len() < size {
            a.resize(size, None);
        }
    }

    /// HOLD: stores joint values `q` (internal units) into element `index`
    /// (1-based) of `name`, with the pose FK gives for them.
    pub fn teach(&mut self, chain: &Chain, name: &str, index: usize, q: &[f64]) {
        let index = index.max(1);
        self.declare(name, index);
        let p = Pose::from_iso(&chain.fk_tool(q));
        let taught =
            Taught { joints: chain.to_user(q), world: [p.xyz[0], p.xyz[1], p.xyz[2], p.rpy[0], p.rpy[1], p.rpy[2]] };
        self.arrays.get_mut(&name.to_ascii_uppercase()).expect("declared")[index - 1] = Some(taught);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_ron() {
        let mut p =
            Positions { scheme: "s".into(), matrix: vec![vec![1, 2], vec![1, 1], vec![1, 1]], ..Default::default() };
        p.declare("pick", 3);
        p.arrays.get_mut("PICK").unwrap()[1] =
            Some(Taught { joints: vec![1.0, 2.0], world: [1.0, 2.0, 3.0, 0.0, 0.0, 90.0] });
        let back = Positions::parse(&p.to_ron()).unwrap();
        assert_eq!(back, p);
        assert!(back.get("Pick", 2).is_some());
        assert!(back.get("PICK", 1).is_none());
        assert!(back.get("PICK", 0).is_none());
    }
}
