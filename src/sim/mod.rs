//! Simulation support for the dry run: the motion profile and the two
//! narrow interfaces the motion planner calls (Cartesian solving and swept
//! collision checks), with their implementations.

pub mod adapters;
pub mod centre;
pub mod plan;
pub mod profile;

use crate::catalog::Catalog;
use crate::kinematics::Chain;
use crate::scheme::Scheme;

/// The planner the dry run uses for `scheme`: IK and straight lines from
/// `crate::kinematics`, swept shape, centre, floor and obstacle checks from
/// `crate::collision`.
pub fn planner<'a>(catalog: &Catalog, chain: &'a Chain, scheme: &Scheme) -> plan::Planner<'a> {
    planner_on(chain, &std::sync::Arc::new(crate::collision::Geometry::new(catalog, scheme, chain)))
}

/// As [`planner`], checking on a shared `geometry` of `chain` (a cell's).
pub fn planner_on<'a>(chain: &'a Chain, geometry: &std::sync::Arc<crate::collision::Geometry>) -> plan::Planner<'a> {
    plan::Planner {
        cartesian: adapters::KinematicCartesian::new(chain).map(|c| Box::new(c) as Box<dyn plan::Cartesian>),
        collision: Some(Box::new(adapters::ModelCollision::new(std::sync::Arc::clone(geometry)))),
    }
}

/// The paper's centre-distance check alone (no shapes): a cheaper planner
/// without Cartesian motion.
pub fn centre_only_planner<'a>(chain: &'a Chain, scheme: &Scheme) -> plan::Planner<'a> {
    plan::Planner { cartesian: None, collision: Some(Box::new(centre::CentreCheck::new(chain, scheme))) }
}
