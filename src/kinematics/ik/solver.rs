//! The Levenberg-Marquardt solver: settings, answers and the reusable,
//! allocation-free [`Solver`].

use std::time::Duration;

use nalgebra::{Vector3, Vector6};
use rand::{rngs::SmallRng, SeedableRng};

use crate::catalog::JointKind;
use crate::kinematics::chain::Chain;
use crate::kinematics::pose::Iso;
use crate::kinematics::random::fill_random_q;

use super::budget::{BudgetClock, Stopwatch};
use super::error::{masked_error, pose_error};
use super::linalg::solve_spd6;
use super::mask::{Axes, Mask};

/// Iterations per solve, restarts included, when nothing else is said:
/// about 30 ms for an unreachable arm8 target on this project's machine.
pub const DEFAULT_MAX_ITERATIONS: usize = 50_000;

/// Every this many iterations a restart must have cut its cost to
/// [`PROGRESS_RATIO`] of what it was, or the next one starts. Chosen on 10,000 random targets of each example arm and
/// checked on another 10,000: 4 and 0.3 took the mean iterations from 58
/// to 32 (arm6), 78 to 38 (arm8) and 20 to 10 (arm5, position), all solved.
const PROGRESS_WINDOW: usize = 4;
const PROGRESS_RATIO: f64 = 0.3;

/// Solver settings. `Default` gives the tolerances.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    pub mask: Mask,
    /// Position tolerance (mm).
    pub tol_mm: f64,
    /// Orientation tolerance (rad).
    pub tol_rad: f64,
    /// Time budget per solve, restarts included (`Duration::MAX`: none).
    pub budget: Duration,
    /// The clock the budget runs on.
    pub clock: BudgetClock,
    /// Cap on iterations per solve, restarts included (deterministic
    /// alternative to the budget; whichever ends first wins).
    pub max_iterations: usize,
    /// Iterations one attempt may take before a restart.
    pub attempt_iterations: usize,
    /// Random restarts after the seeded attempt fails.
    pub restarts: bool,
    /// Seed of the restart generator; the same call gives the same answer.
    pub rng_seed: u64,
    /// Length (mm) that weighs 1 rad of orientation error like this much
    /// position error inside the solver.
    pub length_scale: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            mask: Mask::FULL,
            tol_mm: 0.01,
            tol_rad: 1e-5,
            // Iterations, not time, by default: the same call gives the same
            // bytes at any machine load, and a larger cap never a worse
            // closest answer (the attempts are a fixed sequence, the best
            // kept). A time budget is opt-in.
            budget: Duration::MAX,
            clock: BudgetClock::Wall,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            attempt_iterations: 64,
            restarts: true,
            rng_seed: 0x6d6f_6461_726d,
            length_scale: 200.0,
        }
    }
}

/// How a solve ended. Errors are measured on a fresh FK of the answer,
/// over the masked components only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// Within both tolerances.
    pub reached: bool,
    /// Remaining position error (mm).
    pub position_error: f64,
    /// Remaining orientation error (rad).
    pub orientation_error: f64,
    /// Solver iterations, restarts included.
    pub iterations: usize,
    /// Random restarts used.
    pub restarts: usize,
}

/// The joints found (internal units: rad / mm) and how the solve ended.
/// When `report.reached` is false, `q` are the closest joints found.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    pub q: Vec<f64>,
    pub report: IkReport,
}

/// Why a solve could not start.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    #[error("the scheme has no actuated joints to solve for")]
    NoJoints,
    #[error("the seed has {found} values, the scheme has {expected} joints")]
    SeedLength { expected: usize, found: usize },
}

/// A reusable solver for one chain: owns its workspace, so repeated
/// solves do not allocate (use [`Solver::solve_into`]).
#[derive(Debug, Clone)]
pub struct Solver<'c> {
    chain: &'c Chain,
    opts: IkOptions,
    /// Per-joint variable scale: 1 for revolute, the length scale for
    /// prismatic, so damping treats 1 rad and `length_scale` mm alike.
    scale: Vec<f64>,
    cols: Vec<Vector6<f64>>,
    trial_cols: Vec<Vector6<f64>>,
    /// Weighted, masked, scaled columns of the step being taken.
    wcols: Vec<Vector6<f64>>,
    q: Vec<f64>,
    trial: Vec<f64>,
    best: Vec<f64>,
}

impl<'c> Solver<'c> {
    pub fn new(chain: &'c Chain, opts: IkOptions) -> Result<Solver<'c>, IkError> {
        let n = chain.dof();
        if n == 0 {
            return Err(IkError::NoJoints);
        }
        let scale = chain
            .joints
            .iter()
            .map(|j| match j.kind {
                JointKind::Revolute => 1.0,
                JointKind::Prismatic => opts.length_scale,
            })
            .collect();
        Ok(Solver {
            chain,
            opts,
            scale,
            cols: vec![Vector6::zeros(); n],
            trial_cols: vec![Vector6::zeros(); n],
            wcols: vec![Vector6::zeros(); n],
            q: vec![0.0; n],
            trial: vec![0.0; n],
            best: vec![0.0; n],
        })
    }

    pub fn chain(&self) -> &'c Chain {
        self.chain
    }

    pub fn options(&self) -> &IkOptions {
        &self.opts
    }

    /// Changes the settings (the workspace is kept).
    pub fn set_options(&mut self, opts: IkOptions) {
        let l = opts.length_scale;
        for (s, j) in self.scale.iter_mut().zip(&self.chain.joints) {
            if j.kind == JointKind::Prismatic {
                *s = l;
            }
        }
        self.opts = opts;
    }

    /// Solves for `target` from `seed` (internal units) and returns the joints.
    pub fn solve(&mut self, target: &Iso, seed: &[f64]) -> Result<IkSolution, IkError> {
        let mut q = vec![0.0; self.chain.dof()];
        let report = self.solve_into(target, seed, &mut q)?;
        Ok(IkSolution { q, report })
    }

    /// Solves for `target` from `seed`, writing the joints (or the closest
    /// found) into `out`. Allocates nothing.
    pub fn solve_into(&mut self, target: &Iso, seed: &[f64], out: &mut [f64]) -> Result<IkReport, IkError> {
        let n = self.chain.dof();
        if seed.len() != n {
            return Err(IkError::SeedLength { expected: n, found: seed.len() });
        }
        if out.len() != n {
            return Err(IkError::SeedLength { expected: n, found: out.len() });
        }
        let opts = &self.opts;
        let watch = Stopwatch::start(opts.clock);
        let inv_l = 1.0 / opts.length_scale;
        let mask = opts.mask;
        // Mask axes rotate the Jacobian rows like the error.
        let frame = match mask.axes {
            Axes::World => None,
            Axes::Tool => Some(target.rotation.matrix().transpose()),
        };
        let weigh = |e: Vector6<f64>| Vector6::new(e[0] * inv_l, e[1] * inv_l, e[2] * inv_l, e[3], e[4], e[5]);
        // The weights of a Jacobian row: the length scale, 0 where masked.
        let row: [f64; 6] = std::array::from_fn(|k| {
            if mask.components[k] {
                if k < 3 {
                    inv_l
                } else {
                    1.0
                }
            } else {
                0.0
            }
        });
        // Aim a little inside the tolerances so the fresh FK check passes
        // (compared squared: no square roots per iteration).
        let goal_mm2 = (0.5 * opts.tol_mm).powi(2);
        let goal_rad2 = (0.5 * opts.tol_rad).powi(2);

        let joints = &self.chain.joints;
        for ((q, s), j) in self.q.iter_mut().zip(seed).zip(joints) {
            *q = s.clamp(j.min, j.max);
        }
        let mut rng = SmallRng::seed_from_u64(opts.rng_seed);
        let mut best_cost = f64::INFINITY;
        let mut iterations = 0usize;
        let mut restarts = 0usize;
        let mut found = false;

        'attempts: loop {
            let t = self.chain.fk_jacobian(&self.q, &mut self.cols);
            let mut e = masked_error(&t, target, &mask);
            let mut r = weigh(e);
            let mut cost = r.norm_squared();
            let mut mu = 1.0f64;
            let mut stall = 0usize;
            let mut taken = 0usize;
            let mut checkpoint = cost;
            loop {
                if cost < best_cost {
                    best_cost = cost;
                    self.best.copy_from_slice(&self.q);
                }
                let pos2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
                let rot2 = e[3] * e[3] + e[4] * e[4] + e[5] * e[5];
                if pos2 <= goal_mm2 && rot2 <= goal_rad2 {
                    self.best.copy_from_slice(&self.q);
                    found = true;
                    break 'attempts;
                }
                // The clock is read every 8th iteration.
                if iterations >= opts.max_iterations || (iterations.is_multiple_of(8) && watch.spent(opts.budget)) {
                    break 'attempts;
                }
                // A restart that is not closing in gives way to the next:
                // converging ones cut the cost by far more every few steps,
                // the stuck ones (a limit, a wrong branch) crawl. Halved
                // the iterations of a solve. The seeded attempt runs its
                // course, so the solution nearest the seed still wins.
                if restarts > 0 && taken > 0 && taken.is_multiple_of(PROGRESS_WINDOW) {
                    if cost > PROGRESS_RATIO * checkpoint {
                        break;
                    }
                    checkpoint = cost;
                }
                if taken >= opts.attempt_iterations || stall >= 8 {
                    break;
                }

                // Damped step: dq = S J^T (J J^T + lambda I)^-1 r, J weighted,
                // masked and scaled (the 6x6 form serves every DOF count).
                let mut a = [[0.0f64; 6]; 6];
                for ((c, s), out) in self.cols.iter().zip(&self.scale).zip(self.wcols.iter_mut()) {
                    let mut v = Vector3::new(c[0], c[1], c[2]);
                    let mut w = Vector3::new(c[3], c[4], c[5]);
                    if let Some(f) = &frame {
                        v = f * v;
                        w = f * w;
                    }
                    let cw = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z).component_mul(&Vector6::from(row)) * *s;
                    *out = cw;
                    // Lower triangle of J J^T, one column at a time.
                    for i in 0..6 {
                        for j in 0..=i {
                            a[i][j] += cw[i] * cw[j];
                        }
                    }
                }
                let lambda = mu * cost + 1e-12;
                for (k, row) in a.iter_mut().enumerate() {
                    row[k] += lambda;
                }
                let Some(y) = solve_spd6(&a, &r) else {
                    mu *= 10.0;
                    stall += 1;
                    taken += 1;
                    iterations += 1;
                    continue;
                };
                for (i, j) in joints.iter().enumerate() {
                    let mut v = self.q[i] + self.scale[i] * self.wcols[i].dot(&y);
                    if j.kind == JointKind::Revolute {
                        // Prefer the equivalent angle inside the limits.
                        let tau = std::f64::consts::TAU;
                        if v > j.max && v - tau >= j.min {
                            v -= tau;
                        } else if v < j.min && v + tau <= j.max {
                            v += tau;
                        }
                    }
                    self.trial[i] = v.clamp(j.min, j.max);
                }
                let tt = self.chain.fk_jacobian(&self.trial, &mut self.trial_cols);
                let te = masked_error(&tt, target, &mask);
                let tr = weigh(te);
                let tcost = tr.norm_squared();
                iterations += 1;
                taken += 1;
                if tcost < cost {
                    stall = if tcost > 0.98 * cost { stall + 1 } else { 0 };
                    std::mem::swap(&mut self.q, &mut self.trial);
                    std::mem::swap(&mut self.cols, &mut self.trial_cols);
                    e = te;
                    r = tr;
                    cost = tcost;
                    mu = (mu * 0.5).max(1e-3);
                } else {
                    mu *= 4.0;
                    stall += 1;
                }
            }
            if !opts.restarts {
                break;
            }
            restarts += 1;
            fill_random_q(self.chain, &mut rng, &mut self.q);
        }

        out.copy_from_slice(&self.best);
        let (position_error, orientation_error) = pose_error(&self.chain.fk_tool(out), target, &mask);
        let reached = found && position_error <= opts.tol_mm && orientation_error <= opts.tol_rad;
        Ok(IkReport { reached, position_error, orientation_error, iterations, restarts })
    }
}

impl Chain {
    /// One-off solve with `opts` (builds a [`Solver`]; reuse one for many).
    pub fn ik(&self, target: &Iso, seed: &[f64], opts: &IkOptions) -> Result<IkSolution, IkError> {
        Solver::new(self, opts.clone())?.solve(target, seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::{random_q, test_schemes};

    #[test]
    fn round_trips_within_tolerance_and_limits() {
        let catalog = default_catalog();
        let mut rng = SmallRng::seed_from_u64(3);
        for scheme in test_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            let mask = if chain.dof() < 6 { Mask::POSITION } else { Mask::FULL };
            let opts =
                IkOptions { mask, budget: Duration::from_secs(60), max_iterations: 20_000, ..IkOptions::default() };
            let mut solver = Solver::new(&chain, opts).unwrap();
            for _ in 0..10 {
                let q = random_q(&chain, &mut rng);
                let target = chain.fk_tool(&q);
                let sol = solver.solve(&target, &chain.mid()).unwrap();
                assert!(sol.report.reached, "{}: {:?}", scheme.name, sol.report);
                assert!(chain.out_of_limits(&sol.q).is_none());
                let (p, o) = pose_error(&chain.fk_tool(&sol.q), &target, &mask);
                assert!(p <= 0.01 && o <= 1e-5);
            }
        }
    }

    #[test]
    fn seed_at_solution_returns_it() {
        let catalog = default_catalog();
        let chain = Chain::build(&catalog, &test_schemes()[0]).unwrap();
        let q: Vec<f64> = chain.mid().iter().map(|v| v + 0.3).collect();
        let sol = chain.ik(&chain.fk_tool(&q), &q, &IkOptions::default()).unwrap();
        assert!(sol.report.reached);
        assert_eq!(sol.report.iterations, 0);
        assert_eq!(sol.q, q);
    }

    #[test]
    fn far_target_is_reported_unreachable_with_closest() {
        let catalog = default_catalog();
        let chain = Chain::build(&catalog, &test_schemes()[0]).unwrap();
        let target = Iso::translation(5000.0, 0.0, 300.0);
        let opts = IkOptions { max_iterations: 2000, budget: Duration::from_secs(60), ..IkOptions::default() };
        let sol = chain.ik(&target, &chain.mid(), &opts).unwrap();
        assert!(!sol.report.reached);
        assert!(sol.report.position_error > 3000.0);
        assert!(chain.out_of_limits(&sol.q).is_none());
    }

    #[test]
    fn tool_axes_mask_frees_rotation_about_tool_z() {
        let catalog = default_catalog();
        let chain = Chain::build(&catalog, &test_schemes()[1]).unwrap();
        let mut rng = SmallRng::seed_from_u64(11);
        let mask = Mask { components: [true, true, true, true, true, false], axes: Axes::Tool };
        let opts = IkOptions { mask, budget: Duration::from_secs(60), max_iterations: 20_000, ..IkOptions::default() };
        let q = random_q(&chain, &mut rng);
        // Turn the reachable pose about its own z: still reachable under the mask.
        let target = chain.fk_tool(&q) * Iso::rotation(Vector3::z() * 0.7);
        let sol = chain.ik(&target, &chain.mid(), &opts).unwrap();
        assert!(sol.report.reached, "{:?}", sol.report);
        let t = chain.fk_tool(&sol.q);
        let z1 = t.rotation * Vector3::z();
        let z2 = target.rotation * Vector3::z();
        assert!((z1 - z2).norm() < 1e-4);
    }
}
