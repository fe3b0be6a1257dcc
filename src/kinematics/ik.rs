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

use std::time::{Duration, Instant};

use nalgebra::{Matrix3, Vector3, Vector6};
use rand::{rngs::SmallRng, Rng, SeedableRng};

use crate::catalog::JointKind;

use super::chain::Chain;
use super::pose::Iso;

/// Axes in which a twist or a mask is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axes {
    /// The world frame (z up).
    #[default]
    World,
    /// The tool frame (of the target pose, for IK masks; of the current
    /// pose, for differential steps).
    Tool,
}

/// Which pose components must be matched: `[x, y, z, rx, ry, rz]`, the
/// rotation components being those of the rotation vector (axis x angle)
/// of the remaining error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask {
    pub components: [bool; 6],
    pub axes: Axes,
}

impl Default for Mask {
    fn default() -> Self {
        Mask::FULL
    }
}

impl Mask {
    /// The full pose.
    pub const FULL: Mask = Mask { components: [true; 6], axes: Axes::World };
    /// Position only (any orientation).
    pub const POSITION: Mask = Mask { components: [true, true, true, false, false, false], axes: Axes::World };

    /// Parses six 0/1 flags `x y z rx ry rz` (spaces or commas).
    pub fn parse(text: &str, axes: Axes) -> Result<Mask, String> {
        let flags: Vec<&str> = text.split(|c: char| c.is_whitespace() || c == ',').filter(|t| !t.is_empty()).collect();
        if flags.len() != 6 {
            return Err(format!("a mask has 6 flags `x y z rx ry rz` (0 or 1), found {}", flags.len()));
        }
        let mut components = [false; 6];
        for (c, f) in components.iter_mut().zip(&flags) {
            *c = match *f {
                "1" => true,
                "0" => false,
                other => return Err(format!("mask flag `{other}` is not 0 or 1")),
            };
        }
        if !components.iter().any(|c| *c) {
            return Err("the mask selects no component; set at least one flag to 1".into());
        }
        Ok(Mask { components, axes })
    }

    /// True when any rotation component is constrained.
    pub fn has_rotation(&self) -> bool {
        self.components[3..].iter().any(|c| *c)
    }

    /// True when any position component is constrained.
    pub fn has_position(&self) -> bool {
        self.components[..3].iter().any(|c| *c)
    }
}

/// The clock a solve's time budget runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BudgetClock {
    /// Wall-clock time: a latency cap for real-time callers.
    #[default]
    Wall,
    /// CPU time of the calling thread: the solver's own work, unaffected
    /// by other processes on a loaded machine (benchmarks).
    Thread,
}

/// CPU time used by the calling thread so far.
pub fn thread_cpu_time() -> Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    Duration::new(t.tv_sec.max(0) as u64, t.tv_nsec.clamp(0, 999_999_999) as u32)
}

/// Elapsed time on a [`BudgetClock`].
#[derive(Debug, Clone, Copy)]
struct Stopwatch {
    clock: BudgetClock,
    wall: Instant,
    cpu: Duration,
}

impl Stopwatch {
    fn start(clock: BudgetClock) -> Stopwatch {
        let cpu = if clock == BudgetClock::Thread { thread_cpu_time() } else { Duration::ZERO };
        Stopwatch { clock, wall: Instant::now(), cpu }
    }

    /// True once `budget` has run out. CPU time never exceeds wall time,
    /// so the (costly) thread clock is read only after the wall clock says
    /// the budget may be spent.
    fn spent(&self, budget: Duration) -> bool {
        let wall = self.wall.elapsed();
        match self.clock {
            BudgetClock::Wall => wall >= budget,
            BudgetClock::Thread => wall >= budget && thread_cpu_time().saturating_sub(self.cpu) >= budget,
        }
    }
}

/// Iterations per solve, restarts included, when nothing else is said:
/// about 30 ms for an unreachable arm8 target on this project's machine.
pub const DEFAULT_MAX_ITERATIONS: usize = 50_000;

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

/// The rotation vector (axis x angle, |angle| <= pi) of rotation matrix `r`.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let s = v.norm();
    let theta = s.atan2(c);
    if c > -0.9 {
        if s < 1e-300 {
            return Vector3::zeros();
        }
        return v * (theta / s);
    }
    // Near a half turn sin(theta) loses the axis; read it off the
    // symmetric part (R + R^T)/2 - cI = (1 - c) a a^T.
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let k = (0..3).max_by(|i, j| b[(*i, *i)].total_cmp(&b[(*j, *j)])).unwrap_or(0);
    let mut a = b.column(k).into_owned();
    let n = a.norm();
    if n < 1e-300 {
        return Vector3::zeros();
    }
    a /= n;
    if a.dot(&v) < 0.0 {
        a = -a;
    }
    a * theta
}

/// Solves `A x = b` for a symmetric positive definite 6x6 `A` given by its
/// lower triangle (Cholesky; about 10x faster here than the generic
/// decomposition). `None` when `A` is not positive definite.
#[inline]
#[allow(clippy::needless_range_loop)] // triangular index arithmetic reads best as loops
fn solve_spd6(a: &[[f64; 6]; 6], b: &Vector6<f64>) -> Option<Vector6<f64>> {
    let mut l = [[0.0f64; 6]; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0f64; 6];
    for i in (0..6).rev() {
        let mut s = y[i];
        for k in (i + 1)..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some(Vector6::from(x))
}

/// Position (mm) and orientation (rad) error of pose `t` against `target`,
/// over the components of `mask`.
pub fn pose_error(t: &Iso, target: &Iso, mask: &Mask) -> (f64, f64) {
    let r = masked_error(t, target, mask);
    (Vector3::new(r[0], r[1], r[2]).norm(), Vector3::new(r[3], r[4], r[5]).norm())
}

/// Target minus current: (translation mm; rotation vector rad), in the
/// mask's axes, unselected components zeroed.
#[inline]
fn masked_error(t: &Iso, target: &Iso, mask: &Mask) -> Vector6<f64> {
    let mut dp = target.translation.vector - t.translation.vector;
    let mut w = rotation_log(&(target.rotation.matrix() * t.rotation.matrix().transpose()));
    if mask.axes == Axes::Tool {
        let rt = target.rotation.matrix().transpose();
        dp = rt * dp;
        w = rt * w;
    }
    let mut e = Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z);
    for (k, on) in mask.components.iter().enumerate() {
        if !on {
            e[k] = 0.0;
        }
    }
    e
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
        // Aim a little inside the tolerances so the fresh FK check passes.
        let goal_mm = 0.5 * opts.tol_mm;
        let goal_rad = 0.5 * opts.tol_rad;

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
            loop {
                if cost < best_cost {
                    best_cost = cost;
                    self.best.copy_from_slice(&self.q);
                }
                let pos = Vector3::new(e[0], e[1], e[2]).norm();
                let rot = Vector3::new(e[3], e[4], e[5]).norm();
                if pos <= goal_mm && rot <= goal_rad {
                    self.best.copy_from_slice(&self.q);
                    found = true;
                    break 'attempts;
                }
                // The clock is read every 8th iteration.
                if iterations >= opts.max_iterations || (iterations.is_multiple_of(8) && watch.spent(opts.budget)) {
                    break 'attempts;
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
                    let mut cw = Vector6::new(v.x * inv_l, v.y * inv_l, v.z * inv_l, w.x, w.y, w.z) * *s;
                    for (k, on) in mask.components.iter().enumerate() {
                        if !on {
                            cw[k] = 0.0;
                        }
                    }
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
            for (q, j) in self.q.iter_mut().zip(joints) {
                *q = if j.max > j.min { rng.gen_range(j.min..=j.max) } else { j.min };
            }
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
    use nalgebra::Rotation3;

    #[test]
    fn log_handles_small_and_half_turns() {
        for (axis, angle) in [
            (Vector3::new(1.0, 2.0, 3.0).normalize(), 1e-9),
            (Vector3::new(1.0, 2.0, 3.0).normalize(), 1.0),
            (Vector3::new(-1.0, 0.5, 0.2).normalize(), 3.0),
            (Vector3::new(0.0, 0.0, 1.0), std::f64::consts::PI),
            (Vector3::new(0.3, -0.9, 0.1).normalize(), std::f64::consts::PI - 1e-7),
        ] {
            let r = Rotation3::from_scaled_axis(axis * angle);
            let w = rotation_log(r.matrix());
            let back = Rotation3::from_scaled_axis(w);
            assert!((back.matrix() - r.matrix()).norm() < 1e-9, "{axis} {angle}");
            assert!((w.norm() - angle).abs() < 1e-9);
        }
    }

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

    #[test]
    fn spd_solve_matches_nalgebra() {
        let m = nalgebra::Matrix6::<f64>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1);
        let a = m * m.transpose() + nalgebra::Matrix6::identity() * 0.5;
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, 0.0, 1.5);
        let lower: [[f64; 6]; 6] =
            std::array::from_fn(|i| std::array::from_fn(|j| if j <= i { a[(i, j)] } else { 0.0 }));
        let x = solve_spd6(&lower, &b).unwrap();
        assert!((a * x - b).norm() < 1e-10);
        assert!(solve_spd6(&[[0.0; 6]; 6], &b).is_none());
    }

    #[test]
    fn mask_parse() {
        assert_eq!(Mask::parse("1 1 1 0 0 0", Axes::World).unwrap(), Mask::POSITION);
        assert!(Mask::parse("1 1 1", Axes::World).is_err());
        assert!(Mask::parse("1 1 1 0 0 2", Axes::World).is_err());
        assert!(Mask::parse("0,0,0,0,0,0", Axes::World).is_err());
    }
}
