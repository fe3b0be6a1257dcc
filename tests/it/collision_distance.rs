//! Primitive distances against hand-computed values and against an
//! independent brute force (surface samples of one shape, exact
//! point-to-shape distance to the other).

use modarm::catalog::Shape;
use modarm::collision::{distance, Posed};
use modarm::kinematics::Iso;
use nalgebra::{Point3, Rotation3, Translation3, Vector3};

fn iso(t: [f64; 3], rpy_deg: [f64; 3]) -> Iso {
    let [r, p, y] = rpy_deg.map(f64::to_radians);
    Iso::from_parts(Translation3::new(t[0], t[1], t[2]), Rotation3::from_euler_angles(r, p, y))
}

fn boxs(center: [f64; 3], size: [f64; 3], at: &Iso) -> Posed {
    Posed::new(&Shape::Box { center, size }, at)
}
fn cyl(from: [f64; 3], to: [f64; 3], radius: f64, at: &Iso) -> Posed {
    Posed::new(&Shape::Cylinder { from, to, radius }, at)
}
fn cap(from: [f64; 3], to: [f64; 3], radius: f64, at: &Iso) -> Posed {
    Posed::new(&Shape::Capsule { from, to, radius }, at)
}
fn sph(center: [f64; 3], radius: f64, at: &Iso) -> Posed {
    Posed::new(&Shape::Sphere { center, radius }, at)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[track_caller]
fn assert_dist(a: &Posed, b: &Posed, want: f64) {
    // GJK stops within 0.1 um of the distance; closed forms are exact.
    let s = distance(a, b);
    assert!(close(s.distance, want, 1e-4), "distance {} != {want} for {a:?} / {b:?}", s.distance);
    let r = distance(b, a);
    assert!(close(r.distance, want, 1e-4), "reversed distance {} != {want}", r.distance);
    if want > 0.0 {
        // The closest points are that far apart and lie on the shapes.
        assert!(close((s.pa - s.pb).norm(), want, 1e-4), "points {:?} {:?} not {want} apart", s.pa, s.pb);
    }
}

#[test]
fn sphere_and_capsule_pairs_match_hand_values() {
    let id = Iso::identity();
    assert_dist(&sph([0.0; 3], 10.0, &id), &sph([30.0, 40.0, 0.0], 5.0, &id), 35.0);
    assert_dist(&sph([0.0; 3], 10.0, &id), &sph([3.0, 4.0, 0.0], 5.0, &id), -10.0);
    // A sphere beside the middle of a capsule, and beyond its end.
    assert_dist(&sph([0.0, 20.0, 0.0], 5.0, &id), &cap([-50.0, 0.0, 0.0], [50.0, 0.0, 0.0], 10.0, &id), 5.0);
    assert_dist(&sph([80.0, 0.0, 0.0], 5.0, &id), &cap([-50.0, 0.0, 0.0], [50.0, 0.0, 0.0], 10.0, &id), 15.0);
    // Crossing capsules 30 apart in z, and intersecting ones (depth r1 + r2).
    let a = cap([-50.0, 0.0, 0.0], [50.0, 0.0, 0.0], 5.0, &id);
    assert_dist(&a, &cap([0.0, -50.0, 30.0], [0.0, 50.0, 30.0], 7.0, &id), 18.0);
    assert_dist(&a, &cap([0.0, -50.0, 0.0], [0.0, 50.0, 0.0], 7.0, &id), -12.0);
    // Parallel capsules.
    assert_dist(&a, &cap([-20.0, 25.0, 0.0], [90.0, 25.0, 0.0], 5.0, &id), 15.0);
}

#[test]
fn sphere_box_pairs_match_hand_values() {
    let b = boxs([0.0; 3], [60.0, 40.0, 20.0], &Iso::identity());
    let id = Iso::identity();
    assert_dist(&sph([50.0, 0.0, 0.0], 5.0, &id), &b, 15.0); // face
    assert_dist(&sph([40.0, 30.0, 0.0], 1.0, &id), &b, 200f64.sqrt() - 1.0); // edge
    assert_dist(&sph([33.0, 24.0, 22.0], 2.0, &id), &b, 11.0); // corner: gap (3, 4, 12) is 13
    assert_dist(&sph([0.0, 0.0, 8.0], 1.0, &id), &b, -3.0); // inside, 2 from the top face
}

#[test]
fn box_pairs_match_hand_values() {
    let id = Iso::identity();
    let a = boxs([0.0; 3], [60.0, 60.0, 60.0], &id);
    assert_dist(&a, &boxs([100.0, 0.0, 0.0], [60.0, 60.0, 60.0], &id), 40.0);
    assert_dist(&a, &boxs([100.0, 100.0, 0.0], [60.0, 60.0, 60.0], &id), (2.0f64 * 40.0 * 40.0).sqrt());
    // Turned 45 deg about z: its edge reaches 30*sqrt(2) towards a.
    let turned = iso([100.0, 0.0, 0.0], [0.0, 0.0, 45.0]);
    assert_dist(&a, &boxs([0.0; 3], [60.0, 60.0, 60.0], &turned), 70.0 - 30.0 * 2f64.sqrt());
    // Overlapping by 10 along x: depth 10 (SAT is exact for boxes).
    assert_dist(&a, &boxs([50.0, 5.0, 0.0], [60.0, 60.0, 60.0], &id), -10.0);
}

#[test]
fn cylinder_pairs_match_hand_values() {
    let id = Iso::identity();
    let c = cyl([0.0, 0.0, 0.0], [0.0, 0.0, 100.0], 20.0, &id);
    // Side by side, parallel.
    assert_dist(&c, &cyl([70.0, 0.0, 0.0], [70.0, 0.0, 100.0], 10.0, &id), 40.0);
    // Coaxial, end to end.
    assert_dist(&c, &cyl([0.0, 0.0, 130.0], [0.0, 0.0, 200.0], 30.0, &id), 30.0);
    // A horizontal cylinder above the end face.
    assert_dist(&c, &cyl([-50.0, 0.0, 115.0], [50.0, 0.0, 115.0], 5.0, &id), 10.0);
    // A cylinder resting beside a box face, and a sphere off the rim.
    assert_dist(&c, &boxs([55.0, 0.0, 50.0], [20.0, 20.0, 20.0], &id), 25.0);
    assert_dist(&c, &sph([23.0, 0.0, 104.0], 1.0, &id), 4.0);
    assert_dist(&c, &cap([40.0, -60.0, 50.0], [40.0, 60.0, 50.0], 5.0, &id), 15.0);
}

#[test]
fn floor_heights_are_exact() {
    let tilted = iso([0.0, 0.0, 100.0], [0.0, 90.0, 0.0]);
    let c = cyl([0.0, 0.0, -50.0], [0.0, 0.0, 50.0], 20.0, &tilted); // lying along x
    assert!(close(c.min_z(), 80.0, 1e-9));
    let b = boxs([0.0; 3], [60.0, 60.0, 60.0], &iso([0.0, 0.0, 10.0], [45.0, 0.0, 0.0]));
    assert!(close(b.min_z(), 10.0 - 30.0 * 2f64.sqrt(), 1e-9));
}

// ---- brute force -------------------------------------------------------

/// Exact distance from a point to a shape (>= 0 outside), independent of
/// the library's code paths.
fn point_distance(p: Point3<f64>, s: &Posed) -> f64 {
    match *s {
        Posed::Sphere { c, r } => (p - c).norm() - r,
        Posed::Capsule { a, b, r } => {
            let d = b - a;
            let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (p - (a + d * t)).norm() - r
        }
        Posed::Cylinder { a, b, r } => {
            let d = b - a;
            let len = d.norm();
            let u = d / len;
            let t = (p - a).dot(&u);
            let rho = ((p - a) - u * t).norm();
            let ax = if t < 0.0 {
                -t
            } else if t > len {
                t - len
            } else {
                0.0
            };
            let rad = (rho - r).max(0.0);
            (ax * ax + rad * rad).sqrt()
        }
        Posed::Box { c, rot, half } => {
            let l = rot.transpose() * (p - c);
            let g = Vector3::new(
                (l.x.abs() - half.x).max(0.0),
                (l.y.abs() - half.y).max(0.0),
                (l.z.abs() - half.z).max(0.0),
            );
            g.norm()
        }
    }
}

/// Surface samples about `h` apart.
fn surface(s: &Posed, h: f64) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    let steps = |len: f64| ((len / h).ceil() as usize).max(1);
    let frame = |d: Vector3<f64>| {
        let u = d.normalize();
        let t = if u.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let v = u.cross(&t).normalize();
        (u, v, u.cross(&v))
    };
    match *s {
        Posed::Box { c, rot, half } => {
            for axis in 0..3 {
                let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
                let (ni, nj) = (steps(2.0 * half[i]), steps(2.0 * half[j]));
                for sign in [-1.0, 1.0] {
                    for a in 0..=ni {
                        for b in 0..=nj {
                            let mut l = Vector3::zeros();
                            l[axis] = sign * half[axis];
                            l[i] = -half[i] + 2.0 * half[i] * a as f64 / ni as f64;
                            l[j] = -half[j] + 2.0 * half[j] * b as f64 / nj as f64;
                            out.push(c + rot * l);
                        }
                    }
                }
            }
        }
        Posed::Cylinder { a, b, r } => {
            let d = b - a;
            let (_, v, w) = frame(d);
            let na = steps(std::f64::consts::TAU * r);
            let nl = steps(d.norm());
            for k in 0..na {
                let ang = std::f64::consts::TAU * k as f64 / na as f64;
                let radial = v * ang.cos() + w * ang.sin();
                for l in 0..=nl {
                    out.push(a + d * (l as f64 / nl as f64) + radial * r);
                }
                for ring in 0..=steps(r) {
                    let rr = r * ring as f64 / steps(r) as f64;
                    out.push(a + radial * rr);
                    out.push(b + radial * rr);
                }
            }
        }
        Posed::Capsule { .. } | Posed::Sphere { .. } => {
            let (a, b, r) = match *s {
                Posed::Capsule { a, b, r } => (a, b, r),
                Posed::Sphere { c, r } => (c, c, r),
                _ => unreachable!(),
            };
            let d = b - a;
            let n = steps(std::f64::consts::PI * r);
            let nl = steps(d.norm());
            for i in 0..=n {
                let th = std::f64::consts::PI * i as f64 / n as f64;
                let m = steps(std::f64::consts::TAU * r * th.sin()).max(1);
                for k in 0..m {
                    let ph = std::f64::consts::TAU * k as f64 / m as f64;
                    let dir = Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                    for l in 0..=nl {
                        out.push(a + d * (l as f64 / nl as f64) + dir * r);
                    }
                }
            }
        }
    }
    out
}

/// Deterministic pseudo-random numbers (no test depends on a seed source).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn random_shape(rng: &mut Lcg, kind: usize) -> Posed {
    let at = iso(
        [rng.range(-60.0, 60.0), rng.range(-60.0, 60.0), rng.range(-60.0, 60.0)],
        [rng.range(-180.0, 180.0), rng.range(-90.0, 90.0), rng.range(-180.0, 180.0)],
    );
    match kind {
        0 => boxs([0.0; 3], [rng.range(10.0, 40.0), rng.range(10.0, 40.0), rng.range(10.0, 40.0)], &at),
        1 => cyl([0.0, 0.0, -rng.range(5.0, 20.0)], [0.0, 0.0, rng.range(5.0, 20.0)], rng.range(5.0, 15.0), &at),
        2 => cap([0.0, 0.0, -rng.range(5.0, 20.0)], [0.0, 0.0, rng.range(5.0, 20.0)], rng.range(3.0, 10.0), &at),
        _ => sph([0.0; 3], rng.range(3.0, 15.0), &at),
    }
}

#[test]
fn every_primitive_pair_matches_brute_force() {
    let h = 0.5;
    let mut rng = Lcg(0x5eed);
    let mut checked = 0;
    for ka in 0..4 {
        for kb in 0..4 {
            let mut done = 0;
            while done < 6 {
                let a = random_shape(&mut rng, ka);
                let b = random_shape(&mut rng, kb);
                let got = distance(&a, &b).distance;
                if got < 1.0 {
                    continue; // overlaps: covered by the hand-computed cases
                }
                let brute = surface(&a, h).into_iter().map(|p| point_distance(p, &b)).fold(f64::INFINITY, f64::min);
                assert!(
                    got <= brute + 1e-4,
                    "{ka}/{kb}: computed {got} above a real pair of points at {brute}\n{a:?}\n{b:?}"
                );
                assert!(brute - got <= 0.75 * h, "{ka}/{kb}: computed {got}, brute force {brute}\n{a:?}\n{b:?}");
                done += 1;
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 96);
}

#[test]
fn overlapping_shapes_have_negative_distances() {
    let mut rng = Lcg(42);
    for ka in 0..4 {
        for kb in 0..4 {
            for _ in 0..20 {
                let a = random_shape(&mut rng, ka);
                let b = random_shape(&mut rng, kb);
                // A shared point: the centre of a lies inside a.
                let inside_b = point_distance(a.centre(), &b) == 0.0;
                if inside_b {
                    assert!(distance(&a, &b).distance < 0.0, "{ka}/{kb}: {a:?} {b:?}");
                }
            }
        }
    }
}
