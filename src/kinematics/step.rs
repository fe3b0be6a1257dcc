//! The paper's resolved-rate step: joint increments that realise a small
//! tool translation and rotation, in WORLD or TOOL axes (jogging, and the
//! building block of every iterative solve).
//!
//! Damped least squares keeps it well-behaved near singularities (the
//! damping grows only as the smallest singular value falls below a
//! threshold); an axis mask serves schemes with fewer than 6 DOF; for
//! redundant schemes the spare motion pulls the joints toward mid-range;
//! a joint that would leave its limits is held at the limit and the rest
//! re-solved.

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use crate::catalog::JointKind;

use super::chain::Chain;
use super::ik::Axes;
use super::singular::sigma_at_rank;

/// A small tool motion: the tool point's translation (mm) and the tool's
/// rotation vector (rad), both in `axes`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
    pub axes: Axes,
}

impl Twist {
    pub fn new(linear: [f64; 3], angular: [f64; 3], axes: Axes) -> Twist {
        Twist { linear: linear.into(), angular: angular.into(), axes }
    }
}

/// Settings of a differential step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Twist components to realise `[x, y, z, rx, ry, rz]` (in the twist's
    /// axes); the rest are left free.
    pub mask: [bool; 6],
    /// mm that weigh like 1 rad (see [`super::ik::IkOptions::length_scale`]).
    pub length_scale: f64,
    /// Below this smallest singular value (of the weighted Jacobian, 1/rad)
    /// damping sets in.
    pub singular_threshold: f64,
    /// Damping at an exact singularity.
    pub max_damping: f64,
    /// Redundant schemes: fraction of the way to mid-range taken per step
    /// in the null space (0 turns it off).
    pub null_gain: f64,
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions {
            mask: [true; 6],
            length_scale: 200.0,
            singular_threshold: 0.04,
            max_damping: 0.04,
            null_gain: 0.05,
        }
    }
}

/// What the step found on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// Smallest singular value of the weighted, masked Jacobian (0 at a
    /// singularity, or when the scheme has fewer joints than constraints).
    pub sigma_min: f64,
    /// Damping used (0 away from singularities).
    pub damping: f64,
    /// Joints held at a limit (0-based) to keep the step inside the limits.
    pub held: Vec<usize>,
}

impl Chain {
    /// Joint increments `dq` (rad / mm) that move the tool by `twist` from
    /// joints `q`. `dq.len()` must equal the joint count.
    pub fn differential_step(&self, q: &[f64], twist: &Twist, opts: &StepOptions, dq: &mut [f64]) -> StepInfo {
        let n = self.dof();
        assert_eq!(q.len(), n, "q has one value per joint");
        assert_eq!(dq.len(), n, "dq has one value per joint");
        let mut cols = vec![Vector6::zeros(); n];
        let t = self.fk_jacobian(q, &mut cols);
        let inv_l = 1.0 / opts.length_scale;
        let rows: Vec<usize> = (0..6).filter(|k| opts.mask[*k]).collect();
        let k = rows.len();
        let to_axes = |v: Vector3<f64>| match twist.axes {
            Axes::World => v,
            Axes::Tool => t.rotation.inverse() * v,
        };
        let scale: Vec<f64> =
            self.joints.iter().map(|j| if j.kind == JointKind::Prismatic { opts.length_scale } else { 1.0 }).collect();
        // Weighted Jacobian (k x n) in the twist's axes and weighted twist.
        let mut jw = DMatrix::<f64>::zeros(k, n);
        for (c, col) in cols.iter().enumerate() {
            let v = to_axes(Vector3::new(col[0], col[1], col[2])) * inv_l;
            let w = to_axes(Vector3::new(col[3], col[4], col[5]));
            let full = [v.x, v.y, v.z, w.x, w.y, w.z];
            for (r, row) in rows.iter().enumerate() {
                jw[(r, c)] = full[*row] * scale[c];
            }
        }
        let full_v = [
            twist.linear.x * inv_l,
            twist.linear.y * inv_l,
            twist.linear.z * inv_l,
            twist.angular.x,
            twist.angular.y,
            twist.angular.z,
        ];
        let mut v = DVector::from_iterator(k, rows.iter().map(|r| full_v[*r]));
        let sigma_min = if k == 0 || n < k { 0.0 } else { sigma_at_rank(jw.clone().singular_values().as_slice(), k) };
        let damping = if sigma_min < opts.singular_threshold {
            let x = sigma_min / opts.singular_threshold;
            opts.max_damping * (1.0 - x * x).sqrt()
        } else {
            0.0
        };
        let lambda2 = damping * damping + 1e-12;

        let mut free = vec![true; n];
        let mut held = Vec::new();
        dq.iter_mut().for_each(|d| *d = 0.0);
        loop {
            let mut jf = jw.clone();
            for (c, f) in free.iter().enumerate() {
                if !f {
                    jf.column_mut(c).fill(0.0);
                }
            }
            let nf = free.iter().filter(|f| **f).count();
            // Damped least squares in the smaller of the two spaces.
            let mut dqs: DVector<f64> = if nf >= k {
                let a = &jf * jf.transpose() + DMatrix::identity(k, k) * lambda2;
                let y = a.cholesky().map(|c| c.solve(&v)).unwrap_or_else(|| DVector::zeros(k));
                jf.transpose() * y
            } else {
                let a = jf.transpose() * &jf + DMatrix::identity(n, n) * lambda2;
                let g = jf.transpose() * &v;
                a.cholesky().map(|c| c.solve(&g)).unwrap_or_else(|| DVector::zeros(n))
            };
            if nf > k && opts.null_gain > 0.0 {
                // z toward mid-range, projected onto the null space: z - J+ J z.
                let z = DVector::from_iterator(
                    n,
                    (0..n).map(|c| {
                        if free[c] {
                            let j = &self.joints[c];
                            opts.null_gain * (0.5 * (j.min + j.max) - q[c]) / scale[c]
                        } else {
                            0.0
                        }
                    }),
                );
                let a = &jf * jf.transpose() + DMatrix::identity(k, k) * lambda2;
                if let Some(ch) = a.cholesky() {
                    let jz = &jf * &z;
                    dqs += &z - jf.transpose() * ch.solve(&jz);
                }
            }
            let mut newly = false;
            for c in 0..n {
                if !free[c] {
                    continue;
                }
                let j = &self.joints[c];
                let d = dqs[c] * scale[c];
                let to = q[c] + d;
                if to > j.max || to < j.min {
                    // Hold at the limit; its motion up to there is given.
                    let lim = to.clamp(j.min, j.max);
                    dq[c] = lim - q[c];
                    free[c] = false;
                    held.push(c);
                    newly = true;
                    let moved = dq[c] / scale[c];
                    v -= jw.column(c) * moved;
                }
            }
            if !newly {
                for c in 0..n {
                    if free[c] {
                        dq[c] = dqs[c] * scale[c];
                    }
                }
                break;
            }
        }
        held.sort_unstable();
        StepInfo { sigma_min, damping, held }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::ik::rotation_log;
    use crate::kinematics::testing::{example_schemes, random_q};
    use rand::{rngs::SmallRng, SeedableRng};

    fn moved(chain: &Chain, q: &[f64], dq: &[f64], axes: Axes) -> (Vector3<f64>, Vector3<f64>) {
        let a = chain.fk_tool(q);
        let q2: Vec<f64> = q.iter().zip(dq).map(|(a, b)| a + b).collect();
        let b = chain.fk_tool(&q2);
        let dp = b.translation.vector - a.translation.vector;
        let dw = rotation_log(&(b.rotation.matrix() * a.rotation.matrix().transpose()));
        match axes {
            Axes::World => (dp, dw),
            Axes::Tool => (a.rotation.inverse() * dp, a.rotation.inverse() * dw),
        }
    }

    #[test]
    fn realises_small_twists_in_world_and_tool_axes() {
        let catalog = default_catalog();
        let mut rng = SmallRng::seed_from_u64(5);
        for scheme in example_schemes().into_iter().filter(|s| s.name == "arm6" || s.name == "arm8") {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            for axes in [Axes::World, Axes::Tool] {
                let mut checked = 0;
                for _ in 0..20 {
                    // Stay clear of the limits so no joint is held.
                    let q: Vec<f64> = random_q(&chain, &mut rng)
                        .iter()
                        .zip(&chain.joints)
                        .map(|(v, j)| 0.5 * (j.min + j.max) + 0.6 * (v - 0.5 * (j.min + j.max)))
                        .collect();
                    // Small enough that second-order terms stay below 1 %.
                    let twist = Twist::new([1e-3, -5e-4, 8e-4], [2e-6, 1e-6, -3e-6], axes);
                    let mut dq = vec![0.0; chain.dof()];
                    // No null-space pull: its own motion would swamp so small a twist.
                    let opts = StepOptions { null_gain: 0.0, ..StepOptions::default() };
                    let info = chain.differential_step(&q, &twist, &opts, &mut dq);
                    if info.damping > 0.0 || !info.held.is_empty() {
                        continue;
                    }
                    checked += 1;
                    let (dp, dw) = moved(&chain, &q, &dq, axes);
                    assert!(
                        (dp - twist.linear).norm() < 1e-2 * twist.linear.norm(),
                        "{}: {dp} vs {}",
                        scheme.name,
                        twist.linear
                    );
                    assert!((dw - twist.angular).norm() < 1e-2 * twist.angular.norm(), "{}: {dw}", scheme.name);
                }
                assert!(checked > 5);
            }
        }
    }

    #[test]
    fn position_mask_on_a_5_dof_arm() {
        let catalog = default_catalog();
        let scheme = example_schemes().into_iter().find(|s| s.name == "arm5").unwrap();
        let chain = Chain::build(&catalog, &scheme).unwrap();
        let q = chain.home();
        let twist = Twist::new([2e-3, 1e-3, -1e-3], [0.0; 3], Axes::World);
        // No null-space pull: it would add motion of its own.
        let opts =
            StepOptions { mask: [true, true, true, false, false, false], null_gain: 0.0, ..StepOptions::default() };
        let mut dq = vec![0.0; chain.dof()];
        let info = chain.differential_step(&q, &twist, &opts, &mut dq);
        assert!(info.sigma_min > 0.0);
        let (dp, _) = moved(&chain, &q, &dq, Axes::World);
        assert!((dp - twist.linear).norm() < 1e-2 * twist.linear.norm(), "{dp}");
    }

    #[test]
    fn holds_a_joint_at_its_limit() {
        let catalog = default_catalog();
        let scheme = example_schemes().into_iter().find(|s| s.name == "arm6").unwrap();
        let chain = Chain::build(&catalog, &scheme).unwrap();
        let mut q = chain.home();
        q[0] = chain.joints[0].max;
        let mut dq = vec![0.0; chain.dof()];
        // Large twists in every direction: some push J1 past its limit.
        for s in [-1.0, 1.0] {
            let twist = Twist::new([30.0 * s, 30.0 * s, 0.0], [0.0, 0.0, 0.3 * s], Axes::World);
            chain.differential_step(&q, &twist, &StepOptions::default(), &mut dq);
            let q2: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
            assert!(chain.out_of_limits(&q2).is_none());
        }
    }

    #[test]
    fn redundant_null_space_moves_toward_mid_range() {
        let catalog = default_catalog();
        let scheme = example_schemes().into_iter().find(|s| s.name == "arm8").unwrap();
        let chain = Chain::build(&catalog, &scheme).unwrap();
        let mid = chain.mid();
        let mut q = chain.home();
        q[0] = chain.joints[0].min + 10.0; // carriage near one end
        let dist = |q: &[f64]| -> f64 { ((q[0] - mid[0]) / 200.0).abs() };
        let before = dist(&q);
        let mut dq = vec![0.0; chain.dof()];
        for _ in 0..50 {
            chain.differential_step(&q, &Twist::new([0.0; 3], [0.0; 3], Axes::World), &StepOptions::default(), &mut dq);
            for (a, b) in q.iter_mut().zip(&dq) {
                *a += b;
            }
        }
        assert!(dist(&q) < before, "{} -> {}", before, dist(&q));
    }
}
