//! The paper's collision check as a [`Collision`]: the distance between
//! module centre points of non-adjacent modules must stay above the
//! scheme's minimum, and no centre may go below the floor. Swept by
//! sampling so that no joint moves more than 1 deg (or 2 mm) per step.

use crate::kinematics::{Chain, Frames};
use crate::scheme::Scheme;

use super::plan::{Collision, Contact, Other};

pub struct CentreCheck<'a> {
    chain: &'a Chain,
    min: f64,
    /// Centre index pairs to check.
    pairs: Vec<(usize, usize)>,
    frames: Frames,
    q: Vec<f64>,
    pts: Vec<nalgebra::Point3<f64>>,
}

impl<'a> CentreCheck<'a> {
    pub fn new(chain: &'a Chain, scheme: &Scheme) -> CentreCheck<'a> {
        let allowed = |a: usize, b: usize| {
            scheme.collision.allowed.iter().any(|&(x, y)| (x == a && y == b) || (x == b && y == a))
        };
        let mut pairs = Vec::new();
        for k in 0..chain.centres.len() {
            for l in k + 1..chain.centres.len() {
                let (a, b) = (chain.centres[k].module, chain.centres[l].module);
                if a.abs_diff(b) > 1 && !allowed(a, b) {
                    pairs.push((k, l));
                }
            }
        }
        CentreCheck {
            chain,
            min: scheme.collision.min_centre_distance,
            pairs,
            frames: Frames::new(chain),
            q: vec![0.0; chain.dof()],
            pts: Vec::with_capacity(chain.centres.len()),
        }
    }

    /// The first violation at joint values `q`.
    pub fn at(&mut self, q: &[f64]) -> Option<Contact> {
        self.chain.fk_all(q, &mut self.frames);
        self.pts.clear();
        for k in 0..self.chain.centres.len() {
            self.pts.push(self.chain.centre(&self.frames, k));
        }
        let min2 = self.min * self.min;
        for &(k, l) in &self.pairs {
            let d2 = (self.pts[k] - self.pts[l]).norm_squared();
            if d2 < min2 {
                return Some(Contact {
                    fraction: 0.0,
                    module: self.chain.centres[k].module,
                    other: Other::Module(self.chain.centres[l].module),
                    distance: d2.sqrt(),
                    limit: self.min,
                    check: "centre-distance",
                });
            }
        }
        for (k, p) in self.pts.iter().enumerate() {
            let m = self.chain.centres[k].module;
            if m >= 2 && p.z < 0.0 {
                return Some(Contact {
                    fraction: 0.0,
                    module: m,
                    other: Other::Floor,
                    distance: p.z,
                    limit: 0.0,
                    check: "centre-distance",
                });
            }
        }
        None
    }
}

/// One step of a joint: 1 deg (revolute) or 2 mm (prismatic).
pub fn step(kind: crate::catalog::JointKind) -> f64 {
    match kind {
        crate::catalog::JointKind::Revolute => 1f64.to_radians(),
        crate::catalog::JointKind::Prismatic => 2.0,
    }
}

/// Steps needed so that no joint moves more than 1 deg / 2 mm per step.
pub fn steps(chain: &Chain, from: &[f64], to: &[f64]) -> usize {
    let mut n: f64 = 1.0;
    for (i, j) in chain.joints.iter().enumerate() {
        n = n.max(((to[i] - from[i]).abs() / step(j.kind)).ceil());
    }
    n.min(1e6) as usize
}

impl Collision for CentreCheck<'_> {
    fn sweep(&mut self, from: &[f64], to: &[f64]) -> Option<Contact> {
        let n = steps(self.chain, from, to);
        let mut q = std::mem::take(&mut self.q);
        let mut hit = None;
        for k in 0..=n {
            let s = k as f64 / n as f64;
            for i in 0..q.len() {
                q[i] = from[i] + (to[i] - from[i]) * s;
            }
            if let Some(mut c) = self.at(&q) {
                c.fraction = s;
                hit = Some(c);
                break;
            }
        }
        self.q = q;
        hit
    }
}
