//! The paper's check: the distances between the geometric centres of all
//! module pairs (parent and child excluded, as they always touch; and the
//! scheme's allowed pairs) against the minimum centre distance.
//!
//! Centres are kept in module order as three coordinate arrays, so that
//! the distances from one centre to every later non-adjacent one form a
//! contiguous, branch-free (vectorisable) loop; the rare pair below the
//! minimum is then looked at one by one. The screening loop runs on f32
//! copies (twice the lanes per instruction) with a slightly enlarged
//! threshold, so it can only over-report; every hit is confirmed in f64.

use super::model::CollisionModel;
use super::report::{Check, Contact, Member, Other};

/// World coordinates of the centres, structure-of-arrays.
#[derive(Debug, Clone, Default)]
pub(crate) struct Centres {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// f32 copies for the screening loop.
    pub xf: Vec<f32>,
    pub yf: Vec<f32>,
    pub zf: Vec<f32>,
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
        Centres {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            xf: vec![0.0; n],
            yf: vec![0.0; n],
            zf: vec![0.0; n],
            start,
            allowed,
        }
    }

    /// How many checked pairs with centre `i` may be closer than
    /// `sqrt(min2)`: an f32 screen that never misses a pair (its threshold
    /// is enlarged well past f32 round-off), confirmed by the caller in f64.
    #[inline]
    fn count_below(&self, i: usize, min2: f64) -> usize {
        let (px, py, pz) = (self.xf[i], self.yf[i], self.zf[i]);
        let s = self.start[i];
        let n = self.xf.len();
        // 1e-4 relative on the squared distance: far above f32 round-off
        // for arm-sized coordinates, far below any meaningful clearance.
        let limit = (min2 * (1.0 + 1e-4) + 1e-3) as f32;
        // Equal-length slices: no bounds checks, so the loop vectorises.
        let (xs, ys, zs) = (&self.xf[s..n], &self.yf[s..n], &self.zf[s..n]);
        let mut count = 0u32;
        for ((x, y), z) in xs.iter().zip(ys).zip(zs) {
            let (dx, dy, dz) = (x - px, y - py, z - pz);
            count += u32::from(dx * dx + dy * dy + dz * dz < limit);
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
            self.centres.xf[k] = p.x as f32;
            self.centres.yf[k] = p.y as f32;
            self.centres.zf[k] = p.z as f32;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The f32 screen never misses a pair the exact f64 test would report,
    /// even for distances a hair below the minimum at arm-sized coordinates.
    #[test]
    fn screen_is_conservative() {
        // Modules 0, 2, 4, ...: no two adjacent, so every pair is checked.
        let modules: Vec<usize> = (0..12).map(|k| 2 * k).collect();
        let mut c = Centres::new(&modules, &[]);
        let min: f64 = 70.0;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut hits = 0;
        for _ in 0..2000 {
            for m in 0..6 {
                // Far from the origin, each pair placed right at the threshold.
                let base = [900.0 + 300.0 * rnd(), -700.0 + 300.0 * rnd(), 800.0 + 300.0 * rnd()];
                let d = min * (1.0 - 1e-7 + 2e-7 * rnd());
                let dir = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5];
                let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt().max(1e-9);
                for (k, off) in [(2 * m, 0.0), (2 * m + 1, d)] {
                    c.x[k] = base[0] + off * dir[0] / n;
                    c.y[k] = base[1] + off * dir[1] / n;
                    c.z[k] = base[2] + off * dir[2] / n;
                    c.xf[k] = c.x[k] as f32;
                    c.yf[k] = c.y[k] as f32;
                    c.zf[k] = c.z[k] as f32;
                }
            }
            for i in 0..12 {
                let exact = (c.start[i]..12)
                    .filter(|&j| {
                        let (dx, dy, dz) = (c.x[j] - c.x[i], c.y[j] - c.y[i], c.z[j] - c.z[i]);
                        dx * dx + dy * dy + dz * dz < min * min
                    })
                    .count();
                assert!(c.count_below(i, min * min) >= exact);
                hits += exact;
            }
        }
        // About half the placed pairs are just below the minimum.
        assert!(hits > 2000, "{hits}");
    }
}
