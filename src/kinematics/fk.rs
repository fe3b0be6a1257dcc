//! Forward kinematics (paper eq. 1): compose per-module transforms from the
//! base out. Nothing here allocates: outputs go into caller-owned buffers.

use nalgebra::Point3;

use crate::catalog::{JointKind, Part};

use super::chain::Chain;
use super::pose::{post_rotate_x, post_translate_x, Iso};
use super::segment::Running;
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
        let (first, rest) = self.path.split_first().expect("a chain has a segment");
        let mut t = Running::start(first);
        for ((kind, v), seg) in self.kinds.iter().zip(q).zip(rest) {
            t.joint(*kind, *v);
            t.then(seg);
        }
        t.to_iso()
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
