//! Rigid transforms and the user's pose notation `x y z rx ry rz`
//! (mm, deg; R = Rz(rz) Ry(ry) Rx(rx)).

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// A rigid transform with an explicit rotation matrix (cheap to compose).
pub type Iso = IsometryMatrix3<f64>;

/// A pose as the user sees it: position in mm, roll-pitch-yaw in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
}

impl Pose {
    pub fn from_iso(iso: &Iso) -> Pose {
        let (r, p, y) = iso.rotation.euler_angles();
        let t = iso.translation.vector;
        Pose { xyz: [t.x, t.y, t.z], rpy: [r.to_degrees(), p.to_degrees(), y.to_degrees()] }
    }

    pub fn to_iso(&self) -> Iso {
        Iso::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            Rotation3::from_euler_angles(self.rpy[0].to_radians(), self.rpy[1].to_radians(), self.rpy[2].to_radians()),
        )
    }

    /// Parses `x y z rx ry rz` (spaces or commas): positions within
    /// ±[`MAX_POSITION`] mm, angles within ±[`MAX_ANGLE`] deg.
    pub fn parse(text: &str) -> Result<Pose, String> {
        let v = parse_numbers(text)?;
        if v.len() != 6 {
            return Err(format!("a pose has 6 numbers `x y z rx ry rz` (mm, deg), found {}", v.len()));
        }
        for (k, x) in v.iter().enumerate() {
            let (limit, unit) = if k < 3 { (MAX_POSITION, "mm") } else { (MAX_ANGLE, "deg") };
            if x.abs() > limit {
                let name = ["x", "y", "z", "rx", "ry", "rz"][k];
                return Err(format!("{name} = {x} {unit} is out of range: give {name} in -{limit}..{limit} {unit}"));
            }
        }
        Ok(Pose { xyz: [v[0], v[1], v[2]], rpy: [v[3], v[4], v[5]] })
    }
}

impl std::fmt::Display for Pose {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = [self.xyz[0], self.xyz[1], self.xyz[2], self.rpy[0], self.rpy[1], self.rpy[2]];
        let s: Vec<String> = v.iter().map(|x| fmt_num(*x)).collect();
        write!(f, "{}", s.join(" "))
    }
}

/// Formats a value with 3 decimals and no negative zero.
pub fn fmt_num(x: f64) -> String {
    let s = format!("{x:.3}");
    if s == "-0.000" {
        "0.000".into()
    } else {
        s
    }
}

/// Largest position (mm) of a pose typed by the user: 10 m.
pub const MAX_POSITION: f64 = 10_000.0;

/// Largest rotation angle (deg) of a pose typed by the user.
pub const MAX_ANGLE: f64 = 360.0;

/// Largest magnitude of any number typed by the user (mm, deg): beyond
/// every joint limit, pose and view, so NaN, inf and 1e308 never reach
/// the kinematics.
pub const MAX_NUMBER: f64 = 1_000_000.0;

/// Parses a list of numbers separated by spaces and/or commas, each finite
/// and within ±[`MAX_NUMBER`].
pub fn parse_numbers(text: &str) -> Result<Vec<f64>, String> {
    text.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() && v.abs() <= MAX_NUMBER => Ok(v),
            Ok(_) => Err(format!("`{t}` is out of range: numbers are finite, within -{MAX_NUMBER}..{MAX_NUMBER}")),
            Err(_) => Err(format!("`{t}` is not a number")),
        })
        .collect()
}

/// The full pose record used by `--format json`.
#[derive(Debug, Clone, Serialize)]
pub struct PoseJson {
    /// mm
    #[serde(rename = "position_mm")]
    pub position: [f64; 3],
    /// roll, pitch, yaw about fixed x, y, z (deg)
    #[serde(rename = "rpy_deg")]
    pub rpy: [f64; 3],
    /// w, x, y, z
    pub quaternion: [f64; 4],
    /// row-major 3x3 rotation
    pub matrix: [[f64; 3]; 3],
}

impl PoseJson {
    pub fn from_iso(iso: &Iso) -> PoseJson {
        let p = Pose::from_iso(iso);
        let q = UnitQuaternion::from_rotation_matrix(&iso.rotation);
        let m: &Matrix3<f64> = iso.rotation.matrix();
        PoseJson {
            position: p.xyz.map(clean),
            rpy: p.rpy.map(clean),
            quaternion: [q.w, q.i, q.j, q.k].map(clean),
            matrix: [0, 1, 2].map(|r| [0, 1, 2].map(|c| clean(m[(r, c)]))),
        }
    }
}

/// Rounds away floating noise (below 1e-9) so printed values read cleanly:
/// 12.000000000000002 deg/s prints as 12.
pub fn clean(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// The frame of a face: origin, z = normal, x = reference direction.
pub fn face_frame(origin: [f64; 3], normal: [f64; 3], x: [f64; 3]) -> Iso {
    let z = Vector3::from(normal).normalize();
    let x = Vector3::from(x);
    let x = (x - z * z.dot(&x)).normalize();
    let y = z.cross(&x);
    let r = Matrix3::from_columns(&[x, y, z]);
    Iso::from_parts(Translation3::from(Vector3::from(origin)), Rotation3::from_matrix_unchecked(r))
}

/// A frame with origin `point` whose x axis is `axis` (the joint frame).
pub fn axis_frame(point: [f64; 3], axis: [f64; 3]) -> Iso {
    let x = Vector3::from(axis).normalize();
    // Any vector not parallel to x completes the frame.
    let helper = if x.z.abs() < 0.9 { Vector3::z() } else { Vector3::y() };
    let y = helper.cross(&x).normalize();
    let z = x.cross(&y);
    Iso::from_parts(
        Translation3::from(Vector3::from(point)),
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])),
    )
}

/// Rotation about z by `quarter` quarter turns, exact.
pub fn quarter_turns_z(quarter: u8) -> Iso {
    let (s, c) = match quarter % 4 {
        0 => (0.0, 1.0),
        1 => (1.0, 0.0),
        2 => (0.0, -1.0),
        _ => (-1.0, 0.0),
    };
    let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    Iso::from_parts(Translation3::identity(), Rotation3::from_matrix_unchecked(r))
}

/// `m * Rx(angle)` computed in place: only two rotation columns change.
#[inline]
pub fn post_rotate_x(m: &mut Iso, s: f64, c: f64) {
    let r = m.rotation.matrix_mut_unchecked();
    for row in 0..3 {
        let a = r[(row, 1)];
        let b = r[(row, 2)];
        r[(row, 1)] = c * a + s * b;
        r[(row, 2)] = -s * a + c * b;
    }
}

/// `m * Tx(d)` computed in place.
#[inline]
pub fn post_translate_x(m: &mut Iso, d: f64) {
    let col = m.rotation.matrix().column(0).into_owned();
    m.translation.vector += col * d;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_finite_and_bounded() {
        assert_eq!(parse_numbers("1, -2.5 3e2").unwrap(), vec![1.0, -2.5, 300.0]);
        for bad in ["NaN", "inf", "-inf", "1e308", "1000001"] {
            let e = parse_numbers(bad).unwrap_err();
            assert!(e.contains("-1000000..1000000"), "{bad}: {e}");
        }
        assert!(Pose::parse("10001 0 0 0 0 0").unwrap_err().contains("-10000..10000 mm"));
        assert!(Pose::parse("0 0 0 0 361 0").unwrap_err().contains("-360..360 deg"));
        assert!(Pose::parse("300 0 200 180 0 -90").is_ok());
    }

    #[test]
    fn rpy_round_trip() {
        let p = Pose { xyz: [1.0, 2.0, 3.0], rpy: [10.0, -20.0, 30.0] };
        let q = Pose::from_iso(&p.to_iso());
        for i in 0..3 {
            assert!((p.xyz[i] - q.xyz[i]).abs() < 1e-9);
            assert!((p.rpy[i] - q.rpy[i]).abs() < 1e-9);
        }
    }

    #[test]
    fn rpy_is_fixed_axes_xyz() {
        // R = Rz(90) Ry(0) Rx(90): x stays mapped to y, z to x.
        let iso = Pose { xyz: [0.0; 3], rpy: [90.0, 0.0, 90.0] }.to_iso();
        let x = iso.rotation * Vector3::x();
        let z = iso.rotation * Vector3::z();
        assert!((x - Vector3::y()).norm() < 1e-12);
        assert!((z - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn in_place_joint_ops_match_composition() {
        let base = Pose { xyz: [5.0, 6.0, 7.0], rpy: [12.0, 34.0, 56.0] }.to_iso();
        let a = 0.7f64;
        let mut m = base;
        post_rotate_x(&mut m, a.sin(), a.cos());
        let expect = base * Iso::rotation(Vector3::x() * a);
        assert!((m.to_homogeneous() - expect.to_homogeneous()).norm() < 1e-12);
        let mut m = base;
        post_translate_x(&mut m, 3.0);
        let expect = base * Iso::translation(3.0, 0.0, 0.0);
        assert!((m.to_homogeneous() - expect.to_homogeneous()).norm() < 1e-12);
    }
}
