//! The paper's check: the distances between the geometric centres of all
//! module pairs (parent and child excluded, as they always touch; and the
//! scheme's allowed pairs) against the minimum centre distance.
//!
//! Centres are kept in module order as three coordinate arrays, so that
//! the distances from one centre to every later non-adjacent one form a
//! contiguous, branch-free (vectorisable) loop; the rare pair below the
//! minimum is then looked at one by one.

use super::model::CollisionModel;
use super::report::{Check, Contact, Member, Other};

/// World coordinates of the centres, structure-of-arrays.
#[derive(Debug, Clone, Default)]
pub(crate) struct Centres {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// For centre i, the first later centre of a non-adjacent module.
    pub start: Vec<usize>,
    /// Extra pairs (i < j) the scheme allows.
    pub allowed: Vec<(usize, usize)>,
}

impl Centres {
    pub(crate) fn new(modules: &[usize], allowed_modules: &[(usize, usize)]) -> Centres {
        let n = modules.len();
        let start = (0..n).map(|i| (i + 1..n).find(|&j| modules[j] > modules[i] + 1).unwrap_or(n)).collect();
        let mut allowed = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (modules[i], modules[j]);
                if allowed_modules.iter().any(|&(x, y)| (x == a && y == b) || (x == b && y == a)) {
                    allowed.push((i, j));
                }
            }
        }
        Centres { x: vec![0.0; n], y: vec![0.0; n], z: vec![0.0; n], start, allowed }
    }

    /// How many checked pairs with centre `i` are closer than `sqrt(min2)`.
    #[inline]
    fn count_below(&self, i: usize, min2: f64) -> usize {
        let (px, py, pz) = (self.x[i], self.y[i], self.z[i]);
        let s = self.start[i];
        let n = self.x.len();
        // Equal-length slices: no bounds checks, so the loop vectorises.
        let (xs, ys, zs) = (&self.x[s..n], &self.y[s..n], &self.z[s..n]);
        let mut count = 0u64;
        for ((x, y), z) in xs.iter().zip(ys).zip(zs) {
            let (dx, dy, dz) = (x - px, y - py, z - pz);
            count += u64::from(dx * dx + dy * dy + dz * dz < min2);
        }
        count as usize
    }
}

impl CollisionModel {
    /// The paper's check alone at joint values `q` (rad / mm): every
    /// checked centre pair closer than the minimum centre distance.
    pub fn centre_check(&mut self, q: &[f64]) -> &[Contact] {
        self.fk(q);
        self.contacts.clear();
        self.centre_contacts();
        &self.contacts
    }

    /// Whether the centre check passes for the frames of the last FK
    /// (cheapest possible test; no contacts recorded).
    pub fn centres_clear(&mut self) -> bool {
        self.pose_centres();
        let min2 = self.min_centre_distance * self.min_centre_distance;
        let c = &self.centres;
        (0..c.x.len()).all(|i| c.count_below(i, min2) == 0 || self.only_allowed_below(i, min2))
    }

    fn only_allowed_below(&self, i: usize, min2: f64) -> bool {
        let c = &self.centres;
        (c.start[i]..c.x.len()).all(|j| self.centre_d2(i, j) >= min2 || c.allowed.contains(&(i, j)))
    }

    #[inline]
    fn centre_d2(&self, i: usize, j: usize) -> f64 {
        let c = &self.centres;
        let (dx, dy, dz) = (c.x[j] - c.x[i], c.y[j] - c.y[i], c.z[j] - c.z[i]);
        dx * dx + dy * dy + dz * dz
    }

    /// World positions of the centres for the current frames.
    pub(crate) fn pose_centres(&mut self) {
        for (k, (anchor, at)) in self.centre_local.iter().enumerate() {
            let p = self.joint[*anchor] * at;
            self.centres.x[k] = p.x;
            self.centres.y[k] = p.y;
            self.centres.z[k] = p.z;
        }
    }

    /// World position of centre `k` (after a check).
    pub fn centre_point(&self, k: usize) -> [f64; 3] {
        [self.centres.x[k], self.centres.y[k], self.centres.z[k]]
    }

    /// Appends the centre contacts for the current frames.
    pub(crate) fn centre_contacts(&mut self) {
        self.pose_centres();
        let min2 = self.min_centre_distance * self.min_centre_distance;
        for i in 0..self.centres.x.len() {
            if self.centres.count_below(i, min2) == 0 {
                continue;
            }
            for j in self.centres.start[i]..self.centres.x.len() {
                let d2 = self.centre_d2(i, j);
                if d2 < min2 && !self.centres.allowed.contains(&(i, j)) {
                    let c = self.centre_contact(i, j, d2.sqrt());
                    self.contacts.push(c);
                }
            }
        }
    }

    pub(crate) fn centre_contact(&self, i: usize, j: usize, distance: f64) -> Contact {
        let (ci, cj) = (&self.chain.centres[i], &self.chain.centres[j]);
        let member = |module: usize, item: usize| Member { module, type_id: self.chain.modules[module].type_id, item };
        Contact {
            kind: Check::Centre,
            a: member(ci.module, i),
            b: Other::Module(member(cj.module, j)),
            distance,
            points: [self.centre_point(i), self.centre_point(j)],
        }
    }

    /// Every checked centre pair with its distance (for listings).
    pub(crate) fn all_centre_distances(&self, out: &mut Vec<Contact>) {
        for i in 0..self.centres.x.len() {
            for j in self.centres.start[i]..self.centres.x.len() {
                if !self.centres.allowed.contains(&(i, j)) {
                    out.push(self.centre_contact(i, j, self.centre_d2(i, j).sqrt()));
                }
            }
        }
    }
}
