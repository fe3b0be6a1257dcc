//! The tool-FK pass in plain arrays: the running transform, the joint
//! motions about or along its local x, and the constant segments between
//! joints stored in the form that is cheapest to multiply by.
//!
//! Modules bolt together in quarter turns, so almost every constant
//! rotation of a chain is a signed permutation of the axes: multiplying by
//! it only relabels (and negates) columns, with no arithmetic, and the
//! result is bit for bit the full product's.

use nalgebra::{Matrix3, Rotation3, Translation3};

use crate::catalog::JointKind;

use super::pose::Iso;
use super::trig::sin_cos;

/// The six orders of three columns, a `match` apart: indexing the columns
/// by a number made the compiler spill them to memory and stall on the
/// reload, a quarter of the tool FK's time.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Order {
    Abc,
    Acb,
    Bac,
    Bca,
    Cab,
    Cba,
}

impl Order {
    fn new(from: [usize; 3]) -> Option<Order> {
        Some(match from {
            [0, 1, 2] => Order::Abc,
            [0, 2, 1] => Order::Acb,
            [1, 0, 2] => Order::Bac,
            [1, 2, 0] => Order::Bca,
            [2, 0, 1] => Order::Cab,
            [2, 1, 0] => Order::Cba,
            _ => return None,
        })
    }

    #[inline(always)]
    fn pick<T>(self, [a, b, c]: [T; 3]) -> [T; 3] {
        match self {
            Order::Abc => [a, b, c],
            Order::Acb => [a, c, b],
            Order::Bac => [b, a, c],
            Order::Bca => [b, c, a],
            Order::Cab => [c, a, b],
            Order::Cba => [c, b, a],
        }
    }
}

/// How a constant segment rotates.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Turn {
    /// Column k of the product is column `order`[k], its sign bit flipped
    /// by `flip[k]`.
    Axes { order: Order, flip: [u64; 3] },
    /// Any other rotation (a tool's roll-pitch-yaw), by columns.
    General([[f64; 3]; 3]),
}

/// A constant transform between joints (one of [`super::Chain`]'s `segs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Segment {
    shift: [f64; 3],
    turn: Turn,
}

impl Segment {
    pub(crate) fn new(iso: &Iso) -> Segment {
        let m = iso.rotation.matrix();
        let cols: [[f64; 3]; 3] = std::array::from_fn(|k| [m[(0, k)], m[(1, k)], m[(2, k)]]);
        let v = iso.translation.vector;
        Segment { shift: [v.x, v.y, v.z], turn: axes(&cols).unwrap_or(Turn::General(cols)) }
    }
}

/// The signed permutation `cols` is, if it is one (every column a unit
/// axis, exactly).
fn axes(cols: &[[f64; 3]; 3]) -> Option<Turn> {
    let mut from = [0; 3];
    let mut flip = [0; 3];
    for (k, col) in cols.iter().enumerate() {
        let row = col.iter().position(|x| x.abs() == 1.0)?;
        if col.iter().enumerate().any(|(i, x)| i != row && *x != 0.0) {
            return None;
        }
        from[k] = row;
        flip[k] = col[row].to_bits() & SIGN;
    }
    Some(Turn::Axes { order: Order::new(from)?, flip })
}

const SIGN: u64 = 1 << 63;

/// The running transform of a tool-FK pass: rotation columns and origin.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Running {
    pub(crate) cols: [[f64; 3]; 3],
    pub(crate) origin: [f64; 3],
}

impl Running {
    /// The transform of the first segment (the base up to joint 1).
    #[inline]
    pub(crate) fn start(seg: &Segment) -> Running {
        let cols = match &seg.turn {
            Turn::Axes { order, flip } => {
                let axes = order.pick([0, 1, 2]);
                std::array::from_fn(|k| {
                    std::array::from_fn(|i| if i == axes[k] { f64::from_bits(1f64.to_bits() | flip[k]) } else { 0.0 })
                })
            }
            Turn::General(cols) => *cols,
        };
        Running { cols, origin: seg.shift }
    }

    /// `self * seg`.
    #[inline(always)]
    pub(crate) fn then(&mut self, seg: &Segment) {
        let [a, b, c] = self.cols;
        let [x, y, z] = seg.shift;
        for i in 0..3 {
            self.origin[i] += a[i] * x + b[i] * y + c[i] * z;
        }
        match &seg.turn {
            Turn::Axes { order, flip } => {
                let picked = order.pick([a, b, c]);
                for ((col, src), f) in self.cols.iter_mut().zip(picked).zip(flip) {
                    *col = src.map(|v| f64::from_bits(v.to_bits() ^ f));
                }
            }
            Turn::General(m) => {
                for (col, s) in self.cols.iter_mut().zip(m) {
                    *col = std::array::from_fn(|i| a[i] * s[0] + b[i] * s[1] + c[i] * s[2]);
                }
            }
        }
    }

    /// `self * J(v)`: a turn by `v` rad about the local x, or a slide of
    /// `v` mm along it.
    #[inline(always)]
    pub(crate) fn joint(&mut self, kind: JointKind, v: f64) {
        match kind {
            JointKind::Revolute => {
                let (s, c) = sin_cos(v);
                let [_, y, z] = self.cols;
                self.cols[1] = std::array::from_fn(|i| c * y[i] + s * z[i]);
                self.cols[2] = std::array::from_fn(|i| -s * y[i] + c * z[i]);
            }
            JointKind::Prismatic => {
                let x = self.cols[0];
                for (o, a) in self.origin.iter_mut().zip(x) {
                    *o += a * v;
                }
            }
        }
    }

    /// The local x (a joint's axis) in world axes.
    #[inline(always)]
    pub(crate) fn x_axis(&self) -> [f64; 3] {
        self.cols[0]
    }

    pub(crate) fn to_iso(self) -> Iso {
        let [a, b, c] = self.cols;
        let m = Matrix3::new(a[0], b[0], c[0], a[1], b[1], c[1], a[2], b[2], c[2]);
        Iso::from_parts(Translation3::from(self.origin), Rotation3::from_matrix_unchecked(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::pose::{quarter_turns_z, Pose};
    use nalgebra::Vector3;

    #[test]
    fn quarter_turns_are_axes_and_products_match() {
        let quarter = quarter_turns_z(1) * Iso::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
        assert!(matches!(Segment::new(&quarter).turn, Turn::General(_)), "round-off is not an exact axis");
        let exact = quarter_turns_z(1) * Iso::translation(1.0, 2.0, 3.0) * quarter_turns_z(2);
        assert!(matches!(Segment::new(&exact).turn, Turn::Axes { .. }));
        let tilted = Pose { xyz: [5.0, -6.0, 7.0], rpy: [10.0, 20.0, 30.0] }.to_iso();
        let base = Pose { xyz: [1.0, 2.0, 3.0], rpy: [-40.0, 50.0, 60.0] }.to_iso();
        for seg in [exact, tilted, quarter] {
            let mut r = Running::start(&Segment::new(&base));
            r.then(&Segment::new(&seg));
            let want = base * seg;
            assert!((r.to_iso().to_homogeneous() - want.to_homogeneous()).norm() < 1e-12);
        }
        // A signed permutation relabels exactly.
        let mut r = Running::start(&Segment::new(&base));
        r.then(&Segment::new(&exact));
        assert_eq!(r.to_iso().rotation.matrix(), (base * exact).rotation.matrix());
    }
}
