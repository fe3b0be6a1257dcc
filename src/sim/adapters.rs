//! The planner interfaces of [`super::plan`] implemented with the real
//! kinematics (damped least-squares IK, straight-line planning) and the
//! collision model (shape distances, centres, floor and obstacles, swept by
//! conservative advancement).

use std::sync::Arc;

use crate::codes::ProblemKind;
use crate::collision::{self, Checker, Geometry, DEFAULT_RESOLUTION};
use crate::kinematics::cartesian::{LineOptions, LineStop};
use crate::kinematics::ik::{IkOptions, Mask, Solver};
use crate::kinematics::{Chain, Iso, JointBits};

use super::plan::{Cartesian, Collision, Contact, LineFailure, Miss, Other};

/// IK and straight lines through `crate::kinematics`.
pub struct KinematicCartesian<'a> {
    chain: &'a Chain,
    solver: Solver<'a>,
    line: LineOptions,
    length_scale: f64,
    opts: IkOptions,
    /// The active tool point, from the chain's tool frame.
    tool: Iso,
    /// With fewer than 6 joints IK matches the position only, so the tool
    /// cannot be taken off a target at the target's orientation (the arm
    /// reaches another): the chain with its tool point moved there.
    tooled: Option<Chain>,
    /// The last two joint vectors (their bits) proven away from a
    /// singularity: a program going back and forth between two points
    /// asks again at the same bits (the proof does not depend on the tool).
    regular: [JointBits; 2],
}

impl<'a> KinematicCartesian<'a> {
    /// None when the chain has no joints to solve for.
    pub fn new(chain: &'a Chain) -> Option<KinematicCartesian<'a>> {
        // Fewer than 6 joints cannot match a full pose: position only.
        let mask = if chain.dof() >= 6 { Mask::FULL } else { Mask::POSITION };
        // An iteration cap and no clock (the default), so a dry run gives
        // the same answer on a loaded CI machine.
        let opts = IkOptions { mask, max_iterations: 3000, ..IkOptions::default() };
        let solver = Solver::new(chain, opts.clone()).ok()?;
        Some(KinematicCartesian {
            chain,
            solver,
            line: LineOptions { mask, ..LineOptions::default() },
            length_scale: opts.length_scale,
            opts,
            tool: Iso::identity(),
            tooled: None,
            regular: Default::default(),
        })
    }
}

impl Cartesian for KinematicCartesian<'_> {
    fn solve(&mut self, target: &Iso, seed: &[f64]) -> Result<Vec<f64>, Miss> {
        let solved = match &self.tooled {
            Some(c) => Solver::new(c, self.opts.clone()).and_then(|mut s| s.solve(target, seed)),
            None => self.solver.solve(&(target * self.tool.inverse()), seed),
        };
        match solved {
            Ok(sol) if sol.report.reached => Ok(sol.q),
            Ok(sol) => Err(Miss {
                position_mm: sol.report.position_error,
                angle_deg: sol.report.orientation_error.to_degrees(),
                message: String::new(),
            }),
            Err(e) => Err(Miss { position_mm: f64::NAN, angle_deg: f64::NAN, message: e.to_string() }),
        }
    }

    fn set_tool(&mut self, tool: &Iso) {
        self.tool = *tool;
        self.tooled = (self.chain.dof() < 6 && *tool != Iso::identity()).then(|| self.chain.with_tool(tool));
    }

    fn singularity(&mut self, q: &[f64]) -> Option<f64> {
        // Only a full-pose arm has a meaningful measure: with fewer joints
        // than constrained components the Jacobian is always rank-deficient.
        if self.chain.dof() < 6 {
            return None;
        }
        let threshold = self.line.singular_threshold;
        if self.regular.iter().any(|r| r.is(q)) {
            return None;
        }
        // Most poses are far from one: a Cholesky proves it, the SVD
        // measures only the others.
        if self.chain.surely_regular(q, self.length_scale, threshold) {
            self.regular.swap(0, 1);
            self.regular[0].set(q);
            return None;
        }
        let s = self.chain.sigma_min(q, &Mask::FULL, self.length_scale);
        (s < threshold).then_some(s)
    }

    fn line(&mut self, from: &[f64], to: &Iso, out: &mut Vec<f64>) -> Result<(), LineFailure> {
        let (chain, tool) = match &self.tooled {
            Some(c) => (c, Iso::identity()),
            None => (self.chain, self.tool),
        };
        let plan = chain.line_tool(from, to, &tool, &self.line).map_err(|e| LineFailure {
            fraction: 0.0,
            message: e.to_string(),
            joint: None,
            kind: ProblemKind::LineNotFollowable,
        })?;
        for s in plan.samples.iter().skip(1) {
            out.extend_from_slice(s);
        }
        match plan.stop {
            None => Ok(()),
            Some(stop) => {
                let (joint, kind) = match stop {
                    LineStop::JointLimit { joint } => (Some(joint), ProblemKind::JointLimit),
                    _ => (None, ProblemKind::LineNotFollowable),
                };
                Err(LineFailure { fraction: plan.done, message: stop.to_string(), joint, kind })
            }
        }
    }
}

/// Swept checks through `crate::collision`, on a shared geometry.
pub struct ModelCollision {
    model: Checker,
}

impl ModelCollision {
    pub fn new(geometry: Arc<Geometry>) -> ModelCollision {
        ModelCollision { model: Checker::new(geometry) }
    }
}

impl Collision for ModelCollision {
    fn sweep(&mut self, from: &[f64], to: &[f64]) -> Option<Contact> {
        let sweep = self.model.sweep(from, to, DEFAULT_RESOLUTION);
        let first = sweep.first?;
        let c = first.contacts.first()?;
        let other = match c.b {
            collision::Other::Module(m) => Other::Module(m.module),
            collision::Other::Floor => Other::Floor,
            collision::Other::Obstacle(i) => {
                Other::Obstacle(self.model.obstacles.get(i).map(|o| o.name.clone()).unwrap_or_default())
            }
        };
        let (check, limit) = match c.kind {
            collision::Check::Centre => ("centre-distance", self.model.min_centre_distance),
            collision::Check::Shape => ("shape distance", self.model.clearance),
            collision::Check::Floor => ("height above the floor", 0.0),
            collision::Check::Obstacle => ("distance to the obstacle", self.model.clearance),
        };
        Some(Contact { fraction: first.fraction, module: c.a.module, other, distance: c.distance, limit, check })
    }
}
