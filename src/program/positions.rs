//! The positions file (RON): the arrays filled by teaching (COORD + HOLD),
//! each element with its joint values (deg / mm) and the world pose they
//! give, plus the matrix of the scheme they were taught on, so a program
//! checked on another scheme is warned. Taught positions live here, never
//! in the program text. Written atomically: the teach pendant rewrites it
//! after every HOLD.

use crate::codes::Code;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::diag::Num;
use crate::diag::{Diagnostic, Report, Source};
use crate::kinematics::{Chain, Pose};
use crate::ron_tree::{self, Node, Step};
use crate::rules::{in_range, MAX_LENGTH};
use crate::scheme::{matrix::Matrix, Scheme};

/// Largest joint value (deg or mm) a positions file may hold.
pub const MAX_JOINT: f64 = MAX_LENGTH;
/// Largest world angle (deg) a positions file may hold.
pub const MAX_ANGLE: f64 = 360.0;

/// Why a positions file could not be used.
#[derive(Debug, Clone)]
pub enum LoadError {
    /// It cannot be read (not there, no permission).
    Unreadable(String),
    /// It was read and found wrong (not UTF-8 among them): located
    /// diagnostics in the file.
    Invalid(Box<Report>),
}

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

    /// Parses RON text and checks every number; the error is the first
    /// problem as `line:col: message`.
    pub fn parse(text: &str) -> Result<Positions, String> {
        Positions::read(&Source::new("", text), None).map_err(|r| {
            let d = &r.items[0];
            let (l, c) = d.span.as_ref().map_or((1, 1), |s| r.source.line_col(s.start));
            format!("{l}:{c}: [{}] {}", d.code, d.message)
        })
    }

    /// Reads a positions file (the teach pendant's loader); the error is
    /// `file:line:col: message` or why it cannot be read.
    pub fn load(path: &Path) -> Result<Positions, String> {
        Positions::load_for(path, None).map_err(|e| match e {
            LoadError::Unreadable(m) => m,
            LoadError::Invalid(r) => {
                let d = &r.items[0];
                format!("{}: [{}] {}", r.location(d), d.code, d.message)
            }
        })
    }

    /// The largest positions file read (64 MB).
    pub const MAX_FILE_BYTES: u64 = 64 << 20;

    /// The one loader of positions files every command uses: reads `path`
    /// and checks it with [`Positions::read`] against the scheme and chain
    /// it will run on, when given.
    pub fn load_for(path: &Path, on: Option<(&Scheme, &Chain)>) -> Result<Positions, LoadError> {
        // Not read whole into memory when it cannot be a positions file
        // (8 arrays of 1000 full-precision poses are well under 2 MB).
        let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        if len > Self::MAX_FILE_BYTES {
            return Err(LoadError::Unreadable(format!(
                "positions file {} is {} MB: over the {} MB a positions file may have",
                path.display(),
                len >> 20,
                Self::MAX_FILE_BYTES >> 20
            )));
        }
        let bytes = std::fs::read(path)
            .map_err(|e| LoadError::Unreadable(format!("cannot read positions file {}: {e}", path.display())))?;
        // Not UTF-8 is located at the first bad byte, as for every file.
        let source = Source::from_bytes(path.display().to_string(), bytes).map_err(LoadError::Invalid)?;
        Positions::read(&source, on).map_err(|r| LoadError::Invalid(Box::new(r)))
    }

    /// Parses positions text with located diagnostics: RON syntax and
    /// types (E01xx), every joint value and world coordinate finite and
    /// physical (E0402), and, when the file was taught on the scheme it is
    /// used with (same matrix), every taught element with one value per
    /// joint (E0401). On another matrix the joint values are not used (the
    /// world poses are, with warning E0520), so their count is not checked.
    pub fn read(source: &Source, on: Option<(&Scheme, &Chain)>) -> Result<Positions, Report> {
        let positions: Positions = crate::ron_file::parse(source)?;
        let tree = ron_tree::parse(&source.text);
        let dof = on.filter(|(scheme, _)| positions.matches(scheme)).map(|(_, chain)| chain.dof());
        let mut items = Vec::new();
        let arrays = tree.as_ref().map(|t| t.walk([ron_tree::Step::Key("arrays")]));
        if let Some((name, span)) = arrays.and_then(ron_tree::Node::repeated_key) {
            items.push(
                Diagnostic::error(Code::E0104, format!("array `{name}` is given twice"))
                    .at(span)
                    .label("again here")
                    .help("each array once: merge the two, or rename one"),
            );
        }
        for (name, elements) in &positions.arrays {
            for (i, t) in elements.iter().enumerate() {
                let Some(t) = t else { continue };
                let at = |field: &str, k: Option<usize>| element_span(tree.as_ref(), name, i, field, k);
                let element = format!("{name}[{}]", i + 1);
                if let Some(dof) = dof.filter(|d| *d != t.joints.len()) {
                    items.push(
                        Diagnostic::error(
                            Code::E0401,
                            format!("{element} has {} joint values, the scheme has {dof} joints", t.joints.len()),
                        )
                        .at(at("joints", None))
                        .label(format!("{element}.joints"))
                        .help(format!("give {dof} values (deg / mm), or re-teach {element} with the pendant (HOLD)")),
                    );
                }
                for (k, v) in t.joints.iter().enumerate() {
                    if !in_range(*v, -MAX_JOINT, MAX_JOINT) {
                        items.push(
                            Diagnostic::error(Code::E0402, format!("{element}: joint J{} is {}", k + 1, Num(*v)))
                                .at(at("joints", Some(k)))
                                .label(format!("{element}.joints[{k}]"))
                                .help(format!("joint values are finite deg / mm in -{MAX_JOINT}..{MAX_JOINT}")),
                        );
                    }
                }
                for (k, v) in t.world.iter().enumerate() {
                    let (limit, unit) = if k < 3 { (MAX_LENGTH, "mm") } else { (MAX_ANGLE, "deg") };
                    if !in_range(*v, -limit, limit) {
                        let axis = ["x", "y", "z", "rx", "ry", "rz"][k];
                        items.push(
                            Diagnostic::error(Code::E0402, format!("{element}: world {axis} is {} {unit}", Num(*v)))
                                .at(at("world", Some(k)))
                                .label(format!("{element}.world[{k}]"))
                                .help(format!("world {axis} is a finite {unit} value in -{limit}..{limit}")),
                        );
                    }
                }
            }
        }
        if items.is_empty() {
            Ok(positions)
        } else {
            Err(Report::new(source.clone(), items))
        }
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

/// The text of `arrays[name][index].field[k]`, or of the nearest
/// enclosing value the file has.
fn element_span(tree: Option<&Node>, name: &str, index: usize, field: &str, k: Option<usize>) -> Range<usize> {
    let Some(root) = tree else { return 0..0 };
    let path = [Step::Key("arrays"), Step::Key(name), Step::Index(index), Step::Key(field)];
    root.walk(path.into_iter().chain(k.map(Step::Index))).span.clone()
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

    /// Bad numbers are located at their text, whether an element is
    /// written bare or as `Some(..)`, under an array name that is data.
    #[test]
    fn bad_values_point_at_their_text() {
        for element in
            ["(joints: [1, 2], world: (1, 2, 3, 0, 0, inf))", "Some((joints: [1, 2], world: (1, 2, 3, 0, 0, inf)))"]
        {
            let text = format!("(\n  arrays: {{\n    \"PICK\": [None,\n      {element},\n    ],\n  }},\n)\n");
            let col = text.lines().nth(3).unwrap().find("inf").unwrap() + 1;
            let err = Positions::parse(&text).unwrap_err();
            assert_eq!(err, format!("4:{col}: [E0402] PICK[2]: world rz is inf deg"), "{text}");
        }
    }

    /// A map keeps the last of two equal keys; the file is refused instead,
    /// at the second one, so a taught array is never silently dropped.
    #[test]
    fn an_array_given_twice_is_refused_at_its_second_name() {
        let text = "(\n  arrays: {\n    \"PICK\": [None],\n    \"PICK\": [None, None],\n  },\n)\n";
        let err = Positions::parse(text).unwrap_err();
        assert_eq!(err, "4:5: [E0104] array `PICK` is given twice");
    }
}
