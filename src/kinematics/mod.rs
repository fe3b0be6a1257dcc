//! Kinematics: the compiled chain of a scheme and forward kinematics
//! (paper eq. 1). Radians stay inside; joint values at the interfaces are
//! degrees (revolute) and mm (prismatic).

mod chain;
mod fk;
pub mod pose;
mod segment;
pub mod trig;

pub mod cartesian;
pub mod dynamics;
pub mod ik;
pub mod ik_stats;
pub mod jacobian;
pub mod joint_bits;
pub mod random;
pub mod singular;
pub mod step;
#[cfg(test)]
pub(crate) mod testing;

pub use chain::{BuildError, Chain, JointInfo, ModuleLink};
pub use dynamics::{combine, DynamicsScratch, LinkMass, GRAVITY};
pub use fk::Frames;
pub use joint_bits::JointBits;
pub use pose::{Iso, Pose};
