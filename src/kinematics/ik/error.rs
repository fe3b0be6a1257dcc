//! The pose error a solve minimises and reports: translation in mm and the
//! rotation vector in rad, over a mask's components.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::mask::{Axes, Mask};
use crate::kinematics::pose::Iso;

/// The rotation vector (axis x angle, |angle| <= pi) of rotation matrix `r`.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let s = v.norm();
    if c > 0.0 && s < 1e-3 {
        // theta / sin(theta) by its series (asin(s) / s, exact to a double
        // for s < 1e-3): most of a solve's errors are this small, and atan2
        // was a tenth of its time.
        let s2 = s * s;
        return v * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0)));
    }
    let theta = s.atan2(c);
    if c > -0.9 {
        return v * (theta / s);
    }
    // Near a half turn sin(theta) loses the axis; read it off the
    // symmetric part (R + R^T)/2 - cI = (1 - c) a a^T.
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let k = (0..3).max_by(|i, j| b[(*i, *i)].total_cmp(&b[(*j, *j)])).unwrap_or(0);
    let mut a = b.column(k).into_owned();
    let n = a.norm();
    if n < 1e-300 {
        return Vector3::zeros();
    }
    a /= n;
    if a.dot(&v) < 0.0 {
        a = -a;
    }
    a * theta
}

/// Position (mm) and orientation (rad) error of pose `t` against `target`,
/// over the components of `mask`.
pub fn pose_error(t: &Iso, target: &Iso, mask: &Mask) -> (f64, f64) {
    let r = masked_error(t, target, mask);
    (Vector3::new(r[0], r[1], r[2]).norm(), Vector3::new(r[3], r[4], r[5]).norm())
}

/// Target minus current: (translation mm; rotation vector rad), in the
/// mask's axes, unselected components zeroed.
#[inline]
pub(super) fn masked_error(t: &Iso, target: &Iso, mask: &Mask) -> Vector6<f64> {
    let mut dp = target.translation.vector - t.translation.vector;
    let mut w = rotation_log(&(target.rotation.matrix() * t.rotation.matrix().transpose()));
    if mask.axes == Axes::Tool {
        let rt = target.rotation.matrix().transpose();
        dp = rt * dp;
        w = rt * w;
    }
    let mut e = Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z);
    for (k, on) in mask.components.iter().enumerate() {
        if !on {
            e[k] = 0.0;
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn log_handles_small_and_half_turns() {
        for (axis, angle) in [
            (Vector3::new(1.0, 2.0, 3.0).normalize(), 1e-9),
            (Vector3::new(1.0, 2.0, 3.0).normalize(), 1.0),
            (Vector3::new(-1.0, 0.5, 0.2).normalize(), 3.0),
            (Vector3::new(0.0, 0.0, 1.0), std::f64::consts::PI),
            (Vector3::new(0.3, -0.9, 0.1).normalize(), std::f64::consts::PI - 1e-7),
        ] {
            let r = Rotation3::from_scaled_axis(axis * angle);
            let w = rotation_log(r.matrix());
            let back = Rotation3::from_scaled_axis(w);
            assert!((back.matrix() - r.matrix()).norm() < 1e-9, "{axis} {angle}");
            assert!((w.norm() - angle).abs() < 1e-9);
        }
        // Either side of the series' bound: the angle to a few ulps.
        for angle in [1e-8, 3e-4, 0.99e-3, 1.01e-3, 0.1] {
            let axis = Vector3::new(0.2, -0.5, 0.8).normalize();
            let w = rotation_log(Rotation3::from_scaled_axis(axis * angle).matrix());
            assert!((w - axis * angle).norm() <= 1e-15 * angle, "{angle}: {w}");
        }
    }
}
