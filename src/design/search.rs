//! The branch and bound. Levels of 1..=N modules in turn (the fewest
//! modules rank first, so the search stops after the first level that
//! fills the top K); within a level the exact enumeration of `space`,
//! walked with a [`Visit`] that cuts a partial chain when no completion
//! can reach the farthest target: a bound on how far its points and
//! places get at any joint values (`reach::bound_of`), plus, per module
//! still to add, the most any module type can add (its farthest point or
//! place from its mounting face, about its joint axis, plus its stroke).
//!
//! With full poses, a complete arm whose tool turns about at most two
//! independent axes is first tested in closed form ([`super::orient`]).
//! A complete arm is solved target by target: iteration-bounded, seeded
//! IK (the same answer on any number of threads and at any load), within
//! limits, free of collisions (self and floor), every rated joint within
//! its rated effort holding the payload still (RNEA at zero speed). A
//! solution that collides or overloads gets a few other deterministic
//! starts at random joints. Subtrees are walked on every core; the
//! results are ranked by a total order, so the output does not depend on
//! the threads.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::SeedableRng;
use rayon::prelude::*;

use crate::catalog::{Catalog, JointKind, ModuleType};
use crate::collision::Geometry;
use crate::kinematics::ik::{IkOptions, Mask, Solver};
use crate::kinematics::random::random_q;
use crate::kinematics::{Chain, Iso};
use crate::scheme::{ModuleRef, Payload, Scheme};
use crate::sim::profile::Profile;
use crate::space::enumerate::{shard, Stats};
use crate::space::{Space, SpaceError, Visit};

use super::result::{best, Found};
use super::{check_payload, DesignError, Request};

/// IK at a target: the tolerances a solution must meet.
pub const TOL_MM: f64 = 0.1;
pub const TOL_RAD: f64 = 1e-3;
/// Iterations per solve, restarts included: a bound, so a target no
/// arm of the space reaches costs the same everywhere.
const IK_ITERATIONS: usize = 160;
/// Further starts (at random joints) when a solution collides or
/// overloads.
const RETRIES: u64 = 8;

/// What the scout sends the caller's thread.
pub(super) enum News {
    Look { modules: usize, samples: usize },
    Found(Found),
}

/// The caller's progress, the best arm shown to it, and the scout's news.
struct Reporter<F> {
    progress: F,
    shown: Option<Found>,
    /// Every arm the scout found, in its order.
    scouted: Vec<Found>,
    rx: std::sync::mpsc::Receiver<News>,
}

impl<F: FnMut(Progress<'_>)> Reporter<F> {
    /// The scout's news so far, told.
    fn news(&mut self) {
        let all: Vec<News> = self.rx.try_iter().collect();
        for n in all {
            match n {
                News::Look { modules, samples } => (self.progress)(Progress::Scout { modules, samples }),
                News::Found(f) => {
                    self.best(&f);
                    self.scouted.push(f);
                }
            }
        }
    }

    /// `f` as news when it ranks before what was shown.
    fn best(&mut self, f: &Found) {
        if self.shown.as_ref().is_none_or(|s| f.rank(s).is_lt()) {
            (self.progress)(Progress::Best(f));
            self.shown = Some(f.clone());
        }
    }

    /// The scout's arms until it has ended, untold: the search is over.
    fn drain(&mut self) {
        for n in self.rx.iter() {
            if let News::Found(f) = n {
                self.scouted.push(f);
            }
        }
    }

    fn say(&mut self, p: Progress<'_>) {
        self.news();
        (self.progress)(p);
    }
}

/// What the search reports while it runs (on the caller's thread).
#[derive(Debug, Clone)]
pub enum Progress<'a> {
    /// The scout begins: it samples up to `samples` arms of `modules`.
    Scout { modules: usize, samples: usize },
    /// A level begins: `modules`, its subtrees for this shard.
    Level { modules: usize, subtrees: usize },
    /// Subtrees of the level done so far.
    Done(usize),
    /// A new best arm (the scout's or the exact levels').
    Best(&'a Found),
}

/// What a search found and how much it looked at.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// Ranked, at most `top`.
    pub found: Vec<Found>,
    /// Complete arms solved (every target tried until one failed).
    pub solved: u64,
    /// Partial and complete chains cut by the reach bound.
    pub cut: u64,
    /// Arms cut because no joint values turn their tool to every
    /// target's orientation (full poses; [`super::orient`]).
    pub unturned: u64,
    /// Candidate matrices checked by the enumeration.
    pub candidates: u64,
    /// The most modules searched.
    pub modules: usize,
    /// The level the time limit stopped (its arms and those of the
    /// levels after it unsearched); `found` is then the best seen, the
    /// scout's included, not proved the fewest.
    pub stopped: Option<usize>,
}

/// A checked request, ready to search.
pub struct Design {
    pub(super) catalog: Catalog,
    pub(super) req: Request,
    /// Per level 1..=N: its space, or None when no arm of that many
    /// modules has a joint count asked for.
    pub(super) spaces: Vec<Option<Space>>,
    targets: Vec<Iso>,
    /// The farthest target from the world origin (mm).
    far: f64,
    /// The most a module of the space added after the first adds to
    /// the reach (mm).
    add: f64,
    payload: Option<Payload>,
}

impl Design {
    pub fn new(catalog: Catalog, req: Request) -> Result<Design, DesignError> {
        if let Some(kg) = req.payload {
            check_payload(kg)?;
        }
        if req.max_modules == 0 || req.max_modules > crate::space::enumerate::MAX_MODULES {
            return Err(DesignError::Modules(req.max_modules));
        }
        if req.types.as_ref().is_some_and(Vec::is_empty) {
            return Err(DesignError::Types("--types is empty".into()));
        }
        let mut spaces = Vec::new();
        for n in 1..=req.max_modules {
            match Space::new(catalog.clone(), n, req.types.as_deref(), req.joints.clone()) {
                Ok(s) => spaces.push(Some(s)),
                Err(SpaceError::NoJointCount { .. }) => spaces.push(None),
                Err(e @ (SpaceError::NoTypes | SpaceError::UnknownType(..))) => {
                    return Err(DesignError::Types(e.to_string()))
                }
                Err(e @ SpaceError::TooManyJoints { .. }) => {
                    return Err(DesignError::TooManyJoints(format!("--max-modules {}: {e}", req.max_modules)))
                }
                Err(e @ SpaceError::EmptyJoints(..)) => return Err(DesignError::Joints(format!("--joints {e}"))),
                Err(e @ SpaceError::Modules(_)) => return Err(DesignError::Joints(e.to_string())),
            }
        }
        if spaces.iter().all(Option::is_none) {
            let r = req.joints.clone().unwrap_or(0..=0);
            return Err(DesignError::Joints(format!(
                "--joints {}..{}: no arm of 1..={} modules of these types has that many joints",
                r.start(),
                r.end(),
                req.max_modules
            )));
        }
        let types: Vec<&ModuleType> = match &req.types {
            Some(t) => t.iter().filter_map(|id| catalog.module(*id)).collect(),
            None => catalog.modules.iter().collect(),
        };
        let add = types.iter().filter(|t| !t.first_only).map(|t| added_reach(t)).fold(0.0, f64::max);
        let targets: Vec<Iso> = req.targets.iter().map(super::Target::iso).collect();
        let far = req.targets.iter().map(super::Target::distance).fold(0.0, f64::max);
        let payload = req.payload.map(|mass| Payload { mass, com: [0.0; 3] });
        Ok(Design { catalog, req, spaces, targets, far, add, payload })
    }

    /// Whether any joint type of the catalogue has a rated effort.
    pub fn rated(&self) -> bool {
        self.catalog.modules.iter().any(|m| m.joint.as_ref().is_some_and(|j| j.rated_effort.is_some()))
    }

    /// Runs the search, reporting to `progress` (on this thread): the exact
    /// levels, and beside them, when the request asks for it (one unsharded
    /// search), the scout on a thread of its own. The scout stops when the
    /// levels end; its arms are news only when they rank before what was
    /// shown, and they join the result only when the time limit stopped the
    /// levels.
    pub fn run(&self, progress: impl FnMut(Progress<'_>)) -> Outcome {
        let halt = AtomicBool::new(false);
        let (tx, rx) = std::sync::mpsc::channel::<News>();
        std::thread::scope(|s| {
            // The scout's own one-thread pool: in the levels' pool its
            // batches would queue ahead of theirs and hold them up.
            let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().ok();
            match pool.filter(|_| self.req.scout && self.req.shard == (1, 1)) {
                Some(pool) => {
                    let halt = &halt;
                    s.spawn(move || pool.install(|| self.scout(halt, &mut |n| drop(tx.send(n)))));
                }
                None => drop(tx),
            }
            let mut r = Reporter { progress, shown: None, scouted: Vec::new(), rx };
            let mut out = self.levels(&mut r);
            // The scout ends at its next test of the flag; what it found
            // by then still comes in.
            halt.store(true, Ordering::Relaxed);
            r.drain();
            if out.stopped.is_some() {
                out.found.append(&mut r.scouted);
                out.found = best(std::mem::take(&mut out.found), self.req.top);
            }
            out
        })
    }

    /// The exact levels, reporting to `r`.
    fn levels(&self, r: &mut Reporter<impl FnMut(Progress<'_>)>) -> Outcome {
        let mut out = Outcome::default();
        let mut found: Vec<Found> = Vec::new();
        let (k, n) = self.req.shard;
        'levels: for (level, space) in self.spaces.iter().enumerate() {
            let Some(space) = space else { continue };
            let modules = level + 1;
            out.modules = modules;
            let (all, stats) = space.roots();
            if k == 1 {
                out.candidates += stats.candidates;
            }
            let roots = shard(&all, k, n);
            r.say(Progress::Level { modules, subtrees: roots.len() });
            let batch = (rayon::current_num_threads() * 4).max(1);
            let mut done = 0;
            for chunk in roots.chunks(batch) {
                let results: Vec<Walk> = chunk.par_iter().map(|r| self.subtree(space, r)).collect();
                for w in results {
                    out.solved += w.solved;
                    out.cut += w.cut;
                    out.unturned += w.unturned;
                    out.candidates += w.stats.candidates;
                    found.extend(w.found);
                }
                done += chunk.len();
                found = best(found, self.req.top);
                if let Some(b) = found.first() {
                    r.best(b);
                }
                r.say(Progress::Done(done));
                if self.late() {
                    out.stopped = Some(modules);
                    break 'levels;
                }
            }
            if found.len() >= self.req.top {
                break;
            }
        }
        out.found = found;
        out
    }

    /// Whether the request's time limit has passed.
    pub(super) fn late(&self) -> bool {
        self.req.deadline.is_some_and(|d| std::time::Instant::now() >= d)
    }

    /// One root's subtree: the arms found in it.
    fn subtree(&self, space: &Space, root: &[ModuleRef]) -> Walk<'_> {
        let mut w = Walk { design: Some(self), modules: space.modules(), ..Walk::default() };
        if root.len() == space.modules() {
            if let Some((scheme, geometry)) = space.check(root, true) {
                w.scheme(scheme, geometry);
            }
            return w;
        }
        let Some((scheme, geometry)) = space.check(root, false) else { return w };
        if w.prefix(&scheme, &geometry) {
            let mut stats = Stats::default();
            space.walk(&mut root.to_vec(), &mut w, &mut stats);
            w.stats = stats;
        }
        w
    }

    /// Whether some arm grown from `prefix` by `remaining` modules could
    /// reach the farthest target.
    pub(super) fn may_reach(&self, prefix: &Scheme, remaining: usize) -> bool {
        Chain::build(&self.catalog, prefix).is_ok_and(|chain| self.may_reach_chain(&chain, remaining))
    }

    /// [`Design::may_reach`] of a prefix's built chain.
    fn may_reach_chain(&self, chain: &Chain, remaining: usize) -> bool {
        let grown = if remaining == 0 {
            crate::reach::bound_of(&self.catalog, chain, false)
        } else {
            crate::reach::bound_of(&self.catalog, chain, true) + remaining as f64 * self.add
        };
        grown >= self.far
    }

    /// The cheap cuts of a complete arm, before any IK: its chain when it
    /// builds, may reach the farthest target and may turn its tool to
    /// every target's orientation (the exact search and the scout alike).
    pub(super) fn screen(&self, scheme: &Scheme) -> Result<Chain, Cut> {
        // An arm that does not build is cut, as a prefix that does not is.
        let chain =
            Chain::build(&self.catalog, scheme).ok().filter(|c| self.may_reach_chain(c, 0)).ok_or(Cut::Reach)?;
        if self.may_orient(&chain) {
            Ok(chain)
        } else {
            Err(Cut::Orientation)
        }
    }

    /// Whether the arm may turn its tool to every target's orientation
    /// (always, for positions only).
    fn may_orient(&self, chain: &Chain) -> bool {
        // Twice the IK's tolerance: a cut must never drop an arm IK
        // would accept.
        self.req.position_only || super::orient::may_orient(chain, &self.targets, 2.0 * TOL_RAD)
    }

    /// The arm's solutions at every target and its figures, when it
    /// reaches, holds and clears all of them.
    pub fn evaluate(&self, scheme: &Scheme, geometry: &Arc<Geometry>) -> Option<Found> {
        let chain = Chain::build(&self.catalog, scheme).ok()?;
        self.evaluate_chain(scheme, &chain, geometry)
    }

    /// [`Design::evaluate`] with the scheme's chain built.
    fn evaluate_chain(&self, scheme: &Scheme, chain: &Chain, geometry: &Arc<Geometry>) -> Option<Found> {
        self.assess(scheme, chain, geometry, None).found
    }

    /// How far the arm gets at each target, every start tried in turn:
    /// the exact search's test (`halt` None: it stops at the first target
    /// not held) and the scout's grade (every target graded, until `halt`).
    /// Past the time limit it stops with nothing found.
    pub(super) fn assess(
        &self,
        scheme: &Scheme,
        chain: &Chain,
        geometry: &Arc<Geometry>,
        halt: Option<&AtomicBool>,
    ) -> Assessment {
        let mut out = Assessment::default();
        let n = chain.dof();
        if n == 0 {
            return out;
        }
        let opts = IkOptions {
            mask: if self.req.position_only { Mask::POSITION } else { Mask::FULL },
            tol_mm: TOL_MM,
            tol_rad: TOL_RAD,
            max_iterations: IK_ITERATIONS,
            attempt_iterations: 40,
            ..IkOptions::default()
        };
        let seed_base = opts.rng_seed;
        let Ok(mut solver) = Solver::new(chain, opts) else { return out };
        let mut checker = geometry.checker();
        let mut hold = crate::sim::hold::Hold::new(chain);
        let mut prev = chain.home();
        let mut q = vec![0.0; n];
        let mut worst: Option<f64> = None;
        let mut cycle = 0.0;
        let mut solutions = Vec::with_capacity(self.targets.len());
        for (k, target) in self.targets.iter().enumerate() {
            if self.late() || halt.is_some_and(|h| h.load(Ordering::Relaxed)) {
                return Assessment::default();
            }
            let mut grade = Grade::Unreached;
            // Each target its own stream of starts, so the answer does not
            // depend on the thread or on what was solved before.
            let mut starts = SmallRng::seed_from_u64(seed_base ^ (k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            for attempt in 0..=RETRIES {
                // A retry starts at random joints within the limits: a
                // solution that collides is a posture, and another start
                // finds another (from home it would find the same again).
                let seed = if attempt == 0 { prev.clone() } else { random_q(chain, &mut starts) };
                let mut o = solver.options().clone();
                o.rng_seed = seed_base.wrapping_add(attempt);
                solver.set_options(o);
                let Ok(report) = solver.solve_into(target, &seed, &mut q) else { return out };
                if !report.reached {
                    if attempt == 0 {
                        // The attempts are seeded restarts already: more
                        // would only repeat the bounded search.
                        break;
                    }
                    continue;
                }
                if chain.out_of_limits(&q).is_some() {
                    grade = grade.max(Grade::Reached);
                    continue;
                }
                if checker.collides(&q) {
                    grade = grade.max(Grade::InLimits);
                    continue;
                }
                let held = hold.at(&q, self.payload.as_ref());
                if !held.within_rated {
                    grade = grade.max(Grade::Clear);
                    continue;
                }
                grade = Grade::Held;
                let here = held.utilisation_pct;
                worst = match (worst, here) {
                    (Some(a), Some(b)) => Some(a.max(b)),
                    (a, b) => a.or(b),
                };
                break;
            }
            out.grade += grade as u32;
            if grade != Grade::Held {
                if halt.is_none() {
                    return out;
                }
                continue;
            }
            cycle += leg(chain, &prev, &q);
            solutions.push(chain.to_user(&q));
            prev.copy_from_slice(&q);
        }
        if solutions.len() == self.targets.len() {
            out.found = Some(Found::new(scheme, worst, cycle, self.payload.map_or(0.0, |p| p.mass), solutions));
        }
        out
    }
}

/// Why [`Design::screen`] cut an arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Cut {
    Reach,
    Orientation,
}

/// How far the best start got at a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Grade {
    Unreached,
    /// IK's tolerances met, beyond a joint's limits.
    Reached,
    /// Within limits, colliding.
    InLimits,
    /// Free of collisions, over a joint's rated effort.
    Clear,
    Held,
}

/// An arm's grade over the targets (the sum of [`Grade`]s; the scout
/// climbs it) and, when every target is held, what the search keeps.
#[derive(Debug, Default)]
pub(super) struct Assessment {
    pub grade: u32,
    pub found: Option<Found>,
}

/// The time of a synchronised joint move from `a` to `b` at full speed
/// (the dry run's PTP profile).
pub fn leg(chain: &Chain, a: &[f64], b: &[f64]) -> f64 {
    let dist: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
    let speed: Vec<f64> = chain.joints.iter().map(|j| j.max_speed).collect();
    let accel: Vec<f64> = chain.joints.iter().map(|j| j.max_accel).collect();
    Profile::sync(&dist, &speed, &accel).duration
}

/// The most a module of type `t` can add to the reach of the chain it is
/// mounted on: its farthest body point or place from its mounting face's
/// origin at any joint value (about its axis: the distance to the axis
/// point plus from there; along it: plus the stroke).
fn added_reach(t: &ModuleType) -> f64 {
    let mut pts: Vec<(Vector3<f64>, f64)> = t.places.iter().map(|p| (Vector3::from(p.origin), 0.0)).collect();
    for b in &t.bodies {
        let r = b.shape.radius();
        for p in crate::space::symmetry::points(&b.shape, &Iso::identity()) {
            pts.push((Vector3::from(p), r));
        }
    }
    let far = |f: &dyn Fn(&Vector3<f64>) -> f64| pts.iter().map(|(p, r)| f(p) + r).fold(0.0, f64::max);
    match &t.joint {
        None => far(&|p| p.norm()),
        Some(j) if j.kind == JointKind::Revolute => {
            let a = Vector3::from(j.point);
            far(&|p| a.norm() + (p - a).norm())
        }
        Some(j) => far(&|p| p.norm()) + (j.max - j.min).abs(),
    }
}

/// One subtree's walk.
#[derive(Default)]
struct Walk<'d> {
    design: Option<&'d Design>,
    modules: usize,
    found: Vec<Found>,
    solved: u64,
    cut: u64,
    unturned: u64,
    stats: Stats,
}

impl<'d> Walk<'d> {
    fn d(&self) -> &'d Design {
        self.design.expect("set by Design::subtree")
    }
}

impl Visit for Walk<'_> {
    fn prefix(&mut self, scheme: &Scheme, _: &Arc<Geometry>) -> bool {
        // Past the time limit every subtree is cut (the outcome says so).
        if self.d().late() {
            return false;
        }
        let keep = self.d().may_reach(scheme, self.modules - scheme.modules.len());
        self.cut += u64::from(!keep);
        keep
    }

    fn scheme(&mut self, scheme: Scheme, geometry: Arc<Geometry>) {
        let d = self.d();
        if d.late() {
            return;
        }
        // One chain for every test of the arm.
        let chain = match d.screen(&scheme) {
            Ok(chain) => chain,
            Err(Cut::Reach) => {
                self.cut += 1;
                return;
            }
            Err(Cut::Orientation) => {
                self.unturned += 1;
                return;
            }
        };
        self.solved += 1;
        if let Some(f) = d.evaluate_chain(&scheme, &chain, &geometry) {
            self.found.push(f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::Frames;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_cut_never_drops_an_arm_that_gets_farther() {
        // Every 3-module arm's tool and bodies at random joints stay within
        // its 1- and 2-module prefixes' bounds plus what the modules to add
        // can add: so no arm a cut drops could reach farther.
        let catalog = default_catalog();
        let add = catalog.modules.iter().filter(|t| !t.first_only).map(added_reach).fold(0.0, f64::max);
        let space = Space::new(catalog.clone(), 3, Some(&[1, 2]), None).unwrap();
        let (roots, _) = space.roots();
        let mut rng = rand::rngs::SmallRng::seed_from_u64(17);
        let mut checked = 0;
        for root in roots.iter().step_by(7) {
            for scheme in &space.subtree(root).0 {
                let chain = Chain::build(&catalog, scheme).unwrap();
                let bounds: Vec<f64> = (1..3)
                    .map(|k| {
                        let mut p = scheme.clone();
                        p.modules.truncate(k);
                        p.tool.place = 1;
                        let c = Chain::build(&catalog, &p).unwrap();
                        crate::reach::bound_of(&catalog, &c, true) + (3 - k) as f64 * add
                    })
                    .collect();
                let mut frames = Frames::new(&chain);
                let mut q = vec![0.0; chain.dof()];
                for _ in 0..20 {
                    for (v, j) in q.iter_mut().zip(&chain.joints) {
                        *v = rng.gen_range(j.min..=j.max);
                    }
                    chain.fk_all(&q, &mut frames);
                    let far = frames.tool.translation.vector.norm();
                    for b in &bounds {
                        assert!(far <= *b, "{}: tool at {far} beyond the bound {b}", scheme.name);
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 1000, "{checked}");
    }
}
