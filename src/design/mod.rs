//! `modarm design`: the arms with the fewest modules that reach every
//! target pose, hold the payload there within every joint's rated effort
//! and are free of collisions (self and floor) at the solutions; then the
//! lowest torque utilisation, then the shortest cycle. A branch and bound
//! over the exact enumeration of `space` ([`search`]); the ranking and the
//! records shards write and `--merge` reads are in [`result`], the
//! targets file in [`targets`], the head start that shows a good arm
//! early in [`scout`].

pub mod orient;
pub mod result;
pub mod scout;
pub mod search;
pub mod targets;

use std::ops::RangeInclusive;

pub use result::{merge, Found};
pub use search::{Design, Outcome, Progress};
pub use targets::Target;

use crate::codes::Code;
use crate::scheme::MAX_PAYLOAD;
use crate::space::enumerate::MAX_MODULES;

/// What to design for.
#[derive(Debug, Clone)]
pub struct Request {
    pub targets: Vec<Target>,
    /// Targets are positions; any orientation will do.
    pub position_only: bool,
    /// Payload at the tool (kg); none: the arm's own weight only.
    pub payload: Option<f64>,
    /// Search 1..=this many modules.
    pub max_modules: usize,
    /// Module types (None: every type of the catalogue).
    pub types: Option<Vec<u8>>,
    /// Joint count (None: any the bus drives).
    pub joints: Option<RangeInclusive<usize>>,
    /// How many ranked arms to keep.
    pub top: usize,
    /// Shard K of N (1-based).
    pub shard: (usize, usize),
    /// Sample the space for a good arm before the exact levels
    /// ([`scout`]): for someone watching, or a time limit.
    pub scout: bool,
    /// Stop the exact levels then, with the best arms seen.
    pub deadline: Option<std::time::Instant>,
}

/// An impossible request, each with its stable code.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error("no module types to build from: {0}")]
    Types(String),
    #[error("--max-modules {0}: an arm has 1..={MAX_MODULES} modules")]
    Modules(usize),
    #[error("{0}")]
    TooManyJoints(String),
    #[error("--payload {0}: a payload is a finite mass in 0..={MAX_PAYLOAD} kg")]
    Payload(f64),
    /// `--joints` that no scheme of 1..=N modules of the types meets.
    #[error("{0}")]
    Joints(String),
}

impl DesignError {
    /// The registry code (`Joints` is a plain usage error).
    pub fn code(&self) -> Option<Code> {
        match self {
            DesignError::Types(_) => Some(Code::E0420),
            DesignError::Modules(_) => Some(Code::E0421),
            DesignError::TooManyJoints(_) => Some(Code::E0422),
            DesignError::Payload(_) => Some(Code::E0426),
            DesignError::Joints(_) => None,
        }
    }

    /// What would be valid.
    pub fn help(&self) -> String {
        match self {
            DesignError::Types(_) => "give --types as type numbers of the catalogue, e.g. 1,2".into(),
            DesignError::Modules(_) => format!("give --max-modules in 1..={MAX_MODULES}"),
            DesignError::TooManyJoints(_) => {
                "one bus drives 8 joints: lower --max-modules, or add a passive type (an extension) to --types".into()
            }
            DesignError::Payload(_) => format!("give --payload as kg in 0..={MAX_PAYLOAD}"),
            DesignError::Joints(_) => "give --joints MIN..MAX within the joint counts these modules make".into(),
        }
    }
}

/// A payload mass is finite in 0..=[`MAX_PAYLOAD`] kg (E0426): the one
/// check of `design --payload` and `reach --payload`.
pub fn check_payload(kg: f64) -> Result<f64, DesignError> {
    if crate::rules::in_range(kg, 0.0, MAX_PAYLOAD) {
        Ok(kg)
    } else {
        Err(DesignError::Payload(kg))
    }
}
