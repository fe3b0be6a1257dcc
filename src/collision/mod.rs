//! Collision checking: the paper's centre-distance control, exact shape
//! distances between module bodies, to the floor and to the work cell's
//! obstacles, and swept checks along motion.

mod apart;
mod centre;
pub mod distance;
pub mod shapes;

pub use distance::{distance, distance_lower_bound, distance_within, Separation};
pub use shapes::Posed;
pub mod model;
pub mod report;
pub mod swept;
mod watch;

pub use model::{checked_pair, BodyDef, Checker, Geometry, ObstacleDef, FLOOR_TOLERANCE};
pub use report::{Check, Contact, ContactRecord, Member, Other, PoseReport, Side, SweepReport};
pub use swept::{FirstContact, Sweep, DEFAULT_RESOLUTION};
pub use watch::Watch;
