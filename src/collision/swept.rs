//! Swept checks: is the straight joint-space motion from `q0` to `q1` free
//! of collisions, and if not, where is the first contact?
//!
//! Every point of the arm moves at most `sum_j w_j |dq_j| ds` when the
//! fraction of the motion advances by `ds` (w_j: the farthest any body
//! point beyond revolute joint j can be from its axis, 1 for a prismatic
//! joint), which bounds how fast a distance to the floor or an obstacle
//! can shrink. Two parts of the arm move rigidly together under the joints
//! before both, so their distance changes only through the joints between
//! them: a much smaller rate for neighbours on the chain. Poses are checked
//! so that no point moves more than `resolution` (default 2 mm) between two
//! of them, except where the distance bounds prove the whole stretch up to
//! the next pose free (conservative advancement): that is what keeps long
//! motions in free space cheap. Bounding spheres bound distances first;
//! exact distances are computed only for pairs that might close soon.
//!
//! The items that might limit a step get a pose-local rate instead: each
//! joint's |dq| times the item's distance from that joint's axis at the
//! current pose (plus its radius). It bounds the motion over the whole
//! rest of the motion, not just its start: moving all joints by a fraction
//! h turns the arm about each joint's axis as it is now, one after the
//! other (FK at q + h dq is a product of those turns, each conjugated by
//! the frame at q), and a point's displacement is at most the sum of what
//! each turn alone does to it, a chord no longer than the arc. The same
//! holds for the height (level joints, whose turns keep heights, come
//! only after joints that keep their direction) and, over the joints
//! between, for the distance of two items.

use crate::catalog::{JointKind, Part};
use crate::kinematics::{Chain, Frames};
use nalgebra::Point3;

use super::distance::{distance_lower_bound, distance_within};
use super::model::{Checker, Group, FLOOR_TOLERANCE};
use super::report::Contact;
use super::shapes::Posed;

/// How much longer than the last step a swept pose asks for, unless the
/// last one reached its cap: 1.1 costs the fewest instructions on arm8's
/// 90-degree motion (609k; 635k at 1.15, 689k at 1.25, 775k at 1.5).
const STEP_GROWTH: f64 = 1.1;

/// The default largest motion of any point between two checked poses, mm.
pub const DEFAULT_RESOLUTION: f64 = 2.0;

/// The first collision along a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstContact {
    /// 0..1 of the motion.
    pub fraction: f64,
    /// Joint values there (rad / mm).
    pub joints: Vec<f64>,
    pub contacts: Vec<Contact>,
}

/// The outcome of a swept check.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Poses checked (bisection of the first contact included).
    pub samples: usize,
    pub first: Option<FirstContact>,
}

impl Sweep {
    pub fn collides(&self) -> bool {
        self.first.is_some()
    }
}

/// Motion bounds of a chain for swept checks, fixed at build time.
#[derive(Debug, Clone, Default)]
pub(crate) struct Reach {
    /// Number of joints.
    pub n: usize,
    /// Per item (groups, then centres): the last joint that moves it.
    pub last: Vec<Option<usize>>,
    /// `arm[item * n + j]`: how far a point of the item moves per unit of
    /// joint j's motion (rad or mm), for j up to `last[item]`: a bound on
    /// its distance from a revolute axis over every configuration, 1 for a
    /// prismatic joint.
    pub arm: Vec<f64>,
    /// Per joint: whether it never changes the height of anything (a turn
    /// about an axis that stays vertical, a slide along one that stays
    /// horizontal).
    pub level: Vec<bool>,
    /// A bound on the distance of every centre from the world origin over
    /// all configurations within the joint limits (mm).
    pub centre_bound: f64,
}

impl Reach {
    /// Items are `groups` then the chain's centres.
    pub(crate) fn new(chain: &Chain, groups: &[Group]) -> Reach {
        let n = chain.dof();
        let mut frames = Frames::new(chain);
        chain.fk_all(&chain.home(), &mut frames);
        let last_joint = |module: usize, part: Part| -> Option<usize> {
            (0..n).rev().find(|&j| {
                let m = chain.joints[j].module;
                m < module || (m == module && part == Part::Moving)
            })
        };
        let origin = |j: usize| {
            let m = chain.joints[j].module;
            (frames.fixed[m] * chain.modules[m].axis).translation.vector
        };
        // How far joint j can move from home (rad or mm), and so how far a
        // prismatic joint can move its side from the home pose.
        let range = |j: usize| {
            let info = &chain.joints[j];
            (info.max - info.home).abs().max((info.home - info.min).abs())
        };
        let slack = |j: usize| match chain.joints[j].kind {
            JointKind::Prismatic => range(j),
            JointKind::Revolute => 0.0,
        };
        // Items: (world point at home, radius, part frame's last joint).
        let mut items: Vec<(nalgebra::Point3<f64>, f64, Option<usize>)> = groups
            .iter()
            .map(|g| (frames.part(g.module, g.part) * g.bound.0, g.bound.1, last_joint(g.module, g.part)))
            .collect();
        items.extend(
            chain.centres.iter().map(|c| (frames.part(c.module, c.part) * c.at, 0.0, last_joint(c.module, c.part))),
        );
        // The distance between consecutive joint origins is fixed by the
        // rigid link between them (plus a prismatic joint's travel).
        let link: Vec<f64> = (0..n.saturating_sub(1)).map(|j| (origin(j + 1) - origin(j)).norm() + slack(j)).collect();
        let mut arm = vec![0.0; items.len() * n];
        for (i, &(p, r, last)) in items.iter().enumerate() {
            let Some(k) = last else { continue };
            let mut d = (p.coords - origin(k)).norm() + r + slack(k);
            for j in (0..=k).rev() {
                if j < k {
                    d += link[j];
                }
                arm[i * n + j] = match chain.joints[j].kind {
                    JointKind::Revolute => d,
                    JointKind::Prismatic => 1.0,
                };
            }
        }
        // Joints that never change a height: a joint's axis keeps its world
        // direction if every joint before it slides, or turns about a
        // parallel axis that keeps its own; such an axis, if vertical for
        // a turn or horizontal for a slide, moves nothing up or down.
        let dir = |j: usize| {
            let m = chain.joints[j].module;
            (frames.fixed[m] * chain.modules[m].axis).rotation * nalgebra::Vector3::x()
        };
        let mut fixed_dir = vec![false; n];
        for j in 0..n {
            fixed_dir[j] = (0..j).all(|i| {
                chain.joints[i].kind == JointKind::Prismatic || (fixed_dir[i] && dir(i).cross(&dir(j)).norm() < 1e-9)
            });
        }
        let level = (0..n)
            .map(|j| {
                let z = dir(j).z.abs();
                fixed_dir[j]
                    && match chain.joints[j].kind {
                        JointKind::Revolute => (z - 1.0).abs() < 1e-9,
                        JointKind::Prismatic => z < 1e-9,
                    }
            })
            .collect();
        // Every centre lies within its home distance from the origin plus
        // how far moving each joint over its whole range can take it.
        let centre_bound = (groups.len()..items.len())
            .map(|i| items[i].0.coords.norm() + (0..n).map(|j| arm[i * n + j] * range(j)).sum::<f64>())
            .fold(0.0, f64::max);
        Reach { n, last: items.iter().map(|i| i.2).collect(), arm, level, centre_bound }
    }

    /// How fast item `i` can move up or down per unit fraction of the
    /// motion `dq`: as [`Rates::abs`], without the joints that change no
    /// height.
    fn vertical(&self, i: usize, dq: &[f64]) -> f64 {
        let Some(k) = self.last[i] else { return 0.0 };
        (0..=k).filter(|&j| !self.level[j]).map(|j| self.arm[i * self.n + j] * dq[j].abs()).sum()
    }

    /// `pref[item * n + j]`: the motion of the item per unit fraction of
    /// the motion `dq` due to joints 0..=j.
    fn prefix(&self, dq: &[f64], pref: &mut Vec<f64>) {
        pref.clear();
        pref.resize(self.arm.len(), 0.0);
        for item in 0..self.last.len() {
            let mut acc = 0.0;
            for j in 0..self.n {
                acc += self.arm[item * self.n + j] * dq[j].abs();
                pref[item * self.n + j] = acc;
            }
        }
    }
}

/// Rates (mm of point motion per unit fraction) for one motion.
struct Rates<'a> {
    reach: &'a Reach,
    pref: &'a [f64],
    groups: usize,
}

impl Rates<'_> {
    #[inline]
    fn upto(&self, item: usize, j: Option<usize>) -> f64 {
        j.map_or(0.0, |j| self.pref[item * self.reach.n + j])
    }

    /// How fast item `i` (a group, or centre `i - groups`) moves in the world.
    #[inline]
    fn abs(&self, i: usize) -> f64 {
        self.upto(i, self.reach.last[i])
    }

    /// How fast the distance between items `a` and `b` can change: joints
    /// before both move them rigidly together, so only the joints between
    /// count, acting on the item farther out.
    #[inline]
    fn rel(&self, a: usize, b: usize) -> f64 {
        let (ka, kb) = (self.reach.last[a], self.reach.last[b]);
        if ka <= kb {
            self.upto(b, kb) - self.upto(b, ka)
        } else {
            self.upto(a, ka) - self.upto(a, kb)
        }
    }

    #[inline]
    fn centre(&self, k: usize) -> usize {
        self.groups + k
    }
}

impl Checker {
    /// Checks the straight joint-space motion `q0` -> `q1` (rad / mm, one
    /// value per joint each) with poses at most `resolution` mm of point
    /// motion apart (see the module notes); reports the first contact with
    /// its fraction, refined by bisection to a tenth of the resolution.
    pub fn sweep(&mut self, q0: &[f64], q1: &[f64], resolution: f64) -> Sweep {
        let resolution = if resolution > 0.0 { resolution } else { DEFAULT_RESOLUTION };
        let mut samples = 1;
        // The start pose, fully: afterwards only what moves is looked at.
        // Most starts are clean, and need no contacts listed.
        if self.collides(q0) {
            let first = FirstContact { fraction: 0.0, joints: q0.to_vec(), contacts: self.check(q0).to_vec() };
            return Sweep { samples, first: Some(first) };
        }
        let dq: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| b - a).collect();
        let mut pref = std::mem::take(&mut self.sweep_pref);
        self.geo.reach.prefix(&dq, &mut pref);
        let mut mv = std::mem::take(&mut self.moving);
        let total = self.moving_items(&dq, &pref, &mut mv);
        self.sweep_pref = pref;
        if total <= 0.0 {
            self.moving = mv;
            return Sweep { samples, first: None };
        }
        let min_step = resolution / total;
        let mut q = q0.to_vec();
        let mut clean = 0.0f64;
        let mut s = 0.0f64;
        // The start pose is in place and begun, its group centres and the
        // bodies the check above looked at posed (`collides` began it):
        // the first step reuses them.
        let (mut last, mut capped) = (0.0f64, false);
        let hit = loop {
            // Asking for little more than the last step keeps every cutoff
            // tight (few items to bound, square roots and distances): steps
            // limited by an item change slowly. A step that reaches the cap
            // doubles the next one, so that free stretches are crossed fast.
            let grow = if capped { 2.0 } else { STEP_GROWTH };
            let cap = if last > 0.0 { (grow * last).max(min_step) } else { 1.0 };
            let ask = (1.0 - s).min(cap);
            let step = match self.advance(&mv, ask) {
                None => break Some(s),
                Some(step) => step,
            };
            capped = step >= ask;
            if s >= 1.0 {
                break None;
            }
            clean = s;
            s = (s + step.max(min_step)).min(1.0);
            last = s - clean;
            lerp(q0, q1, s, &mut q);
            self.fk(&q);
            self.begin();
            samples += 1;
        };
        let result = hit.map(|s| {
            // First contact: bisect between the last clean pose and here.
            let (mut lo, mut hi) = (clean, s);
            while (hi - lo) * total > 0.1 * resolution {
                let mid = 0.5 * (lo + hi);
                lerp(q0, q1, mid, &mut q);
                samples += 1;
                if self.collides(&q) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            lerp(q0, q1, hi, &mut q);
            let contacts = self.check(&q).to_vec();
            FirstContact { fraction: hi, joints: q.clone(), contacts }
        });
        self.moving = mv;
        Sweep { samples, first: result }
    }

    /// The items whose distances change along the motion, with how fast
    /// (mm per unit fraction); returns the fastest point motion.
    fn moving_items(&self, dq: &[f64], pref: &[f64], mv: &mut Moving) -> f64 {
        let rates = Rates { reach: &self.geo.reach, pref, groups: self.geo.groups.len() };
        mv.clear();
        mv.dq.extend(dq.iter().map(|v| v.abs()));
        let c = &self.geo.centres;
        for &(i, j) in &c.pairs {
            let r = rates.rel(rates.centre(i), rates.centre(j));
            if r > 0.0 {
                mv.centres.push((i, j, r));
            }
        }
        for (&(ga, gb), &reach) in self.geo.near_pairs.iter().zip(&self.geo.near_reach) {
            let r = rates.rel(ga, gb);
            if r > 0.0 {
                mv.pairs.push((ga, gb, r, reach));
            }
        }
        for &g in &self.geo.floor_groups {
            // Only height matters for the floor.
            let r = self.geo.reach.vertical(g, dq);
            if r > 0.0 {
                mv.floor.push((g, r));
            }
        }
        for o in 0..self.geo.obstacles.len() {
            for g in 0..self.geo.groups.len() {
                let r = rates.abs(g);
                if r > 0.0 {
                    mv.obstacles.push((o, g, r));
                }
            }
        }
        (0..self.geo.reach.last.len()).map(|i| rates.abs(i)).fold(0.0f64, f64::max)
    }

    /// At the pose of the last FK: None if a moving item is in contact,
    /// else a fraction of motion (at most `horizon`) over which none can
    /// come into contact. Centre distances are exact; the shape items
    /// (group pairs, floor, obstacles) first get a bounding-sphere step, and
    /// only those below the best step found so far are refined (body
    /// spheres, then distance bounds), the smallest first, so that few
    /// distances are computed. An item that might limit the step by its
    /// all-configuration rate is given its pose-local rate (see the
    /// module notes) before it counts. The pose is the last FK's, begun.
    fn advance(&mut self, mv: &Moving, horizon: f64) -> Option<f64> {
        self.pose_axes();
        let mut best = horizon;
        self.pose_centres();
        let min = self.geo.min_centre_distance;
        for &(i, j, r) in &mv.centres {
            let (pi, pj) = (self.centre_at.at[i], self.centre_at.at[j]);
            let d2 = (pj - pi).norm_squared();
            let reach = min + r * best;
            if d2 < reach * reach {
                let d = d2.sqrt();
                if d < min {
                    return None;
                }
                let (gi, gj) = (self.geo.groups.len() + i, self.geo.groups.len() + j);
                let rate = r.min(self.relative_rate(mv, (gi, pi, 0.0), (gj, pj, 0.0)));
                best = best.min((d - min) / rate);
            }
        }
        let clearance = self.geo.clearance;
        let mut items = std::mem::take(&mut self.sweep_items);
        items.clear();
        for &(ga, gb, r, reach) in &mv.pairs {
            // Squared first: most pairs are far and need no square root.
            let d2 = (self.group_c[gb] - self.group_c[ga]).norm_squared();
            let limit = reach + r * best;
            if d2 < limit * limit {
                let gap = d2.sqrt() - reach;
                let (a, b) = (&self.geo.groups[ga], &self.geo.groups[gb]);
                let rate =
                    r.min(self.relative_rate(mv, (ga, self.group_c[ga], a.bound.1), (gb, self.group_c[gb], b.bound.1)));
                if gap < rate * best {
                    items.push(Item { step: gap / rate, what: What::Pair(ga, gb, rate) });
                }
            }
        }
        for &(g, r) in &mv.floor {
            let low = self.group_c[g].z - self.geo.groups[g].bound.1 + FLOOR_TOLERANCE;
            if low < r * best {
                let rate = r.min(self.floor_rate(mv, (g, self.group_c[g], self.geo.groups[g].bound.1)));
                if low < rate * best {
                    items.push(Item { step: low / rate, what: What::Floor(g, rate) });
                }
            }
        }
        for &(o, g, r) in &mv.obstacles {
            let (oc, or) = self.geo.obstacles[o].bound;
            let gap = (self.group_c[g] - oc).norm() - or - self.geo.groups[g].bound.1 - clearance;
            if gap < r * best {
                let rate = r.min(self.rate(mv, (g, self.group_c[g], self.geo.groups[g].bound.1), None));
                if gap < rate * best {
                    items.push(Item { step: gap / rate, what: What::Obstacle(o, g, rate) });
                }
            }
        }
        // The most limiting item first, then every item that still limits.
        if let Some(k) = (0..items.len()).min_by(|&a, &b| items[a].step.total_cmp(&items[b].step)) {
            items.swap(0, k);
        }
        let mut result = Some(());
        for it in &items {
            if it.step >= best {
                continue;
            }
            match self.refine(it.what, best) {
                None => {
                    result = None;
                    break;
                }
                Some(step) => best = best.min(step),
            }
        }
        self.sweep_items = items;
        result.map(|()| best.max(0.0))
    }

    /// Body-level step of one item (None: in contact now), not looking
    /// closer at anything that cannot limit below `best`.
    fn refine(&mut self, what: What, mut best: f64) -> Option<f64> {
        let clearance = self.geo.clearance;
        match what {
            What::Pair(ga, gb, r) => {
                let (ra, rb) = self.pose_pair_centres(ga, gb);
                for ba in ra {
                    for bb in rb.clone() {
                        // Squared: most body pairs cannot limit the step.
                        let (bodies, c) = (&self.geo.bodies, &self.body_c);
                        let reach = bodies[ba].bound.1 + bodies[bb].bound.1 + clearance + r * best;
                        if (c[bb] - c[ba]).norm_squared() >= reach * reach {
                            continue;
                        }
                        self.pose_body(ba);
                        self.pose_body(bb);
                        let d = self.bound_or_contact(&self.posed[ba], &self.posed[bb], clearance + r * best)?;
                        best = best.min(d / r);
                    }
                }
            }
            What::Floor(g, r) => {
                for b in self.geo.groups[g].bodies.clone() {
                    self.pose_body(b);
                    let low = self.posed[b].min_z() + FLOOR_TOLERANCE;
                    if low < 0.0 {
                        return None;
                    }
                    best = best.min(low / r);
                }
            }
            What::Obstacle(o, g, r) => {
                let (oc, or) = self.geo.obstacles[o].bound;
                let obstacle: Posed = self.geo.obstacles[o].posed;
                for b in self.geo.groups[g].bodies.clone() {
                    let gap = (self.body_centre(b) - oc).norm() - or - self.geo.bodies[b].bound.1 - clearance;
                    if gap >= r * best {
                        continue;
                    }
                    self.pose_body(b);
                    let d = self.bound_or_contact(&self.posed[b], &obstacle, clearance + r * best)?;
                    best = best.min(d / r);
                }
            }
        }
        Some(best)
    }

    /// Each revolute joint's axis at the frames of the last FK (origin,
    /// direction): the x axis of the frame after it.
    fn pose_axes(&mut self) {
        for j in 0..self.geo.reach.n {
            let f = &self.joint[j + 1];
            self.axes[j] = (self.geo.chain.kinds[j] == JointKind::Revolute)
                .then(|| (f.translation.vector, f.rotation.matrix().column(0).into_owned()));
        }
    }

    /// The pose-local rate of item `a` or `b` (item, world centre now,
    /// radius) relative to the other: the one farther out, moved by the
    /// joints between (see [`Rates::rel`] and the module notes).
    #[inline]
    fn relative_rate(&mut self, mv: &Moving, a: (usize, Point3<f64>, f64), b: (usize, Point3<f64>, f64)) -> f64 {
        let (ka, kb) = (self.geo.reach.last[a.0], self.geo.reach.last[b.0]);
        if ka <= kb {
            self.rate(mv, b, ka)
        } else {
            self.rate(mv, a, kb)
        }
    }

    /// The pose-local rate of `item` (index, world centre now, radius) by
    /// the joints after `after` (all when None) up to its last, at the
    /// frames of the last FK: each joint's |dq| times the item's distance
    /// from its axis now (1 for a slide). A difference of prefix sums over
    /// the joints, computed once per item and pose, so that a pair costs
    /// the same whatever the joints between.
    fn rate(&mut self, mv: &Moving, (item, p, radius): (usize, Point3<f64>, f64), after: Option<usize>) -> f64 {
        let Some(k) = self.geo.reach.last[item] else { return 0.0 };
        let base = item * self.geo.reach.n;
        if self.rate_gen[item] != self.generation {
            self.rate_gen[item] = self.generation;
            let (mut acc, mut turns) = (0.0, 0.0);
            for j in 0..=k {
                acc += self.joint_speed(mv, j, &p);
                turns += self.turn_speed(mv, j);
                (self.rate_pref[base + j], self.turn_pref[base + j]) = (acc, turns);
            }
        }
        let below = |v: &[f64]| after.map_or(0.0, |f| v[base + f]);
        // Every point of the item is within `radius` of its centre.
        self.rate_pref[base + k] - below(&self.rate_pref) + radius * (self.turn_pref[base + k] - below(&self.turn_pref))
    }

    /// As [`Checker::rate`] for the height of `item` over every
    /// joint: the joints that change no height are left out.
    fn floor_rate(&self, mv: &Moving, (item, p, radius): (usize, Point3<f64>, f64)) -> f64 {
        let Some(k) = self.geo.reach.last[item] else { return 0.0 };
        (0..=k)
            .filter(|&j| !self.geo.reach.level[j])
            .map(|j| self.joint_speed(mv, j, &p) + radius * self.turn_speed(mv, j))
            .sum()
    }

    /// How fast joint j alone moves the point `p` now (mm per unit
    /// fraction): |dq| times its distance from the axis, or |dq| for a
    /// slide.
    #[inline]
    fn joint_speed(&self, mv: &Moving, j: usize, p: &Point3<f64>) -> f64 {
        match self.axes[j] {
            Some((o, x)) => mv.dq[j] * (p.coords - o).cross(&x).norm(),
            None => mv.dq[j],
        }
    }

    /// |dq| of joint j if it turns (what a radius adds to its speed), else 0.
    #[inline]
    fn turn_speed(&self, mv: &Moving, j: usize) -> f64 {
        if self.axes[j].is_some() {
            mv.dq[j]
        } else {
            0.0
        }
    }

    /// The gap beyond the clearance between two shapes as a lower bound
    /// (within 5 %), or None if they are closer than the clearance.
    #[inline]
    fn bound_or_contact(&self, a: &Posed, b: &Posed, cutoff: f64) -> Option<f64> {
        let clearance = self.geo.clearance;
        let lower = distance_lower_bound(a, b, cutoff, 0.05);
        if lower >= clearance {
            return Some(lower - clearance);
        }
        let exact = distance_within(a, b, clearance).distance;
        (exact >= clearance).then_some(exact - clearance)
    }
}

/// What changes along one motion: (items, rate in mm per unit fraction).
#[derive(Debug, Clone, Default)]
pub(crate) struct Moving {
    /// |dq| per joint (for pose-local rates).
    dq: Vec<f64>,
    centres: Vec<(usize, usize, f64)>,
    /// Group pairs with their rate and the centre distance below which
    /// their spheres come within the clearance (`near_reach`).
    pairs: Vec<(usize, usize, f64, f64)>,
    floor: Vec<(usize, f64)>,
    obstacles: Vec<(usize, usize, f64)>,
}

impl Moving {
    fn clear(&mut self) {
        self.dq.clear();
        self.centres.clear();
        self.pairs.clear();
        self.floor.clear();
        self.obstacles.clear();
    }
}

/// A shape item of the swept check with its coarse step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Item {
    step: f64,
    what: What,
}

#[derive(Debug, Clone, Copy)]
enum What {
    /// Two groups and their relative rate.
    Pair(usize, usize, f64),
    /// A group against the floor.
    Floor(usize, f64),
    /// Obstacle, group.
    Obstacle(usize, usize, f64),
}

fn lerp(q0: &[f64], q1: &[f64], s: f64, out: &mut [f64]) {
    for j in 0..q0.len() {
        out[j] = q0[j] + (q1[j] - q0[j]) * s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::{example_schemes, random_q};
    use rand::{Rng, SeedableRng};

    /// What changes along the motion `q0` -> `q1`, as a sweep sets it up.
    fn motion(m: &Checker, q0: &[f64], q1: &[f64]) -> Moving {
        let dq: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| b - a).collect();
        let (mut pref, mut mv) = (Vec::new(), Moving::default());
        m.reach.prefix(&dq, &mut pref);
        m.moving_items(&dq, &pref, &mut mv);
        mv
    }

    /// Every centre at fraction `t` of the motion `q0` -> `q1`, with the
    /// model's frames left there.
    fn centres_at(m: &mut Checker, q0: &[f64], q1: &[f64], t: f64) -> Vec<Point3<f64>> {
        let mut q = q0.to_vec();
        lerp(q0, q1, t, &mut q);
        m.fk(&q);
        m.begin();
        m.pose_centres();
        m.centre_at.at.clone()
    }

    #[test]
    fn local_bounds_hold_along_random_motions() {
        // From a random point of a random motion, no centre pair's distance
        // and no centre's height changes by more than the pose-local rate
        // allows, over any stretch after it, however long.
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        let mut checked = 0;
        for scheme in example_schemes() {
            let mut m = Checker::build(&default_catalog(), &scheme).expect("compiles");
            let g = m.groups.len();
            for _ in 0..20 {
                let (q0, q1) = (random_q(&m.chain, &mut rng), random_q(&m.chain, &mut rng));
                let mv = motion(&m, &q0, &q1);
                let s = rng.gen_range(0.0..0.9);
                let p0 = centres_at(&mut m, &q0, &q1, s);
                m.pose_axes();
                let pairs = m.centres.pairs.clone();
                let rates: Vec<f64> = pairs
                    .iter()
                    .map(|&(i, j)| m.relative_rate(&mv, (g + i, p0[i], 0.0), (g + j, p0[j], 0.0)))
                    .collect();
                let floors: Vec<f64> = (0..p0.len()).map(|k| m.floor_rate(&mv, (g + k, p0[k], 0.0))).collect();
                for step in 1..=40 {
                    let h = (1.0 - s) * f64::from(step) / 40.0;
                    let p = centres_at(&mut m, &q0, &q1, s + h);
                    for (&(i, j), rate) in pairs.iter().zip(&rates) {
                        let change = ((p[i] - p[j]).norm() - (p0[i] - p0[j]).norm()).abs();
                        assert!(change <= rate * h + 1e-9, "{}: pair {i}-{j} over {h}", scheme.name);
                        checked += 1;
                    }
                    for (k, rate) in floors.iter().enumerate() {
                        assert!((p[k].z - p0[k].z).abs() <= rate * h + 1e-9, "{}: height {k}", scheme.name);
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked} checks");
    }

    #[test]
    fn the_rate_holds_for_points_that_start_near_an_axis() {
        // A centre that starts near a joint's axis gets almost no speed from
        // that joint at first, and more as the joint after it moves it off
        // the axis: over the whole motion it still moves no farther than
        // the rate at the start allows.
        let mut rng = rand::rngs::SmallRng::seed_from_u64(9);
        let (mut checked, mut tight) = (0, 0);
        for scheme in example_schemes() {
            let mut m = Checker::build(&default_catalog(), &scheme).expect("compiles");
            let g = m.groups.len();
            let n = m.chain.dof();
            for k in 0..m.centres.len() {
                let Some(last) = m.reach.last[g + k] else { continue };
                let turning: Vec<usize> = (0..last).filter(|&j| m.chain.kinds[j] == JointKind::Revolute).collect();
                for j in turning {
                    // The start pose nearest to putting centre k on axis j.
                    let mut frames = vec![crate::kinematics::Iso::identity(); n + 1];
                    let from_axis = |q: &[f64], frames: &mut Vec<crate::kinematics::Iso>| {
                        super::super::model::joint_frames(&m.chain, q, frames);
                        let (anchor, at) = m.centre_local[k];
                        let (p, f) = (frames[anchor] * at, &frames[j + 1]);
                        (p.coords - f.translation.vector).cross(&f.rotation.matrix().column(0)).norm()
                    };
                    let q0 = (0..300)
                        .map(|_| random_q(&m.chain, &mut rng))
                        .min_by(|a, b| from_axis(a, &mut frames).total_cmp(&from_axis(b, &mut frames)))
                        .expect("poses");
                    // Only joint j and the next move.
                    let mut q1 = q0.clone();
                    let other = random_q(&m.chain, &mut rng);
                    q1[j] = other[j];
                    q1[j + 1] = other[j + 1];
                    let mv = motion(&m, &q0, &q1);
                    let p0 = centres_at(&mut m, &q0, &q1, 0.0)[k];
                    m.pose_axes();
                    let rate = m.rate(&mv, (g + k, p0, 0.0), None);
                    for step in 1..=50 {
                        let h = f64::from(step) / 50.0;
                        let moved = (centres_at(&mut m, &q0, &q1, h)[k] - p0).norm();
                        assert!(moved <= rate * h + 1e-9, "{}: centre {k}, joint {j}, {h}", scheme.name);
                        tight += usize::from(moved > 0.9 * rate * h);
                        checked += 1;
                    }
                }
            }
        }
        // The rate is close to the motion, not just above it.
        assert!(tight > checked / 20, "{tight} of {checked} within 10 %");
    }
}
