//! The geometric Jacobian (paper eqs. 2-3): how the tool point and the
//! tool orientation move, in world axes, per unit motion of each joint.
//!
//! Column i is `(a_i x (p_tool - p_i); a_i)` for a revolute joint with world
//! axis `a_i` through `p_i`, and `(a_i; 0)` for a prismatic one. Rows 0..3
//! are linear (mm per rad or mm per mm), rows 3..6 angular (rad per rad, 0
//! per mm).
//!
//! The fast path rides on the tool-FK pass: joint i turns about (or slides
//! along) the local x of the running transform just before it is applied,
//! so its axis and a point on it are read off that transform for free.

use nalgebra::{Matrix6xX, Vector3, Vector6};

use crate::catalog::JointKind;

use super::chain::Chain;
use super::pose::Iso;
use super::segment::walk;

impl Chain {
    /// Tool pose and geometric Jacobian in one pass, written into the
    /// caller's `cols` (one 6-vector per joint, `cols.len() == dof`).
    /// Allocates nothing.
    #[inline]
    pub fn fk_jacobian(&self, q: &[f64], cols: &mut [Vector6<f64>]) -> Iso {
        debug_assert_eq!(q.len(), self.kinds.len());
        debug_assert_eq!(cols.len(), self.kinds.len());
        // Each joint's axis (local x) and a point on it; a rotation about x
        // or a slide along x leaves both unchanged, so order does not matter.
        let mut out = cols.iter_mut();
        let t = walk(&self.path, &self.kinds, q, |t| {
            let [ax, ay, az] = t.x_axis();
            let [px, py, pz] = t.origin();
            if let Some(col) = out.next() {
                *col = Vector6::new(px, py, pz, ax, ay, az);
            }
        })
        .to_iso();
        let tip = t.translation.vector;
        for (c, kind) in cols.iter_mut().zip(&self.kinds) {
            let a = Vector3::new(c[3], c[4], c[5]);
            match kind {
                JointKind::Revolute => {
                    let p = Vector3::new(c[0], c[1], c[2]);
                    let v = a.cross(&(tip - p));
                    c[0] = v.x;
                    c[1] = v.y;
                    c[2] = v.z;
                }
                JointKind::Prismatic => {
                    *c = Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0);
                }
            }
        }
        t
    }

    /// The 6 x N geometric Jacobian at `q` in world axes, about the tool
    /// point. Convenience over [`Chain::fk_jacobian`] (allocates the matrix).
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let mut cols = vec![Vector6::zeros(); self.dof()];
        self.fk_jacobian(q, &mut cols);
        Matrix6xX::from_columns(&cols)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::{random_q, test_schemes};
    use nalgebra::Rotation3;
    use rand::{rngs::SmallRng, SeedableRng};

    /// Central differences of FK: linear part of the tool point, angular
    /// part from the log of the relative rotation.
    fn numeric(chain: &Chain, q: &[f64], i: usize) -> Vector6<f64> {
        let h = 1e-5;
        let mut a = q.to_vec();
        let mut b = q.to_vec();
        a[i] += h;
        b[i] -= h;
        let ta = chain.fk_tool(&a);
        let tb = chain.fk_tool(&b);
        let v = (ta.translation.vector - tb.translation.vector) / (2.0 * h);
        let w = Rotation3::from_matrix_unchecked(ta.rotation.matrix() * tb.rotation.matrix().transpose()).scaled_axis()
            / (2.0 * h);
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    #[test]
    fn matches_finite_differences() {
        let catalog = default_catalog();
        let mut rng = SmallRng::seed_from_u64(7);
        for scheme in test_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            for _ in 0..20 {
                let q = random_q(&chain, &mut rng);
                let j = chain.jacobian(&q);
                for i in 0..chain.dof() {
                    let n = numeric(&chain, &q, i);
                    let d = (j.column(i) - n).abs().max();
                    assert!(d < 1e-6 * (1.0 + n.norm()), "{}: column {i} differs by {d}", scheme.name);
                }
                let t = chain.fk_tool(&q);
                let mut cols = vec![Vector6::zeros(); chain.dof()];
                let t2 = chain.fk_jacobian(&q, &mut cols);
                assert!((t.to_homogeneous() - t2.to_homogeneous()).norm() < 1e-9);
            }
        }
    }
}
