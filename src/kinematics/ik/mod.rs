//! Inverse kinematics for any scheme: Levenberg-Marquardt iterations of the
//! paper's resolved-rate step (the geometric Jacobian), within joint
//! limits, seeded from the current pose so the nearest solution wins, with
//! random restarts inside a time budget.
//!
//! Errors are position in mm and orientation in rad. Inside the solver the
//! position error is divided by a characteristic length (default 200 mm) so
//! that both parts weigh alike; the tolerances are checked separately, on a
//! fresh FK of the answer. A miss is an answer too: the closest joints found
//! and how far they are from the target.

//!
//! One concept per file: the components to match ([`mask`]), the clock of
//! a time budget ([`budget`]), the pose error ([`error`]), the 6x6 linear
//! algebra of the step ([`linalg`]) and the solver itself ([`solver`]).

mod budget;
mod error;
mod linalg;
mod mask;
mod solver;

pub use budget::{thread_cpu_time, BudgetClock};
pub use error::{pose_error, rotation_log};
pub use mask::{Axes, Mask};
pub use solver::{IkError, IkOptions, IkReport, IkSolution, Solver, DEFAULT_MAX_ITERATIONS};
