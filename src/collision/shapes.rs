//! Posed primitives in world coordinates (mm): what the catalogue's bodies
//! and the scheme's obstacles become once FK has placed them. Each has a
//! support function (for GJK), a bounding sphere and its lowest point.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::catalog::Shape;
use crate::kinematics::Iso;

/// A convex primitive in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Posed {
    Sphere {
        c: Point3<f64>,
        r: f64,
    },
    /// The set of points within `r` of segment `a`-`b`.
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        r: f64,
    },
    /// A solid circular cylinder with end-face centres `a`, `b`.
    Cylinder {
        a: Point3<f64>,
        b: Point3<f64>,
        r: f64,
    },
    /// An oriented box: centre, axes (columns of `rot`), half extents.
    Box {
        c: Point3<f64>,
        rot: Matrix3<f64>,
        half: Vector3<f64>,
    },
}

impl Posed {
    /// `shape` (in a frame) posed by `iso` (that frame in world coordinates).
    #[inline]
    pub fn new(shape: &Shape, iso: &Iso) -> Posed {
        match shape {
            Shape::Sphere { center, radius } => Posed::Sphere { c: iso * Point3::from(*center), r: *radius },
            Shape::Capsule { from, to, radius } => {
                Posed::Capsule { a: iso * Point3::from(*from), b: iso * Point3::from(*to), r: *radius }
            }
            Shape::Cylinder { from, to, radius } => {
                Posed::Cylinder { a: iso * Point3::from(*from), b: iso * Point3::from(*to), r: *radius }
            }
            Shape::Box { center, size } => Posed::Box {
                c: iso * Point3::from(*center),
                rot: *iso.rotation.matrix(),
                half: Vector3::from(*size) * 0.5,
            },
        }
    }

    /// This shape moved by `iso`.
    #[inline]
    pub fn transformed(&self, iso: &Iso) -> Posed {
        match *self {
            Posed::Sphere { c, r } => Posed::Sphere { c: iso * c, r },
            Posed::Capsule { a, b, r } => Posed::Capsule { a: iso * a, b: iso * b, r },
            Posed::Cylinder { a, b, r } => Posed::Cylinder { a: iso * a, b: iso * b, r },
            Posed::Box { c, rot, half } => Posed::Box { c: iso * c, rot: iso.rotation.matrix() * rot, half },
        }
    }

    /// The point of the shape farthest along `u` (any length, not zero).
    #[inline]
    pub fn support(&self, u: &Vector3<f64>) -> Point3<f64> {
        let core = self.core_support(u);
        match self.margin() {
            0.0 => core,
            r => {
                let n = u.norm();
                if n > 0.0 {
                    core + u * (r / n)
                } else {
                    core
                }
            }
        }
    }

    /// Support of the shape without its rounding radius (the segment of a
    /// capsule, the centre of a sphere).
    #[inline]
    pub fn core_support(&self, u: &Vector3<f64>) -> Point3<f64> {
        match self {
            Posed::Sphere { c, .. } => *c,
            Posed::Capsule { a, b, .. } => {
                if u.dot(&(b - a)) >= 0.0 {
                    *b
                } else {
                    *a
                }
            }
            Posed::Cylinder { a, b, r } => {
                let d = b - a;
                let len2 = d.norm_squared();
                let along = u.dot(&d);
                let end = if along >= 0.0 { *b } else { *a };
                let perp = if len2 > 0.0 { u - d * (along / len2) } else { *u };
                let pn = perp.norm();
                if pn > 1e-12 * u.norm() {
                    end + perp * (*r / pn)
                } else {
                    end
                }
            }
            Posed::Box { c, rot, half } => {
                let mut p = c.coords;
                for i in 0..3 {
                    let e = rot.column(i);
                    let s = if u.dot(&e) >= 0.0 { half[i] } else { -half[i] };
                    p += e * s;
                }
                Point3::from(p)
            }
        }
    }

    /// The rounding radius handled outside GJK.
    #[inline]
    pub fn margin(&self) -> f64 {
        match self {
            Posed::Sphere { r, .. } | Posed::Capsule { r, .. } => *r,
            _ => 0.0,
        }
    }

    /// Whether `p` lies inside the shape, more than `margin` from its
    /// surface.
    #[inline]
    pub fn contains(&self, p: &Point3<f64>, margin: f64) -> bool {
        let inside = |d2: f64, r: f64| r > margin && d2 < (r - margin) * (r - margin);
        match self {
            Posed::Sphere { c, r } => inside((p - c).norm_squared(), *r),
            Posed::Capsule { a, b, r } => {
                let (d, w) = (b - a, p - a);
                let len2 = d.norm_squared();
                let s = if len2 > 0.0 { (w.dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
                inside((w - d * s).norm_squared(), *r)
            }
            Posed::Cylinder { a, b, r } => {
                let (d, w) = (b - a, p - a);
                let (len2, along) = (d.norm_squared(), w.dot(&d));
                let len = len2.sqrt();
                along > margin * len
                    && along < len2 - margin * len
                    && inside(w.norm_squared() - along * along / len2, *r)
            }
            Posed::Box { c, rot, half } => {
                let local = rot.transpose() * (p - c);
                (0..3).all(|i| local[i].abs() < half[i] - margin)
            }
        }
    }

    /// How far from `p` (a point inside) along the unit vector `u` the
    /// shape ends: a witness search's guess, not a bound (0 for the
    /// rounded shapes, whose overlaps GJK's margins handle).
    #[inline]
    pub fn exit(&self, p: &Point3<f64>, u: &Vector3<f64>) -> f64 {
        match self {
            Posed::Sphere { .. } | Posed::Capsule { .. } => 0.0,
            Posed::Cylinder { a, b, r } => {
                let d = b - a;
                let len = d.norm();
                if len <= 0.0 {
                    return 0.0;
                }
                let axis = d / len;
                let w = p - a;
                let (s, c) = (w.dot(&axis), u.dot(&axis));
                // Through an end face, or through the side: where the part
                // of p + t u across the axis reaches the radius.
                let ends = if c > 0.0 {
                    (len - s) / c
                } else if c < 0.0 {
                    -s / c
                } else {
                    f64::INFINITY
                };
                let (wp, up) = (w - axis * s, u - axis * c);
                let (k2, k1, k0) = (up.norm_squared(), wp.dot(&up), wp.norm_squared() - r * r);
                let side = if k2 > 0.0 { (-k1 + (k1 * k1 - k2 * k0).max(0.0).sqrt()) / k2 } else { f64::INFINITY };
                ends.min(side).max(0.0)
            }
            Posed::Box { c, rot, half } => {
                let (local, dir) = (rot.transpose() * (p - c), rot.transpose() * u);
                let mut t = f64::INFINITY;
                for i in 0..3 {
                    if dir[i] != 0.0 {
                        t = t.min((half[i].copysign(dir[i]) - local[i]) / dir[i]);
                    }
                }
                t.max(0.0)
            }
        }
    }

    /// The segment (or point) at the middle of the shape: a capsule's or
    /// cylinder's axis, a sphere's or box's centre.
    #[inline]
    pub fn spine(&self) -> (Point3<f64>, Point3<f64>) {
        match self {
            Posed::Sphere { c, .. } | Posed::Box { c, .. } => (*c, *c),
            Posed::Capsule { a, b, .. } | Posed::Cylinder { a, b, .. } => (*a, *b),
        }
    }

    /// A point inside the shape (its centre).
    #[inline]
    pub fn centre(&self) -> Point3<f64> {
        match self {
            Posed::Sphere { c, .. } | Posed::Box { c, .. } => *c,
            Posed::Capsule { a, b, .. } | Posed::Cylinder { a, b, .. } => nalgebra::center(a, b),
        }
    }

    /// The lowest z of the shape (exact).
    #[inline]
    pub fn min_z(&self) -> f64 {
        match self {
            Posed::Sphere { c, r } => c.z - r,
            Posed::Capsule { a, b, r } => a.z.min(b.z) - r,
            Posed::Cylinder { a, b, r } => {
                let d = b - a;
                let len2 = d.norm_squared();
                let cos2 = if len2 > 0.0 { d.z * d.z / len2 } else { 1.0 };
                a.z.min(b.z) - r * (1.0 - cos2).max(0.0).sqrt()
            }
            Posed::Box { c, rot, half } => {
                c.z - (rot[(2, 0)].abs() * half.x + rot[(2, 1)].abs() * half.y + rot[(2, 2)].abs() * half.z)
            }
        }
    }

    /// The lowest point of the shape (one of them when several are lowest).
    pub fn lowest_point(&self) -> Point3<f64> {
        self.support(&Vector3::new(0.0, 0.0, -1.0))
    }

    /// Directions worth testing for the depth of an overlap: the box's
    /// face normals, the axis of a cylinder or capsule.
    pub fn axes(&self, out: &mut [Vector3<f64>; 3]) -> usize {
        match self {
            Posed::Sphere { .. } => 0,
            Posed::Capsule { a, b, .. } | Posed::Cylinder { a, b, .. } => {
                let d = b - a;
                let n = d.norm();
                if n > 0.0 {
                    out[0] = d / n;
                    1
                } else {
                    0
                }
            }
            Posed::Box { rot, .. } => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = rot.column(i).into_owned();
                }
                3
            }
        }
    }
}

/// Bounding sphere of `shape` in its own frame: (centre, radius).
pub fn local_bound(shape: &Shape) -> (Point3<f64>, f64) {
    match shape {
        Shape::Sphere { center, radius } => (Point3::from(*center), *radius),
        Shape::Capsule { from, to, radius } => {
            let (a, b) = (Point3::from(*from), Point3::from(*to));
            (nalgebra::center(&a, &b), 0.5 * (b - a).norm() + radius)
        }
        Shape::Cylinder { from, to, radius } => {
            let (a, b) = (Point3::from(*from), Point3::from(*to));
            let h = 0.5 * (b - a).norm();
            (nalgebra::center(&a, &b), (h * h + radius * radius).sqrt())
        }
        Shape::Box { center, size } => (Point3::from(*center), 0.5 * Vector3::from(*size).norm()),
    }
}

/// The smallest sphere around spheres `(c, r)` found by growing one
/// (Ritter-style; within a few percent of optimal, always enclosing).
pub fn enclosing_sphere(spheres: &[(Point3<f64>, f64)]) -> (Point3<f64>, f64) {
    let Some(&(mut c, mut r)) = spheres.first() else {
        return (Point3::origin(), 0.0);
    };
    for &(p, pr) in &spheres[1..] {
        let d = (p - c).norm();
        if d + pr <= r {
            continue;
        }
        if d + r <= pr {
            c = p;
            r = pr;
            continue;
        }
        let nr = 0.5 * (d + r + pr);
        c += (p - c) * ((nr - r) / d);
        r = nr;
    }
    // Round-off guard: make sure every input is inside.
    for &(p, pr) in spheres {
        r = r.max((p - c).norm() + pr);
    }
    (c, r)
}

/// A shape's half widths along unit vectors: its support along `u` lies
/// `along(u)` beyond its centre, so two shapes are at least the centres'
/// spread along `u` less both half widths apart. Set up once per shape for
/// the many directions of a separating-axis search.
#[derive(Debug, Clone, Copy)]
pub struct Widths {
    /// Half extents as vectors: a box's three edges, a capsule's or
    /// cylinder's half axis.
    v: [Vector3<f64>; 3],
    /// A cylinder's unit axis and radius (its disc's half width).
    axis: Vector3<f64>,
    radial: f64,
    /// A rounding radius (sphere, capsule).
    round: f64,
}

impl Widths {
    pub fn of(p: &Posed) -> Widths {
        let zero = Vector3::zeros();
        let w = Widths { v: [zero; 3], axis: zero, radial: 0.0, round: 0.0 };
        match p {
            Posed::Sphere { r, .. } => Widths { round: *r, ..w },
            Posed::Capsule { a, b, r } => Widths { v: [(b - a) * 0.5, zero, zero], round: *r, ..w },
            Posed::Cylinder { a, b, r } => {
                let d = b - a;
                let len = d.norm();
                // A zero-length cylinder supports like a sphere (`core_support`).
                if len > 0.0 {
                    Widths { v: [d * 0.5, zero, zero], axis: d / len, radial: *r, ..w }
                } else {
                    Widths { round: *r, ..w }
                }
            }
            Posed::Box { rot, half, .. } => {
                Widths { v: [rot.column(0) * half.x, rot.column(1) * half.y, rot.column(2) * half.z], ..w }
            }
        }
    }

    /// The half width along the unit vector `u`.
    #[inline]
    pub fn along(&self, u: &Vector3<f64>) -> f64 {
        let mut w = self.v[0].dot(u).abs() + self.v[1].dot(u).abs() + self.v[2].dot(u).abs() + self.round;
        if self.radial > 0.0 {
            let c = self.axis.dot(u);
            w += self.radial * (1.0 - c * c).max(0.0).sqrt();
        }
        w
    }

    /// [`Widths::along`] of `u / len` times `len` up to round-off, for any
    /// `u` of length `len` and squared length `n2`, without a division;
    /// and how far round-off of a cylinder's disc may move it.
    #[inline]
    pub fn along_scaled(&self, u: &Vector3<f64>, len: f64, n2: f64) -> (f64, f64) {
        let mut w = self.v[0].dot(u).abs() + self.v[1].dot(u).abs() + self.v[2].dot(u).abs() + self.round * len;
        // The disc's term is a square root near 0 for an axis almost along
        // the cylinder's: round-off of 1 - c * c moves it by up to
        // radial * 1e-8, far more than the rest.
        let mut slack = 0.0;
        if self.radial > 0.0 {
            let c = self.axis.dot(u);
            w += self.radial * (n2 - c * c).max(0.0).sqrt();
            slack = self.radial * len * 1e-6;
        }
        (w, slack)
    }
}
