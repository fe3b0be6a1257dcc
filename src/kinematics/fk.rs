//! Forward kinematics (paper eq. 1): compose per-module transforms from the
//! base out. Nothing here allocates: outputs go into caller-owned buffers.

use nalgebra::Point3;

use crate::catalog::{JointKind, Part};

use super::chain::Chain;
use super::pose::{post_rotate_x, post_translate_x, Iso};
use super::segment::walk;
use super::trig::sin_cos;

/// Every module's fixed (mounting) and moving frame, and the tool frame,
/// in world coordinates. Index 0 is the base.
#[derive(Debug, Clone)]
pub struct Frames {
    pub fixed: Vec<Iso>,
    pub moving: Vec<Iso>,
    pub tool: Iso,
}

impl Frames {
    /// Buffers sized for `chain`; reuse them across calls.
    pub fn new(chain: &Chain) -> Frames {
        let n = chain.module_count();
        Frames { fixed: vec![Iso::identity(); n], moving: vec![Iso::identity(); n], tool: Iso::identity() }
    }

    /// The frame that carries `part` of module `module`.
    #[inline]
    pub fn part(&self, module: usize, part: Part) -> &Iso {
        match part {
            Part::Fixed => &self.fixed[module],
            Part::Moving => &self.moving[module],
        }
    }
}

impl Chain {
    /// The tool frame in world coordinates for joint values `q` (rad / mm).
    #[inline]
    pub fn fk_tool(&self, q: &[f64]) -> Iso {
        debug_assert_eq!(q.len(), self.kinds.len());
        walk(&self.path, &self.kinds, q, |_| {}).to_iso()
    }

    /// Every module frame and the tool frame for joint values `q`.
    pub fn fk_all(&self, q: &[f64], out: &mut Frames) {
        debug_assert_eq!(q.len(), self.joints.len());
        let mut prev = Iso::identity();
        out.fixed[0] = prev;
        out.moving[0] = prev;
        for (i, link) in self.modules.iter().enumerate().skip(1) {
            let fixed = prev * link.mount;
            let moving = match link.joint {
                // Axis along M's x (the default catalogue): the joint frame
                // is M shifted to the axis point, so skip two full products.
                Some(j) if link.axis_is_x => {
                    let mut m = fixed;
                    let p = link.axis.translation.vector;
                    match self.joints[j].kind {
                        JointKind::Revolute => {
                            let (s, c) = sin_cos(q[j]);
                            post_rotate_x(&mut m, s, c);
                            m.translation.vector += fixed.rotation * p - m.rotation * p;
                        }
                        JointKind::Prismatic => post_translate_x(&mut m, q[j]),
                    }
                    m
                }
                Some(j) => {
                    let mut m = fixed * link.axis;
                    apply_joint(&mut m, self.joints[j].kind, q[j]);
                    m * link.axis_inv
                }
                None => fixed,
            };
            out.fixed[i] = fixed;
            out.moving[i] = moving;
            prev = moving;
        }
        out.tool = prev * self.tool;
    }

    /// World position of centre point `k` of [`Chain::centres`].
    #[inline]
    pub fn centre(&self, frames: &Frames, k: usize) -> Point3<f64> {
        let c = &self.centres[k];
        frames.part(c.module, c.part) * c.at
    }
}

/// Applies joint motion `v` about / along the local x of `t` (as FK does).
#[inline]
fn apply_joint(t: &mut Iso, kind: JointKind, v: f64) {
    match kind {
        JointKind::Revolute => {
            let (s, c) = sin_cos(v);
            post_rotate_x(t, s, c);
        }
        JointKind::Prismatic => post_translate_x(t, v),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::pose::{quarter_turns_z, Pose};
    use crate::kinematics::testing::test_schemes;
    use nalgebra::Vector6;
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// The tool frame as the general product of nalgebra transforms:
    /// segs[0] J(q0) segs[1] ... J(qn-1) segs[n].
    fn general(chain: &Chain, q: &[f64]) -> Iso {
        let mut t = chain.segs[0];
        for ((kind, v), seg) in chain.kinds.iter().zip(q).zip(&chain.segs[1..]) {
            apply_joint(&mut t, *kind, *v);
            t *= seg;
        }
        t
    }

    fn bits(t: &Iso) -> Vec<u64> {
        t.to_homogeneous().iter().map(|x| x.to_bits()).collect()
    }

    /// A joint value: mostly the special ones a user types (zeros of both
    /// signs, quarter and half turns, whole degrees), else random.
    fn value(kind: JointKind, rng: &mut SmallRng) -> f64 {
        let special = match kind {
            JointKind::Revolute => {
                [0.0, -0.0, 90.0, -90.0, 180.0, -180.0, 45.0, 270.0, -360.0, 30.0].map(f64::to_radians)
            }
            JointKind::Prismatic => [0.0, -0.0, 100.0, -100.0, 50.0, 200.0, 1.0, -1.0, 0.5, 150.0],
        };
        match rng.gen_range(0..3) {
            0 => rng.gen_range(-4.0..4.0),
            1 => f64::from(rng.gen_range(-360..=360)).to_radians(),
            _ => special[rng.gen_range(0..special.len())],
        }
    }

    #[test]
    fn tool_fk_is_the_general_product_bit_for_bit() {
        let catalog = default_catalog();
        let mut rng = SmallRng::seed_from_u64(20);
        let quarter = quarter_turns_z(1) * Iso::translation(0.0, 0.0, 40.0);
        let tilted = Pose { xyz: [5.0, -6.0, 7.0], rpy: [10.0, 20.0, 30.0] }.to_iso();
        let mut zero_free = 0;
        for scheme in test_schemes() {
            let built = Chain::build(&catalog, &scheme).unwrap();
            for chain in [built.with_tool(&quarter), built.with_tool(&tilted), built] {
                let n = chain.dof();
                let mut poses: Vec<Vec<f64>> = [0.0f64, -0.0, 90.0, -90.0, 180.0, -180.0]
                    .iter()
                    .map(|d| {
                        chain
                            .kinds
                            .iter()
                            .map(|k| if *k == JointKind::Revolute { d.to_radians() } else { *d })
                            .collect()
                    })
                    .collect();
                poses.extend((0..4000).map(|_| chain.kinds.iter().map(|k| value(*k, &mut rng)).collect()));
                poses.extend((0..1000).map(|_| (0..n).map(|_| rng.gen_range(-4.0..4.0)).collect()));
                let mut cols = vec![Vector6::zeros(); n];
                for q in &poses {
                    let (got, want) = (chain.fk_tool(q), general(&chain, q));
                    assert_eq!(bits(&got), bits(&want), "{}: {q:?}", scheme.name);
                    assert_eq!(bits(&chain.fk_jacobian(q, &mut cols)), bits(&want), "{}: {q:?}", scheme.name);
                    zero_free += usize::from(got.rotation.matrix().iter().all(|x| *x != 0.0));
                }
            }
        }
        // Both kinds of pose were met: with zero entries and without.
        assert!(zero_free > 1000, "{zero_free}");
    }
}
