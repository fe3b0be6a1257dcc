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

/// A constant transform in SI: rotation and translation (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SegSi {
    pub rot: Matrix3<f64>,
    pub pos: Vector3<f64>,
}

impl SegSi {
    fn from_iso(t: &Iso) -> SegSi {
        SegSi { rot: *t.rotation.matrix(), pos: t.translation.vector * 1e-3 }
    }
}

/// What [`Chain::build`] folds for the dynamics.
#[derive(Debug, Clone, Default)]
pub(crate) struct MassModel {
    /// One per joint, in the joint frame after its motion.
    pub links: Vec<LinkMass>,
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
    MassModel {
        links: accs.iter().map(Acc::finish).collect(),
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
    rot: Vec<Matrix3<f64>>,
    pos: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
    /// Whether to remember sines and cosines ([`DynamicsScratch::remembering`]).
    remember: bool,
    /// The last joint value (its bits) each sine and cosine were taken
    /// of: along a move most joints stand still, and the dry run
    /// evaluates each move at a dozen states.
    last_q: Vec<u64>,
    last_sc: Vec<(f64, f64)>,
}

impl DynamicsScratch {
    pub fn new(chain: &Chain) -> DynamicsScratch {
        let n = chain.dof();
        DynamicsScratch {
            rot: vec![Matrix3::identity(); n],
            pos: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
            moment: vec![Vector3::zeros(); n],
            remember: false,
            // sin_cos(NaN) is (NaN, NaN): a true entry for its bits.
            last_q: vec![f64::NAN.to_bits(); n],
            last_sc: vec![(f64::NAN, f64::NAN); n],
        }
    }

    /// Buffers that also remember each joint's last sine and cosine: for
    /// states where most joints stand still (a move's samples). At
    /// unrelated states the memo only costs (~8 % at random ones).
    pub fn remembering(chain: &Chain) -> DynamicsScratch {
        DynamicsScratch { remember: true, ..DynamicsScratch::new(chain) }
    }

    /// `q.sin_cos()` of joint `i`, remembered when asked.
    #[inline]
    fn sin_cos(&mut self, i: usize, q: f64) -> (f64, f64) {
        if !self.remember {
            return q.sin_cos();
        }
        if self.last_q[i] != q.to_bits() {
            self.last_q[i] = q.to_bits();
            self.last_sc[i] = q.sin_cos();
        }
        self.last_sc[i]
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
        let n = self.dof();
        debug_assert!(q.len() == n && qd.len() == n && qdd.len() == n && tau.len() == n);
        let segs = &self.mass.segs;
        // Base: at rest, accelerating upwards (gravity as an inertial force).
        let mut w = Vector3::zeros();
        let mut wd = Vector3::zeros();
        let mut a = Vector3::new(0.0, 0.0, GRAVITY);
        for i in 0..n {
            let s = &segs[i];
            // Every joint turns about or slides along its frame's x: the
            // products with that axis are written out (x only).
            let (rot, pos) = match self.kinds[i] {
                JointKind::Revolute => {
                    let (sn, c) = scratch.sin_cos(i, q[i]);
                    let mut r = s.rot;
                    // r * Rx(q): columns y, z turn.
                    let (y, z) = (r.column(1).into_owned(), r.column(2).into_owned());
                    r.set_column(1, &(y * c + z * sn));
                    r.set_column(2, &(z * c - y * sn));
                    (r, s.pos)
                }
                JointKind::Prismatic => (s.rot, s.pos + s.rot.column(0) * (q[i] * 1e-3)),
            };
            let rt = rot.transpose();
            let a_i = rt * (a + wd.cross(&pos) + w.cross(&w.cross(&pos)));
            let w_p = rt * w;
            let wd_p = rt * wd;
            match self.kinds[i] {
                JointKind::Revolute => {
                    let v = qd[i];
                    // w = w_p + x v, wd = wd_p + x qdd + w_p × x v.
                    w = Vector3::new(w_p.x + v, w_p.y, w_p.z);
                    wd = Vector3::new(wd_p.x + qdd[i], wd_p.y + w_p.z * v, wd_p.z - w_p.y * v);
                    a = a_i;
                }
                JointKind::Prismatic => {
                    let (v, acc) = (qd[i] * 1e-3, qdd[i] * 1e-3);
                    w = w_p;
                    wd = wd_p;
                    // a_i + 2 w × x v + x acc.
                    a = Vector3::new(a_i.x + acc, a_i.y + (w.z * v) * 2.0, a_i.z - (w.y * v) * 2.0);
                }
            }
            // The link's own wrench about the joint frame's origin.
            let l = &self.mass.links[i];
            let ac = a + wd.cross(&l.com) + w.cross(&w.cross(&l.com));
            let mut f = ac * l.mass;
            let mut m = l.inertia * wd + w.cross(&(l.inertia * w)) + l.com.cross(&f);
            if i + 1 == n {
                if let Some(p) = payload.filter(|p| p.mass > 0.0) {
                    let tool = &segs[n];
                    let c = tool.pos + tool.rot * (Vector3::from(p.com) * 1e-3);
                    let fp = (a + wd.cross(&c) + w.cross(&w.cross(&c))) * p.mass;
                    f += fp;
                    m += c.cross(&fp);
                }
            }
            scratch.rot[i] = rot;
            scratch.pos[i] = pos;
            scratch.force[i] = f;
            scratch.moment[i] = m;
        }
        // Backward: each joint carries its link and everything beyond it.
        for i in (0..n).rev() {
            if i + 1 < n {
                let r = scratch.rot[i + 1];
                let f_child = r * scratch.force[i + 1];
                let m_child = r * scratch.moment[i + 1] + scratch.pos[i + 1].cross(&f_child);
                scratch.force[i] += f_child;
                scratch.moment[i] += m_child;
            }
            tau[i] = match self.kinds[i] {
                JointKind::Revolute => scratch.moment[i].x,
                JointKind::Prismatic => scratch.force[i].x,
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
}
