//! Pairs that can never meet. Two points carried by joint frames `a <= b`
//! move relative to each other only through the joints between the
//! frames; when those are few (a module and its neighbour's neighbour),
//! their distance often has a floor over every configuration that is far
//! above the limit. Such pairs are proved apart once, at build time, and
//! left out of every check and sweep.
//!
//! The proof is branch and bound over the joints between: the distance at
//! the centre of a box of joint values, less how far the joints can move
//! the point within the box (its distance from each axis bounds its speed
//! per radian), bounds the distance over the whole box. Revolute joints
//! range over the full turn, so the proof does not rely on their limits;
//! prismatic joints over their travel widened by `SLIDE_OVERSHOOT` at each
//! end, so that a carriage measured somewhat past a limit (the hardware
//! run's monitor checks measured poses) is still covered.

use std::f64::consts::PI;

use nalgebra::Point3;

use crate::catalog::JointKind;
use crate::kinematics::Chain;

/// Most joints between two points a proof tries. With three, arm8 has a
/// tenth fewer pairs to check but the model takes 14 times as long to
/// build (6.3 million instructions instead of 0.44), as the boxes get many.
const MAX_JOINTS: usize = 2;

/// Boxes examined per pair before giving up (a pair whose floor is just
/// above the limit would need ever finer boxes).
const BUDGET: usize = 1000;

/// How far past each end of its travel (mm) a slide is taken to go.
const SLIDE_OVERSHOOT: f64 = 100.0;

/// A slide's travel, widened by the overshoot (mm).
fn travel(chain: &Chain, j: usize) -> (f64, f64) {
    (chain.joints[j].min - SLIDE_OVERSHOOT, chain.joints[j].max + SLIDE_OVERSHOOT)
}

/// Margin (mm) the floor must clear the limit by, far beyond the rounding
/// of the checks' own arithmetic.
const MARGIN: f64 = 1e-3;

/// A point in a joint frame: the frame (0 the world, k + 1 joint k after
/// its motion, as in the collision model) and the point's position in it.
pub(crate) type Anchored = (usize, Point3<f64>);

/// Whether the point `pa` in joint frame `a` and the point `pb` in joint
/// frame `b` stay at least `gap` apart (mm) in every configuration of the
/// joints between the frames. False when it can't be proved.
pub(crate) fn always_apart(chain: &Chain, (a, pa): Anchored, (b, pb): Anchored, gap: f64) -> bool {
    let ((a, pa), (b, pb)) = if a <= b { ((a, pa), (b, pb)) } else { ((b, pb), (a, pa)) };
    let need = gap + MARGIN;
    if a == b {
        return (pa - pb).norm() >= need;
    }
    if b - a > MAX_JOINTS {
        return false;
    }
    // The last joint before `pb` is taken exactly over its whole range;
    // the boxes span the joints before it.
    let inner = b - 1;
    let outer = inner - a;
    let floor = |q: &[f64]| {
        let p = chain.segs[inner].inverse_transform_point(&back(chain, a, q, pa));
        inner_floor(chain, inner, &p, &pb)
    };
    // Per outer joint: the farthest the point can be from its axis (its
    // speed per radian), 1 per mm for a slide. From the inside out, a
    // ball holds everywhere the joints after joint m can put the point,
    // in the frame of joint m's axis.
    let mut speed = [0.0; MAX_JOINTS - 1];
    let mut root = [(0.0, 0.0); MAX_JOINTS - 1];
    let (mut c, mut r) = (pb, 0.0);
    for m in (a..b).rev() {
        if m < inner {
            let k = m - a;
            (speed[k], root[k]) = match chain.kinds[m] {
                JointKind::Prismatic => (1.0, travel(chain, m)),
                JointKind::Revolute => (c.y.hypot(c.z) + r, (-PI, PI)),
            };
        }
        // Joint m turns the ball about its axis, or slides it along.
        (c, r) = match chain.kinds[m] {
            JointKind::Revolute => (Point3::new(c.x, 0.0, 0.0), r + c.y.hypot(c.z)),
            JointKind::Prismatic => {
                let (lo, hi) = travel(chain, m);
                (Point3::new(c.x + 0.5 * (lo + hi), c.y, c.z), r + 0.5 * (hi - lo))
            }
        };
        c = chain.segs[m] * c;
    }
    let mut stack = vec![root];
    let mut centre = [0.0; MAX_JOINTS - 1];
    let mut examined = 0;
    while let Some(bx) = stack.pop() {
        examined += 1;
        if examined > BUDGET {
            return false;
        }
        let mut moves = [0.0; MAX_JOINTS - 1];
        for k in 0..outer {
            let (lo, hi) = bx[k];
            centre[k] = 0.5 * (lo + hi);
            moves[k] = 0.5 * (hi - lo) * speed[k];
        }
        let d = floor(&centre[..outer]);
        if d < need {
            return false;
        }
        if d - moves.iter().sum::<f64>() >= need {
            continue;
        }
        // Halve the joint that moves the point most within the box.
        let k = (0..outer)
            .max_by(|&i, &j| moves[i].total_cmp(&moves[j]))
            .expect("an undecided box spans a joint: with none its floor is exact");
        let (lo, hi) = bx[k];
        let mid = 0.5 * (lo + hi);
        let (mut lower, mut upper) = (bx, bx);
        lower[k].1 = mid;
        upper[k].0 = mid;
        stack.push(upper);
        stack.push(lower);
    }
    true
}

/// The least distance between the point `p` and the point `pb` moved by
/// joint `j` over its whole range (a turn, or the travel of a slide),
/// both in the joint's frame before its motion.
fn inner_floor(chain: &Chain, j: usize, p: &Point3<f64>, pb: &Point3<f64>) -> f64 {
    // Plain square roots: libm's hypot guards against overflow that mm
    // never reach, at several times the cost.
    let len = |x: f64, y: f64| (x * x + y * y).sqrt();
    match chain.kinds[j] {
        // `pb` runs round a circle about x.
        JointKind::Revolute => len(p.x - pb.x, len(p.y, p.z) - len(pb.y, pb.z)),
        JointKind::Prismatic => {
            let along = p.x - pb.x;
            let (lo, hi) = travel(chain, j);
            let left = along - along.clamp(lo, hi);
            (p - pb - nalgebra::Vector3::x() * (along - left)).norm()
        }
    }
}

/// The point `p` of joint frame `a` in joint frame `a + q.len()`, at
/// values `q` of the joints between.
fn back(chain: &Chain, a: usize, q: &[f64], mut p: Point3<f64>) -> Point3<f64> {
    for (k, &v) in q.iter().enumerate() {
        let m = a + k;
        p = chain.segs[m].inverse_transform_point(&p);
        match chain.kinds[m] {
            JointKind::Revolute => {
                let (s, c) = v.sin_cos();
                p = Point3::new(p.x, c * p.y + s * p.z, c * p.z - s * p.y);
            }
            JointKind::Prismatic => p.x -= v,
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::collision::model::joint_frames;
    use crate::collision::Checker;
    use crate::kinematics::testing::example_schemes;
    use crate::kinematics::Iso;
    use rand::{Rng, SeedableRng};

    /// Every point pair the models check (centres, group sphere centres),
    /// with the frames that carry them and the least gap that counts.
    fn point_pairs(m: &Checker) -> Vec<(Anchored, Anchored, f64)> {
        let mut out = Vec::new();
        let c = &m.centres;
        for i in 0..c.len() {
            for j in c.start[i]..c.len() {
                out.push((m.centre_local[i], m.centre_local[j], m.min_centre_distance));
            }
        }
        for &(ga, gb) in &m.group_pairs {
            let (a, b) = (&m.groups[ga], &m.groups[gb]);
            out.push(((a.anchor, a.c), (b.anchor, b.c), a.bound.1 + b.bound.1 + m.clearance));
        }
        out
    }

    /// Joint values over the whole turn of every revolute joint and the
    /// widened travel of every slide.
    fn any_q(m: &Checker, rng: &mut impl Rng) -> Vec<f64> {
        (0..m.chain.dof())
            .map(|j| match m.chain.kinds[j] {
                JointKind::Revolute => rng.gen_range(-PI..PI),
                JointKind::Prismatic => {
                    let (lo, hi) = travel(&m.chain, j);
                    rng.gen_range(lo..=hi)
                }
            })
            .collect()
    }

    #[test]
    fn proofs_hold_and_pairs_that_can_meet_are_never_proved() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
        let mut proved = [0; MAX_JOINTS + 1];
        for scheme in example_schemes() {
            let m = Checker::build(&default_catalog(), &scheme).expect("compiles");
            let pairs = point_pairs(&m);
            let mut least = vec![f64::INFINITY; pairs.len()];
            let mut frames = vec![Iso::identity(); m.chain.dof() + 1];
            for _ in 0..4000 {
                joint_frames(&m.chain, &any_q(&m, &mut rng), &mut frames);
                for (k, ((a, pa), (b, pb), _)) in pairs.iter().enumerate() {
                    least[k] = least[k].min((frames[*a] * pa - frames[*b] * pb).norm());
                }
            }
            for (k, &(pa, pb, gap)) in pairs.iter().enumerate() {
                let between = pa.0.abs_diff(pb.0);
                if always_apart(&m.chain, pa, pb, gap) {
                    proved[between] += 1;
                    assert!(
                        least[k] >= gap,
                        "{}: pair {k} proved apart at {gap} but reaches {}",
                        scheme.name,
                        least[k]
                    );
                }
                // Some configuration comes this close, so a proof is wrong.
                assert!(
                    !always_apart(&m.chain, pa, pb, least[k]),
                    "{}: pair {k} proved apart at {}",
                    scheme.name,
                    least[k]
                );
            }
        }
        // Pairs across one and two joints get proofs.
        assert!(proved[1..].iter().all(|&n| n > 10), "proved per joints between: {proved:?}");
    }

    #[test]
    fn one_joint_between_is_decided_exactly() {
        // With one joint between, the floor is exact: a gap just below the
        // sampled least distance is proved, one just above is not.
        let mut checked = 0;
        for scheme in example_schemes() {
            let m = Checker::build(&default_catalog(), &scheme).expect("compiles");
            for (pa, pb, _) in point_pairs(&m) {
                let (a, b) = if pa.0 <= pb.0 { (pa, pb) } else { (pb, pa) };
                if b.0 != a.0 + 1 {
                    continue;
                }
                let j = a.0;
                let (lo, hi) = match m.chain.kinds[j] {
                    JointKind::Revolute => (-PI, PI),
                    JointKind::Prismatic => travel(&m.chain, j),
                };
                // In joint j's frame only b moves: frame j+1 = frame j ·
                // segs[j] · J(q_j), so one transform per sample.
                let (seg, kind) = (m.chain.segs[j], m.chain.kinds[j]);
                let least = (0..=20_000)
                    .map(|s| {
                        let v = lo + (hi - lo) * f64::from(s) / 20_000.0;
                        let p = b.1;
                        let moved = match kind {
                            JointKind::Revolute => {
                                let (s, c) = v.sin_cos();
                                Point3::new(p.x, c * p.y - s * p.z, s * p.y + c * p.z)
                            }
                            JointKind::Prismatic => Point3::new(p.x + v, p.y, p.z),
                        };
                        (a.1 - seg * moved).norm()
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(always_apart(&m.chain, a, b, least - 0.1), "{}: joint {j}", scheme.name);
                assert!(!always_apart(&m.chain, a, b, least + 0.1), "{}: joint {j}", scheme.name);
                checked += 1;
            }
        }
        assert!(checked > 20, "{checked} pairs across one joint");
    }

    #[test]
    fn rigid_pairs_are_apart_when_clear() {
        let m = Checker::build(&default_catalog(), &example_schemes()[0]).expect("compiles");
        let (a, b) = (Point3::new(0.0, 0.0, 0.0), Point3::new(100.0, 0.0, 0.0));
        assert!(always_apart(&m.chain, (2, a), (2, b), 99.0));
        assert!(!always_apart(&m.chain, (2, a), (2, b), 100.0));
    }
}
