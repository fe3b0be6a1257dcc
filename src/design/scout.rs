//! The scout: a goal-directed look at the space before the exact levels,
//! so that an arm that does the task is on the screen in seconds while the
//! proof that no arm of fewer modules does it takes its time (a level of 6
//! or 7 modules holds millions of arms).
//!
//! A look samples arms of the most modules asked for, where arms able to
//! do a task are commonest (at least the 6 joints a full pose wants, in
//! turn with any count): randomised depth-first descents through the same
//! canonical tree the exact search walks, with the same reach cut. Each
//! arm is graded target by target by how far the exact test's own starts
//! got (`Design::assess`: unreached, beyond limits, colliding, overloaded,
//! held). From the best arm of a batch that does well enough it climbs:
//! each step takes the best arm that differs in one column. An arm that
//! does the task is shrunk a module at a time while a smaller one (in
//! canonical form, climbed again) still does it; then a look at one module
//! fewer.
//!
//! Its arms are only a head start for "best so far": the result is the
//! exact search's, which finds every arm the scout can. Seeded per sample
//! and taken in batches of a fixed size, so the same arms come out on any
//! number of threads.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rayon::prelude::*;

use crate::collision::Geometry;
use crate::scheme::{ModuleRef, Scheme};
use crate::space::Space;

use super::result::Found;
use super::search::{Design, Grade, News};

/// Arms sampled at most (a task no arm does costs a bounded look).
pub const SAMPLES: usize = 2048;
/// Arms per batch: the unit of the stopping test, not of the threads.
const BATCH: usize = 64;
/// Nodes one descent may check before it gives up.
const DESCENT_NODES: usize = 2000;
/// Climbs at most, and steps per climb.
const CLIMBS: usize = 16;
const STEPS: usize = 16;
/// The joints a full pose needs in general (three for the point, three
/// for the turn); a position needs three.
const FULL_POSE_JOINTS: usize = 6;
const POSITION_JOINTS: usize = 3;

/// An arm the scout holds: its columns and how it did.
struct Graded {
    cols: Vec<ModuleRef>,
    grade: u32,
    found: Option<Found>,
}

/// An arm that does the task: its columns and what the search keeps.
struct Arm {
    cols: Vec<ModuleRef>,
    found: Found,
}

impl Graded {
    fn arm(self) -> Option<Arm> {
        Some(Arm { found: self.found?, cols: self.cols })
    }
}

impl Design {
    /// The scout: sends each arm it finds as it improves (one found at the
    /// most modules, shrunk while it can be, then a look at one module
    /// fewer, and so on down while a look finds one), until `halt`.
    pub(super) fn scout(&self, halt: &AtomicBool, send: &mut impl FnMut(News)) {
        let mut modules = self.req.max_modules;
        while modules >= 1 && !self.halted(halt) {
            // A level without arms of the joint counts asked for: below.
            let Some(full) = self.spaces[modules - 1].as_ref() else {
                modules -= 1;
                continue;
            };
            send(News::Look { modules, samples: SAMPLES });
            let Some(mut arm) = self.look(full, halt) else { break };
            send(News::Found(arm.found.clone()));
            while let Some(smaller) = self.shrink(&arm, halt) {
                arm = smaller;
                send(News::Found(arm.found.clone()));
            }
            modules = arm.cols.len() - 1;
        }
    }

    /// The scout's arms alone, in the order it finds them, without the
    /// exact levels (to see what it finds, on the calling pool).
    pub fn scout_alone(&self) -> Vec<Found> {
        let mut arms = Vec::new();
        self.scout(&AtomicBool::new(false), &mut |n| {
            if let News::Found(f) = n {
                arms.push(f);
            }
        });
        arms
    }

    /// Whether the scout is to stop: the levels ended, or time is up.
    fn halted(&self, halt: &AtomicBool) -> bool {
        halt.load(Ordering::Relaxed) || self.late()
    }

    /// Samples arms of `full`'s modules and climbs from the promising ones
    /// until one does the task.
    fn look(&self, full: &Space, halt: &AtomicBool) -> Option<Arm> {
        let modules = full.modules();
        let spaces = self.scout_spaces(modules);
        // Climb from the best arm of each batch that gets every target
        // within the limits on average, until one does the task.
        let mut climbs = 0;
        for start in (0..SAMPLES).step_by(BATCH) {
            if self.halted(halt) || climbs == CLIMBS || spaces.is_empty() {
                break;
            }
            // The richer joint counts first, in turn with the others.
            let space = &spaces[(start / BATCH) % spaces.len()];
            let batch: Vec<Option<Graded>> =
                (start..start + BATCH).into_par_iter().map(|i| self.sample(space, i, halt)).collect();
            let Some(top) = first_best(batch.into_iter().flatten().collect()) else { continue };
            if top.found.is_none() && top.grade < Grade::InLimits as u32 * self.targets_len() {
                continue;
            }
            climbs += 1;
            if let Some(arm) = self.climb(full, top, halt).arm() {
                return Some(arm);
            }
        }
        None
    }

    fn targets_len(&self) -> u32 {
        self.req.targets.len() as u32
    }

    /// The spaces of `modules` modules the scout samples: joint counts
    /// from the most the task may want up, then those the request allows.
    fn scout_spaces(&self, modules: usize) -> Vec<Space> {
        let want = if self.req.position_only { POSITION_JOINTS } else { FULL_POSE_JOINTS };
        let (lo, hi) = self.req.joints.clone().map_or((0, usize::MAX), |r| (*r.start(), *r.end()));
        let mut out = Vec::new();
        for least in [want, lo] {
            let least = least.clamp(lo, hi.max(lo));
            let Ok(space) = Space::new(self.catalog.clone(), modules, self.req.types.as_deref(), Some(least..=hi))
            else {
                continue;
            };
            if !out.iter().any(|s: &Space| s.joints() == space.joints()) {
                out.push(space);
            }
        }
        out
    }

    /// Sample `i` of the look at `space`'s modules: one random descent and
    /// its arm, graded.
    fn sample(&self, space: &Space, i: usize, halt: &AtomicBool) -> Option<Graded> {
        if self.halted(halt) {
            return None;
        }
        let stream = (space.modules() * SAMPLES + i) as u64 + 1;
        let mut rng = SmallRng::seed_from_u64(SCOUT_SEED ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut cols = Vec::with_capacity(space.modules());
        let mut nodes = DESCENT_NODES;
        let (scheme, geometry) = self.descend(space, &mut cols, &mut rng, &mut nodes)?;
        Some(self.graded(scheme, &geometry, halt))
    }

    /// A depth-first descent in random order to the first complete arm
    /// (checked, so canonical and realisable), cut where the search cuts;
    /// None when `nodes` run out first.
    fn descend(
        &self,
        space: &Space,
        cols: &mut Vec<ModuleRef>,
        rng: &mut SmallRng,
        nodes: &mut usize,
    ) -> Option<(Scheme, Arc<Geometry>)> {
        let mut next = space.next_columns(cols);
        next.shuffle(rng);
        for c in next {
            *nodes = nodes.checked_sub(1)?;
            cols.push(c);
            let complete = cols.len() == space.modules();
            if let Some((scheme, geometry)) = space.check(cols, complete) {
                if complete {
                    return Some((scheme, geometry));
                }
                if self.may_reach(&scheme, space.modules() - cols.len()) {
                    if let Some(arm) = self.descend(space, cols, rng, nodes) {
                        return Some(arm);
                    }
                }
            }
            cols.pop();
        }
        None
    }

    /// The arm of `cols` in its canonical form in `space`, graded at
    /// every target (None when it is not realisable there).
    fn grade(&self, space: &Space, cols: Vec<ModuleRef>, halt: &AtomicBool) -> Option<Graded> {
        if self.halted(halt) {
            return None;
        }
        let (scheme, geometry) = space.canonical(&cols)?;
        Some(self.graded(scheme, &geometry, halt))
    }

    /// A checked arm graded at every target (0 when the search's cuts
    /// drop it).
    fn graded(&self, scheme: Scheme, geometry: &Arc<Geometry>, halt: &AtomicBool) -> Graded {
        let (grade, found) = match self.screen(&scheme) {
            Ok(chain) => {
                let a = self.assess(&scheme, &chain, geometry, Some(halt));
                (a.grade, a.found)
            }
            Err(_) => (0, None),
        };
        Graded { cols: scheme.modules, grade, found }
    }

    /// Hill climbing in `space` from `arm`: each step takes the best arm
    /// that differs in one column (type, place or orientation), while the
    /// grade rises, until the arm does the task.
    fn climb(&self, space: &Space, mut arm: Graded, halt: &AtomicBool) -> Graded {
        for _ in 0..STEPS {
            if arm.found.is_some() || self.halted(halt) {
                break;
            }
            let mut next: Vec<Vec<ModuleRef>> = Vec::new();
            for i in 0..arm.cols.len() {
                for c in space.next_columns(&arm.cols[..i]) {
                    if c != arm.cols[i] {
                        let mut n = arm.cols.clone();
                        n[i] = c;
                        next.push(n);
                    }
                }
            }
            let graded: Vec<Option<Graded>> = next.into_par_iter().map(|n| self.grade(space, n, halt)).collect();
            if self.halted(halt) {
                break;
            }
            match first_best(graded.into_iter().flatten().collect()) {
                Some(b) if b.grade > arm.grade => arm = b,
                _ => break,
            }
        }
        arm
    }

    /// An arm of one module fewer that does the task: `arm` less one of
    /// its modules (in canonical form), the best of those climbed.
    fn shrink(&self, arm: &Arm, halt: &AtomicBool) -> Option<Arm> {
        let n = arm.cols.len();
        if n < 2 || self.halted(halt) {
            return None;
        }
        let space = self.spaces[n - 2].as_ref()?;
        let less: Vec<Option<Graded>> = (0..n)
            .into_par_iter()
            .map(|k| {
                let mut c = arm.cols.clone();
                c.remove(k);
                self.grade(space, c, halt)
            })
            .collect();
        let top = first_best(less.into_iter().flatten().collect())?;
        self.climb(space, top, halt).arm()
    }
}

/// The arm of the highest grade (a found one first), the first in order
/// among equals.
fn first_best(arms: Vec<Graded>) -> Option<Graded> {
    let mut best: Option<Graded> = None;
    for a in arms {
        let key = |g: &Graded| (g.found.is_some(), g.grade);
        if best.as_ref().is_none_or(|b| key(&a) > key(b)) {
            best = Some(a);
        }
    }
    best
}

/// The scout's own stream of samples.
const SCOUT_SEED: u64 = 0x5c07_d0e5_1ab5_0017;
