//! Swept checks: is the straight joint-space motion from `q0` to `q1` free
//! of collisions, and if not, where is the first contact?
//!
//! Every point of the arm moves at most `sum_j w_j |dq_j| ds` when the
//! fraction of the motion advances by `ds` (w_j: the farthest any body
//! point beyond revolute joint j can be from its axis, 1 for a prismatic
//! joint), which bounds how fast any distance can shrink. Poses are checked
//! so that no point moves more than `resolution` (default 2 mm) between two
//! of them, except where the distance bounds prove the whole stretch up to
//! the next pose free (conservative advancement): that is what keeps long
//! motions in free space cheap. Bounding spheres bound distances first;
//! exact distances are computed only for pairs that might close soon.

use crate::catalog::{JointKind, Part};
use crate::kinematics::{Chain, Frames};

use super::model::{CollisionModel, Group, FLOOR_TOLERANCE};
use super::report::Contact;
use super::shapes::Posed;

/// The default largest motion of any point between two checked poses, mm.
pub const DEFAULT_RESOLUTION: f64 = 2.0;

/// Refine a bound to exact distances only when it alone would allow less
/// than this many minimum steps.
const REFINE: f64 = 8.0;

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

/// Per joint: the largest distance from its axis line (for revolute joints;
/// 1 for prismatic ones) of any body point it moves, over every
/// configuration; and per group the index of the last joint that moves it.
pub(crate) fn joint_reach(chain: &Chain, groups: &[Group]) -> (Vec<f64>, Vec<Option<usize>>, Vec<Option<usize>>) {
    let n = chain.dof();
    let mut frames = Frames::new(chain);
    let home = chain.home();
    chain.fk_all(&home, &mut frames);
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
    let slack = |j: usize| {
        let info = &chain.joints[j];
        match info.kind {
            JointKind::Prismatic => (info.max - info.home).abs().max((info.home - info.min).abs()),
            JointKind::Revolute => 0.0,
        }
    };
    let mut far = vec![0.0f64; n];
    let group_last: Vec<Option<usize>> = groups.iter().map(|g| last_joint(g.module, g.part)).collect();
    for (g, grp) in groups.iter().enumerate() {
        if let Some(k) = group_last[g] {
            let c = frames.part(grp.module, grp.part) * grp.bound.0;
            far[k] = far[k].max((c.coords - origin(k)).norm() + grp.bound.1 + slack(k));
        }
    }
    let centre_last: Vec<Option<usize>> = chain.centres.iter().map(|c| last_joint(c.module, c.part)).collect();
    for (k, c) in chain.centres.iter().enumerate() {
        if let Some(j) = centre_last[k] {
            let p = frames.part(c.module, c.part) * c.at;
            far[j] = far[j].max((p.coords - origin(j)).norm() + slack(j));
        }
    }
    for j in (0..n.saturating_sub(1)).rev() {
        let link = (origin(j + 1) - origin(j)).norm() + slack(j);
        far[j] = far[j].max(link + far[j + 1]);
    }
    let reach = (0..n)
        .map(|j| match chain.joints[j].kind {
            JointKind::Revolute => far[j],
            JointKind::Prismatic => 1.0,
        })
        .collect();
    (reach, group_last, centre_last)
}

impl CollisionModel {
    /// Checks the straight joint-space motion `q0` -> `q1` (rad / mm) with
    /// poses at most `resolution` mm of point motion apart (see the module
    /// notes); reports the first contact with its fraction, refined by
    /// bisection to a tenth of the resolution.
    pub fn sweep(&mut self, q0: &[f64], q1: &[f64], resolution: f64) -> Sweep {
        let n = q0.len();
        let resolution = if resolution > 0.0 { resolution } else { DEFAULT_RESOLUTION };
        // Motion per unit fraction: prefix sums of w_j |dq_j| along the chain.
        let mut prefix = vec![0.0; n];
        let mut acc = 0.0;
        for j in 0..n {
            acc += self.reach[j] * (q1[j] - q0[j]).abs();
            prefix[j] = acc;
        }
        let rate = |last: Option<usize>| last.map_or(0.0, |k| prefix[k]);
        let g_rate: Vec<f64> = self.group_last.iter().map(|l| rate(*l)).collect();
        let c_rate: Vec<f64> = self.centre_last.iter().map(|l| rate(*l)).collect();
        let total = g_rate.iter().chain(&c_rate).fold(0.0f64, |a, b| a.max(*b));
        let mut q = q0.to_vec();
        let mut samples = 0;
        if total <= 0.0 {
            samples += 1;
            let hit = self.check(q0);
            let first =
                (!hit.is_empty()).then(|| FirstContact { fraction: 0.0, joints: q0.to_vec(), contacts: hit.to_vec() });
            return Sweep { samples, first };
        }
        let min_step = resolution / total;
        let mut s = 0.0f64;
        let mut clean: Option<f64> = None;
        loop {
            lerp(q0, q1, s, &mut q);
            self.chain.fk_all(&q, &mut self.frames);
            samples += 1;
            let horizon = 1.0 - s;
            match self.advance(&g_rate, &c_rate, horizon, min_step * REFINE) {
                None => {
                    // First contact: bisect between the last clean pose and here.
                    let mut hi = s;
                    if let Some(mut lo) = clean {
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
                    }
                    lerp(q0, q1, hi, &mut q);
                    let contacts = self.check(&q).to_vec();
                    return Sweep { samples, first: Some(FirstContact { fraction: hi, joints: q, contacts }) };
                }
                Some(safe) => {
                    if s >= 1.0 {
                        return Sweep { samples, first: None };
                    }
                    clean = Some(s);
                    s = (s + safe.max(min_step)).min(1.0);
                }
            }
        }
    }

    /// At the pose in `self.frames`: None if it collides, else a fraction
    /// of motion over which nothing can come into contact (at most
    /// `horizon`). Bounds are refined to exact distances only where they
    /// would allow less than `refine` (or less than `horizon`).
    fn advance(&mut self, g_rate: &[f64], c_rate: &[f64], horizon: f64, refine: f64) -> Option<f64> {
        self.begin();
        let want = horizon.min(refine);
        let mut safe = horizon;
        // The paper's check.
        self.pose_centres();
        let min = self.min_centre_distance;
        for &(i, j) in &self.centre_pairs {
            let d = (self.centres_w[j] - self.centres_w[i]).norm();
            if d < min {
                return None;
            }
            let r = c_rate[i] + c_rate[j];
            if r > 0.0 {
                safe = safe.min((d - min) / r);
            }
        }
        let clearance = self.clearance;
        for p in 0..self.group_pairs.len() {
            let (ga, gb) = self.group_pairs[p];
            let r = g_rate[ga] + g_rate[gb];
            let gap = (self.group_c[gb] - self.group_c[ga]).norm() - self.groups[ga].bound.1 - self.groups[gb].bound.1;
            if gap >= clearance && (r <= 0.0 || (gap - clearance) >= want * r) {
                if r > 0.0 {
                    safe = safe.min((gap - clearance) / r);
                }
                continue;
            }
            for ba in self.groups[ga].bodies.clone() {
                for bb in self.groups[gb].bodies.clone() {
                    self.pose_body(ba);
                    self.pose_body(bb);
                    let bgap =
                        (self.body_c[bb] - self.body_c[ba]).norm() - self.bodies[ba].bound.1 - self.bodies[bb].bound.1;
                    let d = if bgap >= clearance && (r <= 0.0 || (bgap - clearance) >= want * r) {
                        bgap
                    } else {
                        let cut = clearance + r * want;
                        let d = super::distance::distance_within(&self.posed[ba], &self.posed[bb], cut).distance;
                        if d < clearance {
                            return None;
                        }
                        d
                    };
                    if r > 0.0 {
                        safe = safe.min((d - clearance) / r);
                    }
                }
            }
        }
        for i in 0..self.floor_groups.len() {
            let g = self.floor_groups[i];
            let r = g_rate[g];
            let low = self.group_c[g].z - self.groups[g].bound.1 + FLOOR_TOLERANCE;
            if low >= 0.0 && (r <= 0.0 || low >= want * r) {
                if r > 0.0 {
                    safe = safe.min(low / r);
                }
                continue;
            }
            for b in self.groups[g].bodies.clone() {
                self.pose_body(b);
                let low = self.posed[b].min_z() + FLOOR_TOLERANCE;
                if low < 0.0 {
                    return None;
                }
                if r > 0.0 {
                    safe = safe.min(low / r);
                }
            }
        }
        for o in 0..self.obstacles.len() {
            let (oc, or) = self.obstacles[o].bound;
            let obstacle: Posed = self.obstacles[o].posed;
            for (g, &r) in g_rate.iter().enumerate() {
                let gap = (self.group_c[g] - oc).norm() - or - self.groups[g].bound.1;
                if gap >= clearance && (r <= 0.0 || (gap - clearance) >= want * r) {
                    if r > 0.0 {
                        safe = safe.min((gap - clearance) / r);
                    }
                    continue;
                }
                for b in self.groups[g].bodies.clone() {
                    self.pose_body(b);
                    let d = super::distance::distance_within(&self.posed[b], &obstacle, clearance + r * want).distance;
                    if d < clearance {
                        return None;
                    }
                    if r > 0.0 {
                        safe = safe.min((d - clearance) / r);
                    }
                }
            }
        }
        Some(safe.max(0.0))
    }
}

fn lerp(q0: &[f64], q1: &[f64], s: f64, out: &mut [f64]) {
    for j in 0..q0.len() {
        out[j] = q0[j] + (q1[j] - q0[j]) * s;
    }
}
