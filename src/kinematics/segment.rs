//! The tool-FK pass: the running transform, the joint motions about or
//! along its local x, and the constant segments between joints, multiplied
//! in nalgebra's order so the bits are the same.

use nalgebra::{Matrix3, Rotation3, Translation3};
use wide::f64x4;

use crate::catalog::JointKind;

use super::pose::Iso;
use super::trig::sin_cos4;

/// A constant transform between joints (one of [`super::Chain`]'s `segs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Segment {
    shift: [f64; 3],
    /// The rotation by columns.
    turn: [[f64; 3]; 3],
}

impl Segment {
    pub(crate) fn new(iso: &Iso) -> Segment {
        let m = iso.rotation.matrix();
        let cols: [[f64; 3]; 3] = std::array::from_fn(|k| [m[(0, k)], m[(1, k)], m[(2, k)]]);
        let v = iso.translation.vector;
        Segment { shift: [v.x, v.y, v.z], turn: cols }
    }
}

/// The running transform of a tool-FK pass: rotation columns and origin,
/// each one four-wide register (the fourth lane is unused). One lane per
/// row does the same operations in the same order as the scalar product,
/// so the bits are nalgebra's, in about half the instructions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Running {
    cols: [f64x4; 3],
    origin: f64x4,
}

/// A 3-vector in the first three lanes.
#[inline(always)]
fn lanes(v: [f64; 3]) -> f64x4 {
    f64x4::new([v[0], v[1], v[2], 0.0])
}

/// The first three lanes.
#[inline(always)]
fn first3(v: f64x4) -> [f64; 3] {
    let [x, y, z, _] = v.to_array();
    [x, y, z]
}

impl Running {
    /// The transform of the first segment (the base up to joint 1).
    #[inline]
    pub(crate) fn start(seg: &Segment) -> Running {
        Running { cols: seg.turn.map(lanes), origin: lanes(seg.shift) }
    }

    /// `self * seg`.
    #[inline(always)]
    pub(crate) fn then(&mut self, seg: &Segment) {
        let [a, b, c] = self.cols;
        let [x, y, z] = seg.shift.map(f64x4::splat);
        self.origin += a * x + b * y + c * z;
        // Column by column in nalgebra's order (a x0 + b x1) + c x2: the
        // same bits, signed zeros included (they decide whether a yaw
        // prints as 180 or -180, so relabelling the columns of a quarter
        // turn instead changed printed poses).
        for (col, m) in self.cols.iter_mut().zip(&seg.turn) {
            let [m0, m1, m2] = m.map(f64x4::splat);
            *col = a * m0 + b * m1 + c * m2;
        }
    }

    /// `self * J(v)`: a turn by `v` rad about the local x (whose sine and
    /// cosine are `sc`), or a slide of `v` mm along it.
    #[inline(always)]
    pub(crate) fn joint(&mut self, kind: JointKind, v: f64, (s, c): (f64, f64)) {
        match kind {
            JointKind::Revolute => {
                let (s, c) = (f64x4::splat(s), f64x4::splat(c));
                let [_, y, z] = self.cols;
                self.cols[1] = c * y + s * z;
                self.cols[2] = -s * y + c * z;
            }
            JointKind::Prismatic => self.origin += self.cols[0] * f64x4::splat(v),
        }
    }

    /// The local x (a joint's axis) in world axes.
    #[inline(always)]
    pub(crate) fn x_axis(&self) -> [f64; 3] {
        first3(self.cols[0])
    }

    /// The origin (a point on the next joint's axis) in world axes.
    #[inline(always)]
    pub(crate) fn origin(&self) -> [f64; 3] {
        first3(self.origin)
    }

    pub(crate) fn to_iso(self) -> Iso {
        let [a, b, c] = self.cols.map(first3);
        let m = Matrix3::new(a[0], b[0], c[0], a[1], b[1], c[1], a[2], b[2], c[2]);
        Iso::from_parts(Translation3::from(self.origin()), Rotation3::from_matrix_unchecked(m))
    }
}

/// The tool-FK pass over `path` = segs[0] J(q0) segs[1] ... segs[n], with
/// `visit` called before each joint moves (the Jacobian reads the axis
/// there). Sines and cosines are taken four joints at a time, in one
/// kernel's worth of vector operations.
#[inline(always)]
pub(crate) fn walk(path: &[Segment], kinds: &[JointKind], q: &[f64], mut visit: impl FnMut(&Running)) -> Running {
    let (first, rest) = path.split_first().expect("a chain has a segment");
    let mut t = Running::start(first);
    for ((kinds, q), rest) in kinds.chunks(4).zip(q.chunks(4)).zip(rest.chunks(4)) {
        let mut x = [0.0; 4];
        x[..q.len()].copy_from_slice(q);
        let (s, c) = sin_cos4(x);
        for (k, (kind, seg)) in kinds.iter().zip(rest).enumerate() {
            visit(&t);
            t.joint(*kind, q[k], (s[k], c[k]));
            t.then(seg);
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::pose::{quarter_turns_z, Pose};

    #[test]
    fn products_match_nalgebra_bit_for_bit() {
        let quarter = quarter_turns_z(1) * Iso::translation(1.0, 2.0, 3.0) * quarter_turns_z(2);
        let tilted = Pose { xyz: [5.0, -6.0, 7.0], rpy: [10.0, 20.0, 30.0] }.to_iso();
        let base = Pose { xyz: [1.0, 2.0, 3.0], rpy: [-40.0, 50.0, 60.0] }.to_iso();
        for start in [base, quarter] {
            for seg in [quarter, tilted] {
                let mut r = Running::start(&Segment::new(&start));
                r.then(&Segment::new(&seg));
                let (got, want) = (r.to_iso(), start * seg);
                let bits = |m: &Iso| m.to_homogeneous().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want));
            }
        }
    }
}
