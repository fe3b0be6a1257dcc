//! How close a pose is to a singularity: the singular values of the
//! Jacobian weighted as the solvers and jogs weigh it, and the one smallest
//! singular value every caller (Cartesian lines, differential steps, the
//! pendant's warning, the dry run) reads.

use nalgebra::{Matrix6, Matrix6xX, Vector6};

use crate::catalog::JointKind;

use super::chain::Chain;
use super::ik::Mask;

/// The `rank`-th largest of `singular_values`: the smallest of the ones a
/// pose of that rank has, so 0 at a singularity (or when there are fewer
/// than `rank` values, or `rank` is 0).
pub fn sigma_at_rank(singular_values: &[f64], rank: usize) -> f64 {
    if rank == 0 {
        return 0.0;
    }
    let mut v = singular_values.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    v.get(rank - 1).copied().unwrap_or(0.0)
}

/// A Jacobian column's weights (linear rows, angular rows) that make its
/// entries comparable: a revolute joint's mm per rad over `length_scale`
/// (mm), a prismatic joint's rad per mm times it.
fn weights(kind: JointKind, length_scale: f64) -> (f64, f64) {
    match kind {
        JointKind::Prismatic => (1.0, length_scale),
        JointKind::Revolute => (1.0 / length_scale, 1.0),
    }
}

impl Chain {
    /// The Jacobian at `q` weighted so that 1 rad and `length_scale` mm
    /// weigh alike (position rows divided by it, prismatic columns
    /// multiplied by it), rows outside `mask` zeroed.
    pub fn weighted_jacobian(&self, q: &[f64], mask: &Mask, length_scale: f64) -> Matrix6xX<f64> {
        let mut j = self.jacobian(q);
        for (c, joint) in self.joints.iter().enumerate() {
            let (lin, ang) = weights(joint.kind, length_scale);
            for r in 0..6 {
                let w = if r < 3 { lin } else { ang };
                j[(r, c)] *= if mask.components[r] { w } else { 0.0 };
            }
        }
        j
    }

    /// Singular values of the weighted, masked Jacobian at `q`, largest
    /// first (the masked-out rows add exact zeros at the end).
    pub fn singular_values(&self, q: &[f64], mask: &Mask, length_scale: f64) -> Vec<f64> {
        let sv = self.weighted_jacobian(q, mask, length_scale).singular_values();
        let mut v: Vec<f64> = sv.iter().copied().collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    /// Whether the full-pose smallest singular value at `q` is surely
    /// over `threshold`: J·Jᵀ less a hair over threshold² has a Cholesky
    /// factor (all its eigenvalues, the squared singular values, are
    /// over it). Several times cheaper than the SVD, so a caller asks
    /// [`Chain::sigma_min`] only when this says false.
    ///
    /// J·Jᵀ is summed column by column into a fixed 6x6 (the weighted
    /// Jacobian of [`Chain::weighted_jacobian`] never built): its last
    /// bits differ from a matrix product's, by far less than the hair
    /// (0.2 % of threshold²), so a pose this clears is over the
    /// threshold either way, and one it does not goes to the SVD.
    pub fn surely_regular(&self, q: &[f64], length_scale: f64, threshold: f64) -> bool {
        let n = self.dof();
        if n < 6 {
            return false;
        }
        // Up to 16 joints on the stack: the dry run asks after every move.
        let mut stack = [Vector6::zeros(); 16];
        let mut heap = Vec::new();
        let cols = if n <= stack.len() {
            &mut stack[..n]
        } else {
            heap.resize(n, Vector6::zeros());
            &mut heap[..]
        };
        self.fk_jacobian(q, cols);
        let floor = (threshold * 1.001).powi(2);
        let mut a = Matrix6::identity() * -floor;
        for (c, joint) in cols.iter().zip(&self.joints) {
            let (lin, ang) = weights(joint.kind, length_scale);
            let v = Vector6::new(c[0] * lin, c[1] * lin, c[2] * lin, c[3] * ang, c[4] * ang, c[5] * ang);
            for r in 0..6 {
                for k in 0..=r {
                    a[(r, k)] += v[r] * v[k];
                }
            }
        }
        // The Cholesky reads the lower triangle.
        a.fill_upper_triangle_with_lower_triangle();
        a.cholesky().is_some()
    }

    /// Smallest singular value of the weighted, masked Jacobian at `q`: 0
    /// at a singularity, or when the scheme has fewer joints than `mask`
    /// constrains.
    pub fn sigma_min(&self, q: &[f64], mask: &Mask, length_scale: f64) -> f64 {
        let rows = mask.components.iter().filter(|c| **c).count();
        if self.dof() < rows {
            return 0.0;
        }
        sigma_at_rank(&self.singular_values(q, mask, length_scale), rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::example_schemes;

    #[test]
    fn the_rank_th_value_is_read_largest_first() {
        assert_eq!(sigma_at_rank(&[0.5, 3.0, 0.0, 2.0], 3), 0.5);
        assert_eq!(sigma_at_rank(&[0.5, 3.0], 3), 0.0);
        assert_eq!(sigma_at_rank(&[0.5, 3.0], 0), 0.0);
    }

    #[test]
    fn a_stretched_arm_is_singular_and_a_bent_one_is_not() {
        let catalog = default_catalog();
        let chain = |name: &str| {
            let scheme = example_schemes().into_iter().find(|s| s.name == name).unwrap();
            Chain::build(&catalog, &scheme).unwrap()
        };
        let arm6 = chain("arm6");
        let bent = arm6.from_user(&[20.0, 40.0, 80.0, 60.0, 50.0, 30.0]);
        let s = arm6.sigma_min(&bent, &Mask::FULL, 200.0);
        assert!(s > 1e-3, "{s}");
        let sv = arm6.singular_values(&bent, &Mask::FULL, 200.0);
        assert_eq!(sv.len(), 6);
        assert!(sv.windows(2).all(|w| w[0] >= w[1]));
        assert_eq!(s, sv[5]);
        // All joints at zero: the arm stands straight, a direction is lost.
        assert!(arm6.sigma_min(&[0.0; 6], &Mask::FULL, 200.0) < 1e-9);
        // Five joints cannot hold a full pose; they can hold a position.
        let arm5 = chain("arm5");
        assert_eq!(arm5.sigma_min(&arm5.home(), &Mask::FULL, 200.0), 0.0);
        assert!(arm5.sigma_min(&arm5.home(), &Mask::POSITION, 200.0) > 1e-3);
    }

    /// The screen decides as the Cholesky of the weighted Jacobian's
    /// matrix product J·Jᵀ did, at thresholds within 1 % and 0.1 % of
    /// where its answer turns: summing the columns moves only the last bits.
    #[test]
    fn the_screen_decides_as_the_matrix_product_did() {
        let catalog = default_catalog();
        for scheme in example_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            if chain.dof() < 6 {
                continue;
            }
            for q in crate::kinematics::random::random_poses(&chain, 50, 11) {
                let j = chain.weighted_jacobian(&q, &Mask::FULL, 200.0);
                let turn = chain.sigma_min(&q, &Mask::FULL, 200.0) / 1.001;
                for threshold in [0.99, 0.999, 1.001, 1.01].map(|f| turn * f) {
                    let floor = (threshold * 1.001).powi(2);
                    let product = (&j * j.transpose() - Matrix6::identity() * floor).cholesky().is_some();
                    assert_eq!(chain.surely_regular(&q, 200.0, threshold), product, "{} at {threshold}", scheme.name);
                }
            }
        }
    }

    /// The Cholesky screen never clears a pose the SVD finds under the
    /// threshold, and clears every pose clearly over it.
    #[test]
    fn the_regularity_screen_agrees_with_the_singular_values() {
        let catalog = default_catalog();
        for scheme in example_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            let poses = crate::kinematics::random::random_poses(&chain, 200, 7);
            for q in poses.iter().chain([&vec![0.0; chain.dof()]]) {
                let s = chain.sigma_min(q, &Mask::FULL, 200.0);
                for threshold in [0.01, 0.04, 0.2] {
                    let clear = chain.surely_regular(q, 200.0, threshold);
                    assert!(!clear || s > threshold, "{}: sigma {s} cleared at {threshold}", scheme.name);
                    if chain.dof() >= 6 && s > threshold * 1.01 {
                        assert!(clear, "{}: sigma {s} not cleared at {threshold}", scheme.name);
                    }
                }
            }
        }
    }
}
