//! Simulation support for the dry run: the motion profile and the two
//! narrow interfaces the motion planner calls (Cartesian solving and swept
//! collision checks), with their implementations.

pub mod centre;
pub mod plan;
pub mod profile;

use crate::kinematics::Chain;
use crate::scheme::Scheme;

/// The planner the dry run uses for `scheme`: the best Cartesian solver
/// and collision checker this build has.
pub fn planner<'a>(chain: &'a Chain, scheme: &Scheme) -> plan::Planner<'a> {
    plan::Planner { cartesian: None, collision: Some(Box::new(centre::CentreCheck::new(chain, scheme))) }
}
