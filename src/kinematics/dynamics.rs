//! Inverse dynamics: the recursive Newton-Euler algorithm over the compiled
//! chain. Every body rigidly attached between two joints is folded at
//! chain build into one link inertia in the joint's frame (SI), so the hot
//! loop only composes 3x3 rotations and allocates nothing. Gravity is
//! [`GRAVITY`] m/s² along world -z.
//!
//! Joint values, speeds and accelerations come in internal units (rad or
//! mm, per s, per s²); the result is N·m (revolute) or N (prismatic).

use nalgebra::{Matrix3, Vector3};

use crate::catalog::{JointKind, ModuleType, Part};
use crate::scheme::Payload;

use super::chain::{Chain, ModuleLink};
use super::pose::Iso;

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.80665;

/// The mass properties of everything a joint moves before the next joint,
/// in the joint's frame (SI: kg, m, kg·m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkMass {
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass (kg·m²).
    pub inertia: Matrix3<f64>,
}

/// A 3-vector and a 3x3 matrix by columns: the hot loop's plain arrays.
type V3 = [f64; 3];
type M3 = [V3; 3];

/// A constant transform in SI: rotation (by columns) and translation (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SegSi {
    rot: M3,
    pos: V3,
}

impl SegSi {
    fn from_iso(t: &Iso) -> SegSi {
        let p = t.translation.vector * 1e-3;
        SegSi { rot: cols(t.rotation.matrix()), pos: [p.x, p.y, p.z] }
    }
}

/// A link's mass properties as the hot loop reads them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Body {
    mass: f64,
    com: V3,
    inertia: M3,
}

impl Body {
    fn of(l: &LinkMass) -> Body {
        Body { mass: l.mass, com: [l.com.x, l.com.y, l.com.z], inertia: cols(&l.inertia) }
    }
}

fn cols(m: &Matrix3<f64>) -> M3 {
    std::array::from_fn(|k| [m[(0, k)], m[(1, k)], m[(2, k)]])
}

// The vector algebra in nalgebra's operation order, so that the torques
// keep the bits they had when the loop used nalgebra's types.

#[inline(always)]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `m v`: (c0 v0 + c1 v1) + c2 v2, as nalgebra's gemv sums the columns.
#[inline(always)]
fn mul(m: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

/// `mᵀ v`: each column's dot product with v.
#[inline(always)]
fn mul_t(m: &M3, v: V3) -> V3 {
    std::array::from_fn(|k| m[k][0] * v[0] + m[k][1] * v[1] + m[k][2] * v[2])
}

/// What [`Chain::build`] folds for the dynamics.
#[derive(Debug, Clone, Default)]
pub(crate) struct MassModel {
    /// One per joint, in the joint frame after its motion.
    pub links: Vec<LinkMass>,
    /// The same, for the hot loop.
    bodies: Vec<Body>,
    /// Tool FK's constant segments in SI (`segs` of the chain).
    pub segs: Vec<SegSi>,
    /// The scheme's payload, if any.
    pub payload: Option<Payload>,
}

/// Accumulates bodies about a frame's origin.
#[derive(Clone, Copy)]
struct Acc {
    mass: f64,
    moment: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl Acc {
    const ZERO: Acc = Acc {
        mass: 0.0,
        moment: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// A body of `mass` at `com` (m) with `inertia` about it (kg·m²),
    /// both already in the accumulator's frame.
    fn add(&mut self, mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) {
        self.mass += mass;
        self.moment += com * mass;
        self.inertia += inertia + shift(mass, &com);
    }

    fn finish(&self) -> LinkMass {
        if self.mass <= 0.0 {
            return LinkMass { mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros() };
        }
        let com = self.moment / self.mass;
        LinkMass { mass: self.mass, com, inertia: self.inertia - shift(self.mass, &com) }
    }
}

/// The mass properties (SI) of catalogue bodies placed by `frame` (mm, in
/// the frame the result is given in): the one way links and exports
/// combine bodies.
pub fn combine<'b>(bodies: impl IntoIterator<Item = (&'b crate::catalog::BodyMass, Iso)>) -> LinkMass {
    let mut acc = Acc::ZERO;
    for (b, frame) in bodies {
        add_body(&mut acc, &frame, b);
    }
    acc.finish()
}

/// Parallel-axis term: a point mass `m` at `c` about the origin.
fn shift(m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m
}

/// Folds the bodies of every module into per-joint links (the base and
/// the parts before the first joint stand still and carry nothing).
pub(crate) fn fold(modules: &[ModuleLink], types: &[&ModuleType], segs: &[Iso], payload: Option<Payload>) -> MassModel {
    let dof = segs.len().saturating_sub(1);
    let mut accs = vec![Acc::ZERO; dof];
    // The link the current part rides on (`None`: still the ground) and
    // the part's frame relative to that link's joint frame (mm).
    let mut current: Option<usize> = None;
    let mut rel = Iso::identity();
    for (link, ty) in modules.iter().zip(types).skip(1) {
        let fixed = rel * link.mount;
        let bodies = ty.body_masses();
        if let Some(j) = current {
            bodies.iter().filter(|b| b.part == Part::Fixed).for_each(|b| add_body(&mut accs[j], &fixed, b));
        }
        let moving = match link.joint {
            Some(j) => {
                current = Some(j);
                link.axis_inv
            }
            None => fixed,
        };
        if let Some(j) = current {
            bodies.iter().filter(|b| b.part == Part::Moving).for_each(|b| add_body(&mut accs[j], &moving, b));
        }
        rel = moving;
    }
    let links: Vec<LinkMass> = accs.iter().map(Acc::finish).collect();
    MassModel {
        bodies: links.iter().map(Body::of).collect(),
        links,
        segs: segs.iter().map(SegSi::from_iso).collect(),
        payload,
    }
}

fn add_body(acc: &mut Acc, frame: &Iso, b: &crate::catalog::BodyMass) {
    let r = frame.rotation.matrix();
    let com = (frame * nalgebra::Point3::from(b.com)).coords * 1e-3;
    acc.add(b.mass, com, r * b.inertia * r.transpose() * 1e-6);
}

/// Caller-owned buffers for [`Chain::inverse_dynamics`]; reuse them.
#[derive(Debug, Clone)]
pub struct DynamicsScratch {
    /// Each joint's frame in its parent's (after the joint's motion).
    rot: Vec<M3>,
    pos: Vec<V3>,
    force: Vec<V3>,
    moment: Vec<V3>,
    /// Whether to keep the frames of joints that stand still
    /// ([`DynamicsScratch::remembering`]).
    remember: bool,
    /// The joint value (its bits) each kept frame is of (None: none yet).
    /// Along a move most joints stand still, and the dry run evaluates
    /// each move at a dozen states.
    last_q: Vec<Option<u64>>,
}

impl DynamicsScratch {
    pub fn new(chain: &Chain) -> DynamicsScratch {
        let n = chain.dof();
        DynamicsScratch {
            rot: vec![[[0.0; 3]; 3]; n],
            pos: vec![[0.0; 3]; n],
            force: vec![[0.0; 3]; n],
            moment: vec![[0.0; 3]; n],
            remember: false,
            last_q: vec![None; n],
        }
    }

    /// Buffers that also keep each joint's last frame: for states where
    /// most joints stand still (a move's samples). At unrelated states the
    /// memo only costs.
    pub fn remembering(chain: &Chain) -> DynamicsScratch {
        DynamicsScratch { remember: true, ..DynamicsScratch::new(chain) }
    }
}

impl Chain {
    /// The scheme's payload (the tool's), if it has one.
    pub fn payload(&self) -> Option<Payload> {
        self.mass.payload
    }

    /// The folded link inertias, one per joint (SI, joint frames).
    pub fn link_masses(&self) -> &[LinkMass] {
        &self.mass.links
    }

    /// Joint torques (N·m) and forces (N) for joint values `q`, speeds `qd`
    /// and accelerations `qdd` (internal units), carrying `payload` at the
    /// tool, written into `tau`. Allocates nothing.
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        payload: Option<&Payload>,
        scratch: &mut DynamicsScratch,
        tau: &mut [f64],
    ) {
        // At rest (a move's ends, a hold) every angular velocity is zero:
        // the terms in it are zeros and are skipped. The torques are the
        // same bits (only a zero's sign may differ: nothing divides).
        if qd.iter().all(|v| *v == 0.0) {
            self.rnea::<false>(q, qd, qdd, payload, scratch, tau);
        } else {
            self.rnea::<true>(q, qd, qdd, payload, scratch, tau);
        }
    }

    /// [`Chain::inverse_dynamics`], with the angular velocity's terms when
    /// `MOVING`.
    #[inline(always)]
    fn rnea<const MOVING: bool>(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        payload: Option<&Payload>,
        scratch: &mut DynamicsScratch,
        tau: &mut [f64],
    ) {
        let n = self.dof();
        // Every slice cut to n up front: the loops index without checks.
        let (q, qd, qdd, tau) = (&q[..n], &qd[..n], &qdd[..n], &mut tau[..n]);
        let (kinds, bodies, segs) = (&self.kinds[..n], &self.mass.bodies[..n], &self.mass.segs[..=n]);
        let remember = scratch.remember;
        let DynamicsScratch { rot, pos, force, moment, last_q, .. } = scratch;
        let (rot, pos, force, moment, last_q) =
            (&mut rot[..n], &mut pos[..n], &mut force[..n], &mut moment[..n], &mut last_q[..n]);
        // Base: at rest, accelerating upwards (gravity as an inertial force).
        let mut w = [0.0; 3];
        let mut wd = [0.0; 3];
        let mut a = [0.0, 0.0, GRAVITY];
        for i in 0..n {
            // A joint's frame depends on its value alone: kept while the
            // joint stands still.
            let bits = Some(q[i].to_bits());
            if !remember || last_q[i] != bits {
                last_q[i] = bits;
                let s = &segs[i];
                // Every joint turns about or slides along its frame's x: the
                // products with that axis are written out (x only).
                (rot[i], pos[i]) = match kinds[i] {
                    JointKind::Revolute => {
                        let (sn, c) = q[i].sin_cos();
                        let [x, y, z] = s.rot;
                        // rot * Rx(q): columns y, z turn.
                        let y2 = std::array::from_fn(|k| y[k] * c + z[k] * sn);
                        let z2 = std::array::from_fn(|k| z[k] * c - y[k] * sn);
                        ([x, y2, z2], s.pos)
                    }
                    JointKind::Prismatic => (s.rot, add(s.pos, scale(s.rot[0], q[i] * 1e-3))),
                };
            }
            let (r, p) = (&rot[i], pos[i]);
            // a + wd × p + w × (w × p): the acceleration of a point at p.
            let accel = |a: V3, w: V3, wd: V3, p: V3| {
                let linear = add(a, cross(wd, p));
                if MOVING {
                    add(linear, cross(w, cross(w, p)))
                } else {
                    linear
                }
            };
            let a_i = mul_t(r, accel(a, w, wd, p));
            let wd_p = mul_t(r, wd);
            if MOVING {
                let w_p = mul_t(r, w);
                match kinds[i] {
                    JointKind::Revolute => {
                        let v = qd[i];
                        // w = w_p + x v, wd = wd_p + x qdd + w_p × x v.
                        w = [w_p[0] + v, w_p[1], w_p[2]];
                        wd = [wd_p[0] + qdd[i], wd_p[1] + w_p[2] * v, wd_p[2] - w_p[1] * v];
                        a = a_i;
                    }
                    JointKind::Prismatic => {
                        let (v, acc) = (qd[i] * 1e-3, qdd[i] * 1e-3);
                        w = w_p;
                        wd = wd_p;
                        // a_i + 2 w × x v + x acc.
                        a = [a_i[0] + acc, a_i[1] + (w[2] * v) * 2.0, a_i[2] - (w[1] * v) * 2.0];
                    }
                }
            } else {
                match kinds[i] {
                    JointKind::Revolute => {
                        wd = [wd_p[0] + qdd[i], wd_p[1], wd_p[2]];
                        a = a_i;
                    }
                    JointKind::Prismatic => {
                        wd = wd_p;
                        a = [a_i[0] + qdd[i] * 1e-3, a_i[1], a_i[2]];
                    }
                }
            }
            // The link's own wrench about the joint frame's origin.
            let l = &bodies[i];
            let mut f = scale(accel(a, w, wd, l.com), l.mass);
            let spin = mul(&l.inertia, wd);
            let spin = if MOVING { add(spin, cross(w, mul(&l.inertia, w))) } else { spin };
            let mut m = add(spin, cross(l.com, f));
            if i + 1 == n {
                if let Some(p) = payload.filter(|p| p.mass > 0.0) {
                    let tool = &segs[n];
                    let c = add(tool.pos, mul(&tool.rot, scale(p.com, 1e-3)));
                    let fp = scale(accel(a, w, wd, c), p.mass);
                    f = add(f, fp);
                    m = add(m, cross(c, fp));
                }
            }
            force[i] = f;
            moment[i] = m;
        }
        // Backward: each joint carries its link and everything beyond it.
        for i in (0..n).rev() {
            if i + 1 < n {
                let r = &rot[i + 1];
                let f_child = mul(r, force[i + 1]);
                let m_child = add(mul(r, moment[i + 1]), cross(pos[i + 1], f_child));
                force[i] = add(force[i], f_child);
                moment[i] = add(moment[i], m_child);
            }
            tau[i] = match kinds[i] {
                JointKind::Revolute => moment[i][0],
                JointKind::Prismatic => force[i][0],
            };
        }
    }

    /// Static joint loads (gravity only) at `q`: a convenience allocating
    /// its buffers.
    pub fn gravity_torques(&self, q: &[f64], payload: Option<&Payload>) -> Vec<f64> {
        let n = self.dof();
        let zero = vec![0.0; n];
        let mut tau = vec![0.0; n];
        self.inverse_dynamics(q, &zero, &zero, payload, &mut DynamicsScratch::new(self), &mut tau);
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::random::random_q;
    use crate::kinematics::testing::test_schemes;
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// A scratch reused across states (its remembered sines and cosines
    /// hit for the joints that stand still, miss for the others, NaN
    /// included) gives the torques of a fresh one, bit for bit.
    #[test]
    fn a_reused_scratch_gives_a_fresh_ones_torques() {
        let catalog = crate::catalog::default_catalog();
        let mut rng = SmallRng::seed_from_u64(20);
        for scheme in test_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            let n = chain.dof();
            let mut reused = DynamicsScratch::remembering(&chain);
            let mut q = random_q(&chain, &mut rng);
            for k in 0..200 {
                // Move a few joints, keep the others (and once a NaN).
                for v in q.iter_mut() {
                    if rng.gen_bool(0.3) {
                        *v += rng.gen_range(-0.1..0.1);
                    }
                }
                if k == 100 {
                    q[0] = f64::NAN;
                } else if k == 101 {
                    q[0] = 0.0;
                }
                let qd: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let qdd: Vec<f64> = (0..n).map(|_| rng.gen_range(-5.0..5.0)).collect();
                let payload = Payload { mass: 0.3, com: [0.0, 0.0, 20.0] };
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                chain.inverse_dynamics(&q, &qd, &qdd, Some(&payload), &mut reused, &mut a);
                chain.inverse_dynamics(&q, &qd, &qdd, Some(&payload), &mut DynamicsScratch::new(&chain), &mut b);
                // Bit for bit, any NaN as any other.
                let bits =
                    |v: &[f64]| v.iter().map(|x| if x.is_nan() { u64::MAX } else { x.to_bits() }).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{} at {q:?}", scheme.name);
            }
        }
    }

    /// At rest the terms skipped were zeros: the general pass's torques,
    /// by value (a zero's sign aside), NaN where it has NaN.
    #[test]
    fn at_rest_the_torques_are_the_general_passes() {
        let catalog = crate::catalog::default_catalog();
        let mut rng = SmallRng::seed_from_u64(21);
        for scheme in test_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            let n = chain.dof();
            let mut scratch = DynamicsScratch::new(&chain);
            for k in 0..200 {
                let mut q = random_q(&chain, &mut rng);
                if k % 20 == 0 {
                    q[k / 20 % n] = f64::NAN;
                }
                // Signed zeros are zeros too.
                let qd: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 0.0 } else { -0.0 }).collect();
                let qdd: Vec<f64> = (0..n).map(|_| if k % 3 == 0 { 0.0 } else { rng.gen_range(-5.0..5.0) }).collect();
                let payload = Payload { mass: 0.3, com: [0.0, 0.0, 20.0] };
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                chain.rnea::<false>(&q, &qd, &qdd, Some(&payload), &mut scratch, &mut a);
                chain.rnea::<true>(&q, &qd, &qdd, Some(&payload), &mut scratch, &mut b);
                for (x, y) in a.iter().zip(&b) {
                    assert!(x == y || (x.is_nan() && y.is_nan()), "{} at {q:?}: {a:?} / {b:?}", scheme.name);
                }
            }
        }
    }
}
