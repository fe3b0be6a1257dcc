//! The paper's check: the distances between the geometric centres of all
//! module pairs (parent and child excluded, as they always touch; and the
//! scheme's allowed pairs) against the minimum centre distance.
//!
//! Centres are kept in module order as three coordinate arrays, so that
//! the distances from one centre to every later non-adjacent one form a
//! contiguous loop. The check at a pose (most poses are clear) first
//! screens every pair at once in single precision, four centres to a
//! SIMD lane group, with the minimum widened far beyond the rounding
//! error; only a screen that finds something goes on to the exact pairs.

use nalgebra::Point3;

use super::model::CollisionModel;
use super::report::{Check, Contact, Member, Other};

/// Centres per screening block.
const LANES: usize = 4;

/// How far the screen widens the minimum, per mm of the largest
/// coordinate possible: a coordinate rounded to single precision is off
/// by at most 6e-8 of it, and the distance arithmetic adds a few more
/// units in the last place, so this is far more than rounding can do,
/// and a pair the exact check finds below the minimum always trips the
/// screen.
const SCREEN_SLACK: f64 = 1e-5;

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
    /// The screen: single-precision coordinates in blocks of four
    /// centres, and per centre i the blocks it is checked against, with
    /// +inf on the lanes not checked (see `Screen`).
    blocks: Vec<Block>,
    screen: Vec<Screen>,
    /// `screen[row_start[i]..row_start[i + 1]]` is centre i's row.
    row_start: Vec<usize>,
    /// A bound on every centre coordinate over all configurations within
    /// the joint limits (mm): bounds the rounding of the screen. The
    /// screen's slack is over ten times the rounding at this bound, so
    /// frames somewhat beyond it (a drive overshooting a limit) are still
    /// screened safely; the CLI refuses joints outside the limits.
    mag: f64,
    /// Centres carried by a joint: the ones a pose moves.
    moving: Vec<usize>,
}

/// One centre's pairs with one block.
#[derive(Debug, Clone, Copy)]
struct Screen {
    block: usize,
    /// Added to the squared distance: 0 where the pair is checked.
    mask: [f32; LANES],
}

/// Four centres in single precision.
#[derive(Debug, Clone, Copy)]
struct Block {
    x: [f32; LANES],
    y: [f32; LANES],
    z: [f32; LANES],
}

/// Sets centre `k`'s position for the screen.
#[inline]
fn screen_at(blocks: &mut [Block], k: usize, p: &Point3<f64>) {
    let (b, l) = (&mut blocks[k / LANES], k % LANES);
    (b.x[l], b.y[l], b.z[l]) = (p.x as f32, p.y as f32, p.z as f32);
}

impl Centres {
    /// `modules[k]`: centre k's module; `local[k]`: its carrying joint
    /// frame (0 the world) and position in it; `allowed_modules`: module
    /// pairs the scheme allows to meet; `min`: the minimum distance (pairs
    /// on one rigid part that are clear are not screened); `mag`: a bound
    /// on every centre coordinate (see the field).
    pub(crate) fn new(
        modules: &[usize],
        local: &[(usize, Point3<f64>)],
        allowed_modules: &[(usize, usize)],
        min: f64,
        mag: f64,
    ) -> Centres {
        let n = modules.len();
        let start: Vec<usize> =
            (0..n).map(|i| (i + 1..n).find(|&j| modules[j] > modules[i] + 1).unwrap_or(n)).collect();
        let mut allowed = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (modules[i], modules[j]);
                if allowed_modules.iter().any(|&(x, y)| (x == a && y == b) || (x == b && y == a)) {
                    allowed.push((i, j));
                }
            }
        }
        let blocks = n.div_ceil(LANES);
        let (mut screen, mut row_start) = (Vec::new(), vec![0]);
        for i in 0..n {
            for block in 0..blocks {
                let mut mask = [f32::INFINITY; LANES];
                for (l, m) in mask.iter_mut().enumerate() {
                    let j = block * LANES + l;
                    let rigid_clear = j < n && local[i].0 == local[j].0 && (local[j].1 - local[i].1).norm() >= min;
                    if j < n && j >= start[i] && !allowed.contains(&(i, j)) && !rigid_clear {
                        *m = 0.0;
                    }
                }
                if mask.contains(&0.0) {
                    screen.push(Screen { block, mask });
                }
            }
            row_start.push(screen.len());
        }
        let far = [f32::INFINITY; LANES];
        let mut c = Centres {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            start,
            allowed,
            blocks: vec![Block { x: far, y: far, z: far }; blocks],
            screen,
            row_start,
            moving: (0..n).filter(|&k| local[k].0 != 0).collect(),
            mag,
        };
        // Centres fixed to the world are screened where they are.
        for (k, (anchor, at)) in local.iter().enumerate() {
            if *anchor == 0 {
                screen_at(&mut c.blocks, k, at);
            }
        }
        c
    }

    /// The screen: whether some checked pair may be closer than
    /// `sqrt(min2)` (never false when one is).
    #[inline]
    fn may_be_below(&self, min2: f64) -> bool {
        let widened = min2.sqrt() + SCREEN_SLACK * self.mag;
        let lim = (widened * widened * (1.0 + SCREEN_SLACK)) as f32;
        let mut hits = [0u32; LANES];
        for i in 0..self.x.len() {
            let own = &self.blocks[i / LANES];
            let (px, py, pz) = (own.x[i % LANES], own.y[i % LANES], own.z[i % LANES]);
            for s in &self.screen[self.row_start[i]..self.row_start[i + 1]] {
                let b = &self.blocks[s.block];
                for (l, hit) in hits.iter_mut().enumerate() {
                    let (dx, dy, dz) = (b.x[l] - px, b.y[l] - py, b.z[l] - pz);
                    *hit += u32::from(dx * dx + dy * dy + dz * dz + s.mask[l] < lim);
                }
            }
        }
        hits.iter().any(|h| *h > 0)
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
        let min2 = self.min_centre_distance * self.min_centre_distance;
        if !self.screen(min2) {
            return true;
        }
        self.pose_centres();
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
        let c = &mut self.centres;
        for (k, (anchor, at)) in self.centre_local.iter().enumerate() {
            let p = self.joint[*anchor] * at;
            (c.x[k], c.y[k], c.z[k]) = (p.x, p.y, p.z);
        }
    }

    /// The screen at the current frames: whether some checked pair may
    /// be closer than `sqrt(min2)` (never false when one is).
    #[inline]
    fn screen(&mut self, min2: f64) -> bool {
        self.screen_centres();
        self.centres.may_be_below(min2)
    }

    /// The moving centres' positions for the screen, for the current
    /// frames (the exact positions are kept only if the screen finds
    /// something).
    #[inline]
    fn screen_centres(&mut self) {
        let c = &mut self.centres;
        for &k in &c.moving {
            let (anchor, at) = &self.centre_local[k];
            screen_at(&mut c.blocks, k, &(self.joint[*anchor] * at));
        }
    }

    /// World position of centre `k`, exact once `pose_centres` ran: for
    /// a contact just found, or in listings (a clean screen poses none).
    pub(crate) fn centre_point(&self, k: usize) -> [f64; 3] {
        [self.centres.x[k], self.centres.y[k], self.centres.z[k]]
    }

    /// Appends the centre contacts for the current frames.
    pub(crate) fn centre_contacts(&mut self) {
        let min2 = self.min_centre_distance * self.min_centre_distance;
        if !self.screen(min2) {
            return;
        }
        self.pose_centres();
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
    use crate::catalog::default_catalog;
    use crate::collision::CollisionModel;
    use crate::kinematics::testing::{example_schemes, random_q};
    use crate::kinematics::Frames;
    use rand::SeedableRng;

    #[test]
    fn the_screen_never_misses_a_pair_just_below_the_minimum() {
        // Far from the origin single precision is coarse; the widened
        // minimum still catches a pair a hair inside.
        for far in [0.0, 500.0, 5000.0, 50000.0] {
            for min in [1.0, 70.0, 300.0] {
                let a = Point3::new(far, far, -far);
                let b = Point3::new(far + min * (1.0 - 1e-9), far, -far);
                let c = Centres::new(&[0, 2], &[(0, a), (0, b)], &[], min, 2.0 * far + min);
                assert!(c.may_be_below(min * min), "far {far}, min {min}");
            }
        }
    }

    #[test]
    fn rigid_pairs_that_are_clear_are_not_screened() {
        let (a, b) = (Point3::new(0.0, 0.0, 0.0), Point3::new(100.0, 0.0, 0.0));
        let c = Centres::new(&[0, 2], &[(3, a), (3, b)], &[], 70.0, 100.0);
        assert!(c.screen.is_empty());
        let c = Centres::new(&[0, 2], &[(3, a), (3, b)], &[], 150.0, 100.0);
        assert_eq!(c.screen.len(), 1);
    }

    #[test]
    fn no_centre_ever_lies_beyond_the_screens_bound() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        for scheme in example_schemes() {
            let m = CollisionModel::build(&default_catalog(), &scheme).expect("compiles");
            let mut frames = Frames::new(&m.chain);
            for _ in 0..2000 {
                m.chain.fk_all(&random_q(&m.chain, &mut rng), &mut frames);
                for c in &m.chain.centres {
                    let far = (frames.part(c.module, c.part) * c.at).coords.amax();
                    assert!(far <= m.centres.mag, "{}: {far} beyond {}", scheme.name, m.centres.mag);
                }
            }
        }
    }
}
