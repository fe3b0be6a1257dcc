//! The registry of every stable diagnostic code (E01xx-E05xx) and of the
//! dry run's problem kinds, each with its meaning. The code refers to
//! these entries, never to string literals, and GRAMMAR.md's "Diagnostics
//! (stable codes)" tables are [`markdown`] of them (a test compares).
//! Scripts and documentation refer to the codes: never renumber, only add.

use serde::Serialize;

/// How bad a diagnostic or problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

/// Declares [`Code`] and its table from one list, so a code cannot exist
/// without its meaning.
macro_rules! codes {
    ($($group:literal { $($code:ident => $meaning:literal,)* })*) => {
        /// A stable diagnostic code.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Code {
            $($($code,)*)*
        }

        impl Code {
            /// Every code, in order.
            pub const ALL: &'static [Code] = &[$($(Code::$code,)*)*];

            /// The code as printed, e.g. `"E0301"`.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $($(Code::$code => stringify!($code),)*)*
                }
            }

            /// What it reports, as the documentation says it.
            pub const fn meaning(self) -> &'static str {
                match self {
                    $($(Code::$code => $meaning,)*)*
                }
            }

            /// The input it is about (the documentation's grouping).
            pub const fn group(self) -> &'static str {
                match self {
                    $($(Code::$code => $group,)*)*
                }
            }
        }
    };
}

codes! {
    "every file" {
        E0100 => "not UTF-8 text (at the first bad byte)",
        E0101 => "RON syntax error, or the file ends inside a bracket",
        E0102 => "unknown field (the help lists the valid ones)",
        E0103 => "missing field",
        E0104 => "field given twice",
        E0105 => "unknown variant (the help lists the valid ones)",
        E0106 => "value of the wrong type or length",
        E0107 => "a scheme gives both `modules` and `matrix`",
    }
    "catalogue" {
        E0110 => "module type number used twice (the base included)",
        E0111 => "joint limits empty (min not below max)",
        E0112 => "joint speed 0.1..=100000 deg/s (mm/s), acceleration 0.1..=1000000 deg/s² (mm/s²) or counts per unit 1..=1000000 out of range",
        E0113 => "joint axis is the zero vector",
        E0114 => "place normal and x zero or parallel",
        E0115 => "number not finite or out of range: coordinates and sizes ±10000 mm, joint limits ±3600 deg / ±10000 mm and within the drive's 32-bit counts, masses 0..1000 kg",
        E0116 => "body with a non-positive size or radius, or a cylinder without length",
        E0117 => "the base has a joint",
        E0118 => "place number given twice on one module",
        E0119 => "body mass not finite and above 0, or the bodies' masses not adding up to the module's mass",
        E0120 => "body inertia not finite, not positive definite, or breaking the triangle inequality",
        E0121 => "rated or maximum joint torque (force) not finite and above 0, only one of them given, or the maximum below the rated",
        E0125 => "base height not finite or outside 1..=2000 mm",
        E0126 => "a height on a module type other than the base",
        E0127 => "the base's height is not the top of its bodies, or a body standing on the floor that cannot grow with it (not a box or an upright cylinder or capsule)",
        E0128 => "drive profile setting out of range: clock 1..=32 MHz, microsteps 0..=8, pulse_div and ramp_div 0..=13",
        E0129 => "the joint's max speed outside the drive's speed range at its profile",
        E0130 => "the joint's max acceleration outside the drive's acceleration range at its profile",
    }
    "scheme matrix" {
        E0201 => "matrix entry is not a module number",
        E0202 => "the matrix does not have 3 rows",
        E0203 => "matrix rows of different lengths",
        E0204 => "the matrix has no modules",
    }
    "scheme" {
        E0301 => "unknown module type",
        E0302 => "the parent module has no such place",
        E0303 => "orientation not one of 1..4",
        E0304 => "a first-only module (the base's) later in the chain",
        E0305 => "more actuated modules than one bus drives (8)",
        E0306 => "joint override for a joint the scheme does not have",
        E0307 => "bus address not in 1..8",
        E0308 => "two joints on one bus address",
        E0309 => "joint override min or max outside the module's limits",
        E0310 => "joint limits empty (min not below max)",
        E0311 => "home with another number of values than joints",
        E0312 => "home value outside its joint's limits (or 0 outside them when home is not given)",
        E0313 => "the last module has no such place for the tool",
        E0314 => "the scheme has no modules",
        E0315 => "at home, two modules overlap (shapes within the clearance, centres within the minimum distance) or a module is in an obstacle",
        E0316 => "at home, a module reaches below the floor",
        E0317 => "collision distance not in 0..1000 mm",
        E0318 => "joint overridden twice",
        E0319 => "allowed collision pair does not name two modules",
        E0320 => "obstacle with a non-positive size or radius, or a cylinder without length",
        E0321 => "I/O port on a drive the bus does not have",
        E0322 => "I/O port not in 0..7",
        E0323 => "I/O number mapped twice",
        E0324 => "the gripper on an output `io.outputs` does not map",
        E0325 => "tool offset or obstacle coordinate or size not finite within ±10000 mm, or tool angle not within ±360 deg",
        E0326 => "I/O number not in 1..64",
        E0327 => "reference settings for a joint the scheme does not have, or given twice",
        E0328 => "reference speed not above 0 and within the joint's max speed, or the switch's joint value outside the joint's limits",
        E0329 => "reference order that does not list each joint with reference settings once",
        E0330 => "tool payload mass not finite in 0..1000 kg, or its centre of mass not a finite offset within ±10000 mm",
        E0335 => "base height not finite or outside the catalogue base's own height..=2000 mm",
        E0336 => "base height for a catalogue whose base has none",
        E0337 => "warning: `scheme encode` leaves out the base height (the matrix has no room for it)",
        E0338 => "note: the matrix is not in canonical form (`scheme canon` prints the same arm's canonical matrix; not an error)",
    }
    "positions file and input script" {
        E0401 => "positions element with another number of joint values than the scheme's joints (same matrix)",
        E0402 => "positions value not finite or out of range (joints ±10000, world x y z ±10000 mm, rx ry rz ±360 deg)",
        E0410 => "input script line not `TIME IN N ON|OFF`",
        E0411 => "input script time not finite in 0..1000000 s",
        E0412 => "input script input not in 1..64",
    }
    "design request and targets file" {
        E0420 => "`design`: no module types to build from (an empty `--types`, or a type the catalogue does not have)",
        E0421 => "`design`: `--max-modules` not in 1..=16",
        E0422 => "`design`: the module types make more joints than the bus's 8 drives at `--max-modules` (only rotation modules)",
        E0423 => "targets file that cannot be read, or holds no target",
        E0424 => "targets line not `x y z rx ry rz` (`x y z` with `--position-only`): a word that is not a number, or another count",
        E0425 => "target value not finite or out of range (x y z ±10000 mm, rx ry rz ±360 deg)",
        E0426 => "payload (`--payload`) not a finite mass in 0..=1000 kg",
    }
    "program" {
        E0501 => "unexpected character",
        E0502 => "unterminated string",
        E0503 => "unknown command (with \"did you mean\")",
        E0504 => "expected X, found Y",
        E0505 => "END without an open block",
        E0506 => "block never closed",
        E0507 => "undefined point or array (with \"did you mean\")",
        E0508 => "literal index out of range",
        E0509 => "array element not taught yet",
        E0510 => "unknown SUB (with \"did you mean\")",
        E0511 => "recursive CALL",
        E0512 => "SPEED not one of 1/4, 1/2, 3/4, 1",
        E0513 => "wrong arity: J() vs the scheme's joints, W() not 6 values",
        E0514 => "defined twice / given twice",
        E0515 => "array used without index, or a POINT indexed",
        E0516 => "misplaced (ELSE outside IF, nested SUB, declaration inside a block)",
        E0518 => "unknown variable",
        E0520 => "warning: positions taught on a scheme with another matrix",
        E0521 => "malformed number",
        E0522 => "joint Jk the scheme does not have",
        E0523 => "the positions file `USES` names cannot be read (at the `USES` line; a malformed one gets the file's own E01xx/E040x codes)",
        E0524 => "value out of range (see \"Numbers and their ranges\")",
        E0525 => "division by zero, or a result too large to be a number",
        E0526 => "over a limit of the dry run (commands, simulated time)",
        E0530 => "unknown function (with \"did you mean\")",
        E0531 => "wrong number of arguments to a function",
        E0532 => "type mismatch: a pose where a number is expected, or a number where a pose is",
        E0533 => "a variable assigned a number in one place and a pose in another",
        E0534 => "a variable used before any assignment (on every path to the use)",
        E0535 => "SET or HERE of a POINT, a COORD array, a FOR variable in scope or a word of the language; SET, HERE or FOR of a joint's name (J1, J2, ...)",
        E0540 => "BLEND radius out of range or not a number: valid 0..=1000 mm",
        E0541 => "MOVEC: two of its points (start, via, target) coincide",
        E0542 => "MOVEC: start, via and target on one line: no arc",
        E0543 => "MOVEC: the arc's circle is larger than the arm's reach",
        E0544 => "warning: a blend cannot be followed (the path there is out of reach or limits): exact stop at that target",
    }
    "commands (the `--format json` error records of what is not a file's text)" {
        E0601 => "a command-line value is wrong, or a file cannot be read (exit 2)",
        E0602 => "the input was read and is wrong at run time: a joint outside its limits, a chain that cannot be built or solved (exit 1)",
        E0603 => "a line of an `ik --batch` file is not a pose (exit 1)",
        E0604 => "a command of the teach pendant's line mode was refused",
        E0605 => "a program's I/O command has no mapping onto the drives (`run`)",
        E0606 => "drives not referenced since they powered up (`run`, `bus move`, `teach --port`: run `bus zero` or `bus reference`)",
        E0607 => "a planned speed or acceleration outside a drive's range at its profile (`run`, `bus move`, `teach --port`; nothing moved)",
        E0608 => "a drive did not take its profile: a setting read back (GAP) differs from the one set (SAP) (`run`, `bus move`, `teach --port`; nothing moved)",
        E0610 => "`run`: the rest of the program, re-checked from the pose a HERE measured, has an error; the run stops at rest at that HERE",
    }
    "program size" {
        E0700 => "a program text over 4 GiB (the syntax tree's spans are 32-bit)",
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Code {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// Compares with the printed form, as scripts see it.
impl PartialEq<&str> for Code {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// Declares [`ProblemKind`] and its table from one list.
macro_rules! kinds {
    ($($kind:ident = $name:literal, $severity:ident => $meaning:literal,)*) => {
        /// What went wrong during a dry run (the `kind` of a problem
        /// record). Its severity is part of its definition.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ProblemKind {
            $($kind,)*
        }

        impl ProblemKind {
            /// Every kind, in the documentation's order.
            pub const ALL: &'static [ProblemKind] = &[$(ProblemKind::$kind,)*];

            /// The kind as printed, e.g. `"joint-limit"`.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $(ProblemKind::$kind => $name,)*
                }
            }

            pub const fn severity(self) -> Severity {
                match self {
                    $(ProblemKind::$kind => Severity::$severity,)*
                }
            }

            pub const fn meaning(self) -> &'static str {
                match self {
                    $(ProblemKind::$kind => $meaning,)*
                }
            }
        }
    };
}

kinds! {
    Unreachable = "unreachable", Error => "IK finds no joint values for the target (the closest is given)",
    JointLimit = "joint-limit", Error => "a joint would leave its limits (at the target, or on a straight line)",
    LineNotFollowable = "line-not-followable", Error => "a straight line cannot be followed (singularity, out of reach)",
    Collision = "collision", Error => "two modules, a module and the floor, or a module and an obstacle come too close during a motion",
    NotTaught = "not-taught", Error => "the array element has not been taught (positions file)",
    IndexOutOfRange = "index-out-of-range", Error => "a computed array index outside the array",
    WaitTimeout = "wait-timeout", Error => "`WAIT IN ... TIMEOUT`: the input did not arrive in time",
    WaitForever = "wait-forever", Error => "`WAIT IN` without TIMEOUT on an input that never arrives: the program would hang",
    UnknownSub = "unknown-sub", Error => "CALL of a SUB that does not exist",
    Recursion = "recursion", Error => "subroutine calls nested too deeply",
    Unsupported = "unsupported", Error => "the motion needs the Cartesian solver, which this build lacks",
    BadValue = "bad-value", Error => "a computed value out of its range (E0524) or without a value (E0525)",
    Limit = "limit", Error => "a limit of the dry run ended it (E0526)",
    Unassigned = "unassigned", Error => "a variable used before the run assigned it (on this path)",
    BadFrame = "bad-frame", Error => "FRAME(o, x, y) of coincident or collinear points: no frame",
    Overload = "overload", Error => "a joint needs more torque (force) than its maximum during a motion or holding still (the catalogue's `max_effort`)",
    OverloadRated = "overload-rated", Warning => "a joint needs more than its rated (continuous) torque or force during a motion (the catalogue's `rated_effort`)",
    BadArc = "bad-arc", Error => "MOVEC of coincident or collinear points, or an arc larger than the reach (E0541-E0543)",
    BlendNotFollowed = "blend-not-followed", Warning => "a blend that cannot be followed: the arm stops exactly at that target (E0544)",
    Singular = "singular", Warning => "a move ends close to a singularity: straight moves from there may not be followable",
}

impl std::fmt::Display for ProblemKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for ProblemKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// Compares with the printed form, as scripts see it.
impl PartialEq<&str> for ProblemKind {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// The documentation's tables of both registries (GRAMMAR.md
/// "Diagnostics (stable codes)"), one row per entry.
pub fn markdown() -> String {
    let mut out = String::from("| code  | input | meaning |\n|-------|-------|---------|\n");
    for c in Code::ALL {
        out.push_str(&format!("| {c} | {} | {} |\n", c.group(), escape(c.meaning())));
    }
    out.push_str("\nProblem kinds of the dry run (`check`, `render --program`, `run`):\n\n");
    out.push_str("| kind | severity | meaning |\n|------|----------|---------|\n");
    for k in ProblemKind::ALL {
        let severity = match k.severity() {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        out.push_str(&format!("| `{k}` | {severity} | {} |\n", escape(k.meaning())));
    }
    out
}

/// A `|` inside a table cell.
fn escape(s: &str) -> String {
    s.replace('|', "\\|")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_ordered_and_grouped_by_hundreds() {
        assert!(Code::ALL.windows(2).all(|w| w[0].as_str() < w[1].as_str()));
        for c in Code::ALL {
            let s = c.as_str();
            assert!(s.len() == 5 && s.starts_with("E0") && s[1..].bytes().all(|b| b.is_ascii_digit()), "{s}");
        }
        assert_eq!(serde_json::to_string(&Code::E0301).unwrap(), "\"E0301\"");
        assert_eq!(serde_json::to_string(&ProblemKind::JointLimit).unwrap(), "\"joint-limit\"");
        assert_eq!(ProblemKind::Singular.severity(), Severity::Warning);
    }
}
