//! The paper's check: the distances between the geometric centres of all
//! module pairs (parent and child excluded, as they always touch; and the
//! scheme's allowed pairs) against the minimum centre distance.
//!
//! Centres are kept in module order (the screen's blocks by coordinate),
//! so that the distances from one centre to every later non-adjacent one
//! form a contiguous loop. The check at a pose (most poses are clear) first
//! screens every pair at once in single precision, four centres to a
//! SIMD lane group and two groups to a tile, with the minimum widened far
//! beyond the rounding error; only the pairs the screen flags are posed
//! and measured exactly (a flagged pose has a pair or two, of some 150).
//! Pairs proved never to come below the minimum (see `apart`) are not
//! screened at all.

use nalgebra::Point3;

use crate::kinematics::Iso;
use wide::{f32x4, CmpLt};

use super::model::{Checker, Geometry};
use super::report::{Check, Contact, Member, Other};

/// Centres per screening block.
const LANES: usize = 4;

/// How far the screen widens the minimum, per mm of the rounding scale
/// (see `Centres::new`): a centre posed in single precision is off by
/// less than 1.5e-6 of the scale in distance (a few roundings of each
/// term), and the squared distance adds a few units in the last place,
/// so this is several times what rounding can do, and a pair the exact
/// check finds below the minimum always trips the screen.
const SCREEN_SLACK: f64 = 1e-5;

/// Which centre pairs the paper's check counts and how the screen tiles
/// them: fixed per scheme, part of the shared geometry.
#[derive(Debug, Clone, Default)]
pub(crate) struct Centres {
    /// For centre i, the first later centre of a non-adjacent module.
    pub start: Vec<usize>,
    /// Extra pairs (i < j) the scheme allows.
    pub allowed: Vec<(usize, usize)>,
    /// The pairs (i < j) that may come below the minimum: checked, and
    /// not proved apart.
    pub pairs: Vec<(usize, usize)>,
    /// The screen: the block pairs with pairs to screen (see `Tile`), and
    /// the blocks before any pose (centres fixed to the world in place).
    tiles: Vec<Tile>,
    blocks: Vec<Block>,
    /// The centres a pose moves, by carrying joint frame.
    carriers: Vec<Carrier>,
    carried: Vec<Carried>,
}

/// A checker's posed centres: world points (exact, for sweeps and
/// listings; a sweep reads two points per pair, one bounds check each),
/// single-precision blocks of four for the screen, and the pairs the
/// screen flagged.
#[derive(Debug, Clone, Default)]
pub(crate) struct PosedCentres {
    pub at: Vec<Point3<f64>>,
    blocks: Vec<Block>,
    /// Per block its four turns (see `Tile`), made once per pose.
    turned: Vec<[Block; LANES]>,
    flagged: Vec<(usize, usize)>,
}

/// Two blocks `a <= b` screened against each other: the 16 pairs are
/// four turns of b's lanes against a's, lane l of turn r pairing centre
/// `4a + l` with `4b + (l + r) % 4`. `limits[r]`: the squared limits of
/// turn r's lanes, 0 where the pair is not checked (a turn without a
/// checked lane is screened all the same: no lane passes a limit of 0).
#[derive(Debug, Clone, Copy)]
struct Tile {
    a: usize,
    b: usize,
    limits: [f32x4; LANES],
}

/// Four centres in single precision, aligned for SIMD loads.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct Block {
    x: [f32; LANES],
    y: [f32; LANES],
    z: [f32; LANES],
}

/// The centres carried by one joint frame: `carried[centres]`.
#[derive(Debug, Clone)]
struct Carrier {
    frame: usize,
    centres: std::ops::Range<usize>,
}

/// A centre a pose moves, and its position in its frame, each coordinate
/// on every lane.
#[derive(Debug, Clone, Copy)]
struct Carried {
    centre: usize,
    at: [f32x4; 3],
}

/// Sets centre `k`'s position for the screen.
#[inline]
fn screen_at(blocks: &mut [Block], k: usize, p: f32x4) {
    let p = p.to_array();
    let (b, l) = (&mut blocks[k / LANES], k % LANES);
    (b.x[l], b.y[l], b.z[l]) = (p[0], p[1], p[2]);
}

/// The centres lane `l` of turn `r` of tile (a, b) pairs.
fn tile_pair(a: usize, b: usize, r: usize, l: usize) -> (usize, usize) {
    (a * LANES + l, b * LANES + (l + r) % LANES)
}

/// Whether lane `l` of turn `r` is where a tile screens its pair: within
/// one block, turn 0 pairs each centre with itself, and turns 3 and the
/// second half of turn 2 repeat pairs of turns 1 and 2.
fn first_in_tile(diagonal: bool, r: usize, l: usize) -> bool {
    !diagonal || r == 1 || (r == 2 && l < 2)
}

/// Lanes moved down by `r`, the first ones to the end.
#[inline]
fn turn(v: [f32; LANES], r: usize) -> [f32; LANES] {
    [v[r % LANES], v[(r + 1) % LANES], v[(r + 2) % LANES], v[(r + 3) % LANES]]
}

impl Centres {
    /// `modules[k]`: centre k's module; `local[k]`: its carrying joint
    /// frame (0 the world) and position in it; `allowed_modules`: module
    /// pairs the scheme allows to meet; `apart(i, j)`: whether centres i
    /// and j are proved never to come below the minimum `min` (they are
    /// not screened); `mag`: a bound on every centre coordinate over all
    /// configurations within the joint limits.
    pub(crate) fn new(
        modules: &[usize],
        local: &[(usize, Point3<f64>)],
        allowed_modules: &[(usize, usize)],
        apart: &dyn Fn(usize, usize) -> bool,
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
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (start[i]..n).map(move |j| (i, j)))
            .filter(|p| !allowed.contains(p) && !apart(p.0, p.1))
            .collect();
        let (mut carriers, mut carried) = (Vec::<Carrier>::new(), Vec::new());
        for (k, &(frame, at)) in local.iter().enumerate().filter(|(_, l)| l.0 != 0) {
            match carriers.last_mut() {
                Some(c) if c.frame == frame => c.centres.end += 1,
                _ => carriers.push(Carrier { frame, centres: carried.len()..carried.len() + 1 }),
            }
            let splat = |v: f64| f32x4::splat(v as f32);
            carried.push(Carried { centre: k, at: [splat(at.x), splat(at.y), splat(at.z)] });
        }
        let reach = local.iter().filter(|l| l.0 != 0).map(|l| l.1.coords.abs().sum()).fold(0.0, f64::max);
        // What rounding is relative to (mm): the bound on every centre
        // coordinate, plus twice the largest 1-norm of a carried centre in
        // its frame, bounds the terms of a single-precision pose (the
        // rotated point, and the frame's origin, which is no farther out
        // than a centre it carries plus that centre's norm). Frames
        // somewhat beyond the joint limits (a drive overshooting one) are
        // still screened safely, as the slack is several times the
        // rounding, and the pairs left out stay apart (see `apart`: any
        // turn, slides to 100 mm past their travel); the CLI refuses
        // joints outside the limits.
        let scale = mag + 2.0 * reach;
        let widened = min + SCREEN_SLACK * scale;
        let limit = (widened * widened * (1.0 + SCREEN_SLACK)) as f32;
        let mut screened = vec![false; n * n];
        for &(i, j) in &pairs {
            (screened[i * n + j], screened[j * n + i]) = (true, true);
        }
        let nb = n.div_ceil(LANES);
        let mut tiles = Vec::new();
        for a in 0..nb {
            for b in a..nb {
                let mut limits = [[0.0; LANES]; LANES];
                for (r, lanes) in limits.iter_mut().enumerate() {
                    for (l, lim) in lanes.iter_mut().enumerate() {
                        let (i, j) = tile_pair(a, b, r, l);
                        if i < n && j < n && screened[i * n + j] && first_in_tile(a == b, r, l) {
                            *lim = limit;
                        }
                    }
                }
                if limits.iter().flatten().any(|&v| v > 0.0) {
                    tiles.push(Tile { a, b, limits: limits.map(f32x4::new) });
                }
            }
        }
        let far = [f32::INFINITY; LANES];
        let mut blocks = vec![Block { x: far, y: far, z: far }; nb];
        // Centres fixed to the world are screened where they are.
        for (k, (f, at)) in local.iter().enumerate() {
            if *f == 0 {
                screen_at(&mut blocks, k, [at.x as f32, at.y as f32, at.z as f32, 0.0].into());
            }
        }
        Centres { start, allowed, pairs, blocks, tiles, carriers, carried }
    }

    /// Number of centres.
    pub(crate) fn len(&self) -> usize {
        self.start.len()
    }

    /// Buffers to pose these centres into.
    pub(crate) fn posed(&self) -> PosedCentres {
        let n = self.len();
        PosedCentres {
            at: vec![Point3::origin(); n],
            blocks: self.blocks.clone(),
            turned: self.blocks.iter().map(|b| [*b; LANES]).collect(),
            flagged: Vec::with_capacity(self.pairs.len()),
        }
    }

    /// Poses the carried centres for the screen into `blocks`, for joint
    /// frames `joint`.
    #[inline]
    fn screen_centres(&self, joint: &[Iso], blocks: &mut [Block]) {
        for g in &self.carriers {
            // Columns of the rotation (stored column after column), then
            // the translation; the fourth lane is whatever comes next, as
            // that converts without shuffles, and is never read.
            let (r, t) = (joint[g.frame].rotation.matrix().as_slice(), joint[g.frame].translation.vector.as_slice());
            let lanes = |a: f64, b: f64, c: f64, d: f64| f32x4::new([a as f32, b as f32, c as f32, d as f32]);
            let c0 = lanes(r[0], r[1], r[2], r[3]);
            let c1 = lanes(r[3], r[4], r[5], r[6]);
            let c2 = lanes(r[6], r[7], r[8], t[0]);
            let c3 = lanes(t[0], t[1], t[2], t[2]);
            for c in &self.carried[g.centres.clone()] {
                let p = c0 * c.at[0] + c1 * c.at[1] + c2 * c.at[2] + c3;
                screen_at(blocks, c.centre, p);
            }
        }
    }

    /// The screen at the posed centres: every checked pair (i < j) that
    /// may be closer than the minimum, into `flagged` in tile order (never
    /// missing one that is). `turned` is scratch, one entry per block.
    #[inline]
    fn screen(&self, blocks: &[Block], turned: &mut [[Block; LANES]], flagged: &mut Vec<(usize, usize)>) {
        flagged.clear();
        // Each block's turns once, not once per tile.
        for (b, t) in blocks.iter().zip(turned.iter_mut()) {
            for (r, t) in t.iter_mut().enumerate() {
                *t = Block { x: turn(b.x, r), y: turn(b.y, r), z: turn(b.z, r) };
            }
        }
        for t in &self.tiles {
            let (a, turns) = (&blocks[t.a], &turned[t.b]);
            let (ax, ay, az) = (f32x4::new(a.x), f32x4::new(a.y), f32x4::new(a.z));
            let near = |r: usize| {
                let b = &turns[r];
                let (dx, dy, dz) = (f32x4::new(b.x) - ax, f32x4::new(b.y) - ay, f32x4::new(b.z) - az);
                (dx * dx + dy * dy + dz * dz).cmp_lt(t.limits[r])
            };
            // All four turns, unrolled: a loop over only the turns with a
            // checked lane cost more in its bookkeeping than it skipped.
            let any = near(0) | near(1) | near(2) | near(3);
            // Almost always no lane: one branch per tile the predictor
            // learns, and the lanes found again only when there is one.
            if any.move_mask() != 0 {
                for r in 0..LANES {
                    let mut lanes = near(r).move_mask();
                    while lanes != 0 {
                        let (i, j) = tile_pair(t.a, t.b, r, lanes.trailing_zeros() as usize);
                        flagged.push((i.min(j), i.max(j)));
                        lanes &= lanes - 1;
                    }
                }
            }
        }
    }
}

impl Checker {
    /// The paper's check alone at joint values `q` (rad / mm): every
    /// checked centre pair closer than the minimum centre distance.
    pub fn centre_check(&mut self, q: &[f64]) -> &[Contact] {
        self.fk(q);
        self.contacts.clear();
        self.centre_contacts();
        &self.contacts
    }

    /// [`Checker::centre_check`] at joint frames already computed (see
    /// [`Checker::frames`]): the check without FK.
    pub fn centre_check_at(&mut self, frames: &[Iso]) -> &[Contact] {
        assert_eq!(frames.len(), self.joint.len(), "one frame per joint and the world");
        self.contacts.clear();
        self.geo.centre_contacts(frames, &mut self.centre_at, Some(&mut self.contacts));
        &self.contacts
    }

    /// Whether the centre check passes for the frames of the last FK
    /// (cheapest possible test; no contacts recorded).
    pub fn centres_clear(&mut self) -> bool {
        !self.geo.centre_contacts(&self.joint, &mut self.centre_at, None)
    }

    /// World positions of the centres for the current frames.
    pub(crate) fn pose_centres(&mut self) {
        let c = &mut self.centre_at.at;
        for (k, (anchor, at)) in self.geo.centre_local.iter().enumerate() {
            c[k] = self.joint[*anchor] * at;
        }
    }

    /// Appends the centre contacts for the current frames.
    pub(crate) fn centre_contacts(&mut self) {
        self.geo.centre_contacts(&self.joint, &mut self.centre_at, Some(&mut self.contacts));
    }

    /// Every checked centre pair with its distance (for listings), once
    /// `pose_centres` ran.
    pub(crate) fn all_centre_distances(&self, out: &mut Vec<Contact>) {
        let (c, at) = (&self.centres, &self.centre_at);
        let point = |k: usize| at.at[k].into();
        for i in 0..c.len() {
            for j in c.start[i]..c.len() {
                if !c.allowed.contains(&(i, j)) {
                    let (pi, pj) = (point(i), point(j));
                    out.push(self.centre_contact(i, j, [pi, pj], distance2(pi, pj).sqrt()));
                }
            }
        }
    }
}

impl Geometry {
    /// The centre pairs closer than the minimum at joint frames `joint`:
    /// screened, then only the flagged pairs posed and measured exactly.
    /// Appends them to `out` in pair order (i, then j) when given, else
    /// stops at the first; returns whether there is one.
    fn centre_contacts(&self, joint: &[Iso], at: &mut PosedCentres, mut out: Option<&mut Vec<Contact>>) -> bool {
        let c = &self.centres;
        c.screen_centres(joint, &mut at.blocks);
        c.screen(&at.blocks, &mut at.turned, &mut at.flagged);
        if at.flagged.is_empty() {
            return false;
        }
        at.flagged.sort_unstable();
        let min2 = self.min_centre_distance * self.min_centre_distance;
        let point = |k: usize| {
            let (anchor, local) = &self.centre_local[k];
            let p = joint[*anchor] * local;
            [p.x, p.y, p.z]
        };
        let mut found = false;
        for &(i, j) in &at.flagged {
            let (pi, pj) = (point(i), point(j));
            let d2 = distance2(pi, pj);
            if d2 < min2 {
                found = true;
                match out.as_deref_mut() {
                    Some(out) => out.push(self.centre_contact(i, j, [pi, pj], d2.sqrt())),
                    None => return true,
                }
            }
        }
        found
    }

    /// The contact of centres `i` and `j` at world points `points`.
    fn centre_contact(&self, i: usize, j: usize, points: [[f64; 3]; 2], distance: f64) -> Contact {
        let (ci, cj) = (&self.chain.centres[i], &self.chain.centres[j]);
        let member = |module: usize, item: usize| Member { module, type_id: self.chain.modules[module].type_id, item };
        Contact {
            kind: Check::Centre,
            a: member(ci.module, i),
            b: Other::Module(member(cj.module, j)),
            distance,
            points,
        }
    }
}

/// Squared distance of two points.
#[inline]
fn distance2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (dx, dy, dz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    dx * dx + dy * dy + dz * dz
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::collision::Checker;
    use crate::kinematics::testing::{example_schemes, random_q};
    use crate::kinematics::{Frames, Iso};
    use rand::SeedableRng;

    /// Two centres carried by turned frames far from the origin, `gap`
    /// apart, screened against `min`.
    fn screened(far: f64, min: f64, gap: f64) -> bool {
        use nalgebra::{Rotation3, Translation3, Vector3};
        let turn = |r: f64, p: f64, y: f64| Rotation3::from_euler_angles(r, p, y);
        let f1 = Iso::from_parts(Translation3::new(far, far, -far), turn(0.3, 0.5, 0.7));
        let f2 = f1 * Iso::from_parts(Translation3::new(120.0, -40.0, 75.0), turn(-1.1, 0.2, 2.9));
        let a = Point3::new(100.0, -50.0, 30.0);
        let b = f1 * a + Vector3::new(0.36, -0.48, 0.8) * gap;
        let local = [(1, a), (2, f2.inverse() * b)];
        let c = Centres::new(&[0, 2], &local, &[], &|_, _| false, min, far + 500.0);
        let mut at = c.posed();
        c.screen_centres(&[Iso::identity(), f1, f2], &mut at.blocks);
        c.screen(&at.blocks, &mut at.turned, &mut at.flagged);
        !at.flagged.is_empty()
    }

    #[test]
    fn the_screen_never_misses_a_pair_just_below_the_minimum() {
        // Far from the origin single precision is coarse; the widened
        // minimum still catches a pair a hair inside, and passes one
        // well clear.
        for far in [0.0, 500.0, 5000.0, 50000.0] {
            for min in [1.0, 70.0, 300.0] {
                assert!(screened(far, min, min * (1.0 - 1e-9)), "far {far}, min {min}");
                assert!(!screened(far, min, 2.0 * min + 1.0), "far {far}, min {min}");
            }
        }
    }

    #[test]
    fn the_tiles_screen_every_pair_once_and_nothing_else() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
        let mut total = 0;
        for n in [2, 3, 4, 5, 8, 11, 19] {
            let local: Vec<_> = (0..n).map(|k| (k % 3, Point3::new(k as f64, 0.0, 0.0))).collect();
            let modules: Vec<usize> = (0..n).map(|k| 2 * k).collect();
            let keep: Vec<bool> = (0..n * n).map(|_| rand::Rng::gen_bool(&mut rng, 0.6)).collect();
            let c = Centres::new(&modules, &local, &[], &|i, j| !keep[i * n + j], 70.0, 1000.0);
            let mut seen = Vec::new();
            for t in &c.tiles {
                for r in 0..LANES {
                    for (l, lim) in t.limits[r].to_array().iter().enumerate() {
                        if *lim > 0.0 {
                            let (i, j) = tile_pair(t.a, t.b, r, l);
                            seen.push((i.min(j), i.max(j)));
                        }
                    }
                }
            }
            seen.sort();
            assert_eq!(seen, c.pairs, "{n} centres");
            total += seen.len();
        }
        assert!(total > 100, "{total} pairs");
    }

    #[test]
    fn pairs_proved_apart_are_not_screened() {
        let (a, b) = (Point3::new(0.0, 0.0, 0.0), Point3::new(10.0, 0.0, 0.0));
        let local = [(0, a), (0, b)];
        let c = Centres::new(&[0, 2], &local, &[], &|_, _| true, 70.0, 100.0);
        let mut at = c.posed();
        assert!(c.tiles.is_empty() && c.pairs.is_empty());
        c.screen(&c.blocks, &mut at.turned, &mut at.flagged);
        assert!(at.flagged.is_empty());
        let c = Centres::new(&[0, 2], &local, &[], &|_, _| false, 70.0, 100.0);
        let mut at = c.posed();
        assert_eq!((c.tiles.len(), c.pairs.as_slice()), (1, &[(0, 1)][..]));
        c.screen(&c.blocks, &mut at.turned, &mut at.flagged);
        assert_eq!(at.flagged, [(0, 1)]);
    }

    #[test]
    fn no_centre_ever_lies_beyond_the_screens_bound() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        for scheme in example_schemes() {
            let m = Checker::build(&default_catalog(), &scheme).expect("compiles");
            let mut frames = Frames::new(&m.chain);
            for _ in 0..2000 {
                m.chain.fk_all(&random_q(&m.chain, &mut rng), &mut frames);
                for c in &m.chain.centres {
                    let far = (frames.part(c.module, c.part) * c.at).coords.amax();
                    let mag = m.reach.centre_bound;
                    assert!(far <= mag, "{}: {far} beyond {mag}", scheme.name);
                }
            }
        }
    }
}
