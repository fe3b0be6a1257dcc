//! Distances between posed primitives (mm). Positive: the gap between the
//! two shapes; negative: they overlap, and the value is minus the
//! penetration depth (the shortest translation that separates them).
//!
//! Sphere and capsule pairs are solved in closed form (segment-segment),
//! sphere-box too (point-box). Every other pair goes through GJK on the
//! shapes' cores (a capsule's segment, a sphere's centre) with the rounding
//! radii subtracted afterwards, so depths are exact whenever only the
//! rounded parts overlap. When the cores themselves overlap the depth is
//! the smallest overlap over the candidate separating axes (face normals,
//! shape axes, their cross products, the centre line): exact for box-box
//! (the 15 SAT axes), an upper bound of the true depth otherwise.
//!
//! Before GJK, a few candidate separating axes (the centre line, the
//! shapes' axes, their cross products) give a lower bound of the distance
//! cheaply: [`distance_within`] and [`closer_than`] stop there when the
//! shapes are apart beyond the cutoff, and below a finite cutoff two boxes
//! that overlap along all 15 SAT axes go straight to their depth. Yes/no queries ([`closer_than`]) also stop GJK as soon
//! as its upper bound is below the limit.

use nalgebra::{Matrix3, Point3, Vector3};

use super::shapes::{Posed, Widths};

/// The distance between two shapes and a closest point on each (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// mm; negative = penetration depth.
    pub distance: f64,
    /// On the first shape.
    pub pa: Point3<f64>,
    /// On the second shape.
    pub pb: Point3<f64>,
}

/// Exact distance between `a` and `b` (see the module notes on depths).
#[inline]
pub fn distance(a: &Posed, b: &Posed) -> Separation {
    distance_within(a, b, f64::INFINITY)
}

/// Like [`distance`], but once the shapes are proven farther apart than
/// `cutoff` the search stops: the result is then only a lower bound above
/// `cutoff` (with approximate points). Below `cutoff` it is exact.
pub fn distance_within(a: &Posed, b: &Posed, cutoff: f64) -> Separation {
    use Posed::*;
    match (a, b) {
        (Sphere { c: p, r: ra }, Sphere { c: q, r: rb }) => rounded(*p, *p, *ra, *q, *q, *rb),
        (Sphere { c: p, r: ra }, Capsule { a: q0, b: q1, r: rb }) => rounded(*p, *p, *ra, *q0, *q1, *rb),
        (Capsule { a: p0, b: p1, r: ra }, Sphere { c: q, r: rb }) => rounded(*p0, *p1, *ra, *q, *q, *rb),
        (Capsule { a: p0, b: p1, r: ra }, Capsule { a: q0, b: q1, r: rb }) => rounded(*p0, *p1, *ra, *q0, *q1, *rb),
        (Sphere { c: p, r }, Box { c, rot, half }) => sphere_box(*p, *r, *c, rot, half),
        (Box { c, rot, half }, Sphere { c: p, r }) => flip(sphere_box(*p, *r, *c, rot, half)),
        _ => match pretest(a, b, cutoff) {
            Pretest::Apart(s) => s,
            Pretest::Overlap => depth(a, b),
            Pretest::Unknown => general(a, b, cutoff, 0.0, f64::NEG_INFINITY),
        },
    }
}

/// Whether `a` and `b` are closer than `limit`: exactly
/// `distance_within(a, b, limit).distance < limit`, but it stops as soon
/// as either answer is proven (no depth for overlaps, no convergence of
/// GJK below the limit).
pub fn closer_than(a: &Posed, b: &Posed, limit: f64) -> bool {
    if closed_form(a, b) {
        return distance_within(a, b, limit).distance < limit;
    }
    match pretest(a, b, limit) {
        Pretest::Apart(s) => s.distance < limit,
        // Overlapping shapes are at most 0 apart (their depth is negative).
        Pretest::Overlap => limit > 0.0 || depth(a, b).distance < limit,
        // Below the limit by more than GJK's round-off, the exact run
        // would end below it too (its estimate only decreases).
        Pretest::Unknown => general(a, b, limit, 0.0, limit - DECIDED).distance < limit,
    }
}

/// How far (mm) below a limit an upper bound of a distance must be for a
/// yes/no query to stop: far above the round-off of the witness points,
/// far below the 0.1 um GJK resolves.
const DECIDED: f64 = 1e-9;

/// Two boxes overlap beyond round-off when every SAT axis shows them
/// overlapping by more than this (mm).
const OVERLAP_PROOF: f64 = 1e-6;

/// Pairs solved in closed form (no GJK, no axis pretest).
#[inline]
fn closed_form(a: &Posed, b: &Posed) -> bool {
    use Posed::*;
    matches!(
        (a, b),
        (Sphere { .. } | Capsule { .. }, Sphere { .. } | Capsule { .. })
            | (Sphere { .. }, Box { .. })
            | (Box { .. }, Sphere { .. })
    )
}

/// What candidate separating axes tell about two shapes before GJK.
enum Pretest {
    /// Apart by at least the cutoff: a lower bound with the supporting
    /// points along the axis.
    Apart(Separation),
    /// Shapes without rounding radii that overlap: two boxes overlapping
    /// along every SAT axis, or a point found inside both.
    Overlap,
    Unknown,
}

/// The axis pretest of `a` and `b` against `cutoff` (nothing to prove
/// against an infinite one, unless both are boxes).
#[inline]
fn pretest(a: &Posed, b: &Posed, cutoff: f64) -> Pretest {
    let boxes = matches!((a, b), (Posed::Box { .. }, Posed::Box { .. }));
    // Against an infinite cutoff the 15 axes prove nothing GJK does not
    // (it finds the overlap itself): two boxes apart took 2.3x as long
    // with them. A point inside both still saves GJK.
    let whole = cutoff == f64::INFINITY;
    let witness = (!boxes || whole) && a.margin() == 0.0 && b.margin() == 0.0;
    // A point inside both puts every axis gap below zero, so against a
    // cutoff of zero or more the answer is the same in any order: the
    // centre line first (it ends most pairs, which are apart), then the
    // spine points (deep overlaps), the other axes, the lines' stretches.
    let interleave = witness && !whole && cutoff >= 0.0;
    if witness && !interleave && overlap_witness(a, b) {
        return Pretest::Overlap;
    }
    if whole {
        return Pretest::Unknown;
    }
    let Some((gap, u)) = axis_gap(a, b, cutoff, interleave) else {
        return Pretest::Overlap;
    };
    if gap >= cutoff {
        Pretest::Apart(Separation { distance: gap, pa: a.support(&u), pb: b.support(&-u) })
    } else if (boxes && gap < -OVERLAP_PROOF) || (interleave && inside_across(a, b)) {
        Pretest::Overlap
    } else {
        Pretest::Unknown
    }
}

/// Whether a point deep inside both shapes is at hand: the closest
/// points of their spines (axes or centres), the midpoint between, or
/// the middle of the stretch that lies in both of the line between those
/// points or between the centres (where shallow overlaps are: each
/// shape's part of the line runs from its own point to where the line
/// leaves it; the centres' line finds an end face pressed into a side).
/// Most overlaps of a random pose have one, and need no GJK; none is a
/// proof of nothing.
#[inline]
fn overlap_witness(a: &Posed, b: &Posed) -> bool {
    inside_at_spines(a, b) || inside_across(a, b)
}

/// The closest points of the spines of `a` and `b`.
#[inline]
fn spine_points(a: &Posed, b: &Posed) -> (Point3<f64>, Point3<f64>) {
    let ((p0, p1), (q0, q1)) = (a.spine(), b.spine());
    segment_segment(p0, p1, q0, q1)
}

/// Whether a point deep inside both shapes may be at `p`.
#[inline]
fn inside_both(a: &Posed, b: &Posed, p: &Point3<f64>) -> bool {
    a.contains(p, OVERLAP_PROOF) && b.contains(p, OVERLAP_PROOF)
}

/// [`overlap_witness`]'s spine points and their midpoint.
#[inline]
fn inside_at_spines(a: &Posed, b: &Posed) -> bool {
    let (pa, pb) = spine_points(a, b);
    inside_both(a, b, &pa) || inside_both(a, b, &pb) || inside_both(a, b, &nalgebra::center(&pa, &pb))
}

/// [`overlap_witness`]'s stretches along the two lines.
#[inline]
fn inside_across(a: &Posed, b: &Posed) -> bool {
    let (pa, pb) = spine_points(a, b);
    let across = |pa: Point3<f64>, pb: Point3<f64>| {
        let d = pb - pa;
        let len = d.norm();
        if len < 1e-9 {
            return false;
        }
        let u = d / len;
        let (ea, eb) = (a.exit(&pa, &u), len - b.exit(&pb, &-u));
        eb < ea && inside_both(a, b, &(pa + u * (0.5 * (ea + eb))))
    };
    across(pa, pb) || across(a.centre(), b.centre())
}

/// The largest gap between `a` and `b` along the candidate axes (the
/// centre line, each shape's axes, their cross products) with its unit
/// axis (pointing from `a` to `b`), stopping at the first gap of at least
/// `enough`. Any gap is a lower bound of the distance; for two boxes the
/// candidates include the 15 SAT axes, so a largest gap below zero means
/// they overlap.
///
/// With `spines`, after the centre line it tries the spine points of
/// [`overlap_witness`]: None if one is inside both.
fn axis_gap(a: &Posed, b: &Posed, enough: f64, spines: bool) -> Option<(f64, Vector3<f64>)> {
    let t = b.centre() - a.centre();
    let (wa, wb) = (Widths::of(a), Widths::of(b));
    let mut best = (f64::NEG_INFINITY, Vector3::z());
    let mut along = |u: Vector3<f64>| -> bool {
        let side = t.dot(&u);
        let gap = side.abs() - wa.along(&u) - wb.along(&u);
        if gap > best.0 {
            best = (gap, if side >= 0.0 { u } else { -u });
        }
        gap >= enough
    };
    let len = t.norm();
    if len > 1e-9 && along(t / len) {
        return Some(best);
    }
    if spines && inside_at_spines(a, b) {
        return None;
    }
    let mut ax = [Vector3::zeros(); 3];
    let mut bx = [Vector3::zeros(); 3];
    let na = a.axes(&mut ax);
    let nb = b.axes(&mut bx);
    for u in ax[..na].iter().chain(&bx[..nb]) {
        if along(*u) {
            return Some(best);
        }
    }
    for u in &ax[..na] {
        for w in &bx[..nb] {
            let c = u.cross(w);
            let n2 = c.norm_squared();
            // Parallel axes: the other candidates cover their plane.
            if n2 > 1e-12 && along(c / n2.sqrt()) {
                return Some(best);
            }
        }
    }
    Some(best)
}

/// A lower bound of the distance between `a` and `b`, at most `rel` (a
/// fraction) below it, or any bound above `cutoff`: what a swept check
/// needs to know how far it may advance. Overlaps give the exact (negative)
/// distance as [`distance`] does.
pub fn distance_lower_bound(a: &Posed, b: &Posed, cutoff: f64, rel: f64) -> f64 {
    // No axis pretest: GJK to a relative bound takes few iterations, and
    // the pretest measured slower on the swept check (issue 20).
    if closed_form(a, b) {
        return distance_within(a, b, cutoff).distance;
    }
    general(a, b, cutoff, rel.max(0.0), f64::NEG_INFINITY).distance
}

fn flip(s: Separation) -> Separation {
    Separation { distance: s.distance, pa: s.pb, pb: s.pa }
}

/// Two segments (points are zero-length segments) with radii.
fn rounded(p0: Point3<f64>, p1: Point3<f64>, ra: f64, q0: Point3<f64>, q1: Point3<f64>, rb: f64) -> Separation {
    let (ca, cb) = segment_segment(p0, p1, q0, q1);
    let d = cb - ca;
    let n = d.norm();
    let dir = if n > 1e-12 { d / n } else { any_perpendicular(&(p1 - p0), &(q1 - q0)) };
    Separation { distance: n - ra - rb, pa: ca + dir * ra, pb: cb - dir * rb }
}

/// A unit vector perpendicular to both directions where possible.
fn any_perpendicular(u: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let c = u.cross(v);
    if c.norm_squared() > 1e-18 {
        return c.normalize();
    }
    let base = if u.norm_squared() > 1e-18 { *u } else { *v };
    let trial = if base.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let p = base.cross(&trial);
    if p.norm_squared() > 1e-18 {
        p.normalize()
    } else {
        Vector3::z()
    }
}

/// Closest points of segments p0-p1 and q0-q1 (Ericson, RTCD 5.1.9).
pub fn segment_segment(
    p0: Point3<f64>,
    p1: Point3<f64>,
    q0: Point3<f64>,
    q1: Point3<f64>,
) -> (Point3<f64>, Point3<f64>) {
    const EPS: f64 = 1e-12;
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (s, t);
    if a <= EPS && e <= EPS {
        s = 0.0;
        t = 0.0;
    } else if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let s0 = if denom > EPS * a * e { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    (p0 + d1 * s, q0 + d2 * t)
}

/// A sphere (centre `p`, radius `r`) against a box.
fn sphere_box(p: Point3<f64>, r: f64, c: Point3<f64>, rot: &Matrix3<f64>, half: &Vector3<f64>) -> Separation {
    let local = rot.transpose() * (p - c);
    let clamped =
        Vector3::new(local.x.clamp(-half.x, half.x), local.y.clamp(-half.y, half.y), local.z.clamp(-half.z, half.z));
    let gap = local - clamped;
    let g = gap.norm();
    if g > 0.0 {
        let q = c + rot * clamped;
        let n = rot * gap / g;
        return Separation { distance: g - r, pa: p - n * r, pb: q };
    }
    // Centre inside: leave through the nearest face.
    let mut best = 0;
    let mut margin = f64::INFINITY;
    for i in 0..3 {
        let m = half[i] - local[i].abs();
        if m < margin {
            margin = m;
            best = i;
        }
    }
    let sign = if local[best] >= 0.0 { 1.0 } else { -1.0 };
    let mut face = local;
    face[best] = sign * half[best];
    let n = rot.column(best) * sign;
    Separation { distance: -(margin + r), pa: p - n * r, pb: c + rot * face }
}

#[derive(Clone, Copy)]
struct Vert {
    w: Vector3<f64>,
    pa: Point3<f64>,
    pb: Point3<f64>,
}

/// Closest point of a simplex (1..4 vertices) to the origin: the point,
/// and the supporting vertices with their weights.
struct Closest {
    v: Vector3<f64>,
    n: usize,
    idx: [usize; 3],
    bary: [f64; 3],
}

fn segment_closest(s: &[Vert], i: usize, j: usize) -> Closest {
    let (a, b) = (s[i].w, s[j].w);
    let ab = b - a;
    let den = ab.norm_squared();
    let t = if den > 0.0 { (-a.dot(&ab) / den).clamp(0.0, 1.0) } else { 0.0 };
    if t <= 0.0 {
        Closest { v: a, n: 1, idx: [i, 0, 0], bary: [1.0, 0.0, 0.0] }
    } else if t >= 1.0 {
        Closest { v: b, n: 1, idx: [j, 0, 0], bary: [1.0, 0.0, 0.0] }
    } else {
        Closest { v: a + ab * t, n: 2, idx: [i, j, 0], bary: [1.0 - t, t, 0.0] }
    }
}

/// Ericson, RTCD 5.1.5, with the query point at the origin.
fn triangle_closest(s: &[Vert], i: usize, j: usize, k: usize) -> Closest {
    let (a, b, c) = (s[i].w, s[j].w, s[k].w);
    let ab = b - a;
    let ac = c - a;
    let d1 = -ab.dot(&a);
    let d2 = -ac.dot(&a);
    if d1 <= 0.0 && d2 <= 0.0 {
        return Closest { v: a, n: 1, idx: [i, 0, 0], bary: [1.0, 0.0, 0.0] };
    }
    let d3 = -ab.dot(&b);
    let d4 = -ac.dot(&b);
    if d3 >= 0.0 && d4 <= d3 {
        return Closest { v: b, n: 1, idx: [j, 0, 0], bary: [1.0, 0.0, 0.0] };
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return Closest { v: a + ab * t, n: 2, idx: [i, j, 0], bary: [1.0 - t, t, 0.0] };
    }
    let d5 = -ab.dot(&c);
    let d6 = -ac.dot(&c);
    if d6 >= 0.0 && d5 <= d6 {
        return Closest { v: c, n: 1, idx: [k, 0, 0], bary: [1.0, 0.0, 0.0] };
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return Closest { v: a + ac * t, n: 2, idx: [i, k, 0], bary: [1.0 - t, t, 0.0] };
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return Closest { v: b + (c - b) * t, n: 2, idx: [j, k, 0], bary: [1.0 - t, t, 0.0] };
    }
    let sum = va + vb + vc;
    if sum.abs() <= 0.0 || sum.is_nan() {
        // Degenerate (collinear) triangle: the best of its edges.
        let mut best = segment_closest(s, i, j);
        for e in [segment_closest(s, j, k), segment_closest(s, i, k)] {
            if e.v.norm_squared() < best.v.norm_squared() {
                best = e;
            }
        }
        return best;
    }
    let v = vb / sum;
    let w = vc / sum;
    Closest { v: a + ab * v + ac * w, n: 3, idx: [i, j, k], bary: [1.0 - v - w, v, w] }
}

/// None: the origin is inside the tetrahedron.
fn tetra_closest(s: &[Vert]) -> Option<Closest> {
    const FACES: [(usize, usize, usize, usize); 4] = [(0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0)];
    let mut best: Option<Closest> = None;
    for (i, j, k, o) in FACES {
        let (a, b, c, d) = (s[i].w, s[j].w, s[k].w, s[o].w);
        let n = (b - a).cross(&(c - a));
        let sd = (d - a).dot(&n);
        let sp = (-a).dot(&n);
        // Outside this face, or a flat tetrahedron where sides mean nothing.
        let outside = sp * sd < 0.0 || sd.abs() <= 1e-12 * n.norm() * (d - a).norm();
        if !outside {
            continue;
        }
        let c = triangle_closest(s, i, j, k);
        if best.as_ref().is_none_or(|b| c.v.norm_squared() < b.v.norm_squared()) {
            best = Some(c);
        }
    }
    best
}

/// GJK between the cores of `a` and `b`, then the margins, then (if the
/// cores overlap) the depth over candidate axes. Once the distance is
/// proven below `stop_below` the search stops: the result is then an
/// upper bound below it (0 for overlapping shapes).
fn general(a: &Posed, b: &Posed, cutoff: f64, rel: f64, stop_below: f64) -> Separation {
    let ma = a.margin();
    let mb = b.margin();
    let core_cut = cutoff + ma + mb;
    let core_stop = stop_below + ma + mb;
    let stop2 = if core_stop > 0.0 { core_stop * core_stop } else { 0.0 };
    let overlap = || {
        if stop_below > 0.0 {
            Separation { distance: 0.0, pa: a.centre(), pb: b.centre() }
        } else {
            depth(a, b)
        }
    };
    let mut v = a.centre() - b.centre();
    if v.norm_squared() < 1e-18 {
        v = Vector3::x();
    }
    let mut s = [Vert { w: Vector3::zeros(), pa: Point3::origin(), pb: Point3::origin() }; 4];
    let first = |u: &Vector3<f64>| {
        let pa = a.core_support(&-u);
        let pb = b.core_support(u);
        Vert { w: pa - pb, pa, pb }
    };
    s[0] = first(&v);
    let mut n = 1;
    let mut bary = [1.0, 0.0, 0.0, 0.0];
    v = s[0].w;
    for _ in 0..64 {
        let vv = v.norm_squared();
        if vv < 1e-18 {
            return overlap();
        }
        if vv < stop2 {
            let (pa, pb) = witness(&s, n, &bary);
            return Separation { distance: vv.sqrt() - ma - mb, pa, pb };
        }
        let w = first(&v);
        let vw = v.dot(&w.w);
        if vw > 0.0 && vw * vw > core_cut * core_cut * vv {
            // Proven apart beyond the cutoff: a lower bound is enough.
            let (pa, pb) = witness(&s, n, &bary);
            return Separation { distance: vw / vv.sqrt() - ma - mb, pa, pb };
        }
        if rel > 0.0 && vw > 0.0 && vv - vw <= rel * vv {
            // The lower bound vw / |v| is within `rel` of the distance.
            let (pa, pb) = witness(&s, n, &bary);
            return Separation { distance: vw / vv.sqrt() - ma - mb, pa, pb };
        }
        // |v| is within (vv - vw) / |v| of the distance: stop at 0.1 um
        // (GJK converges only linearly on curved shapes).
        if vv - vw <= 1e-4 * vv.sqrt() + 1e-12 * vv {
            break;
        }
        s[n] = w;
        n += 1;
        let c = match n {
            2 => segment_closest(&s, 0, 1),
            3 => triangle_closest(&s, 0, 1, 2),
            _ => match tetra_closest(&s) {
                Some(c) => c,
                None => return overlap(),
            },
        };
        let old = s;
        for k in 0..c.n {
            s[k] = old[c.idx[k]];
            bary[k] = c.bary[k];
        }
        n = c.n;
        let nv = c.v;
        if nv.norm_squared() >= vv {
            // No progress (round-off): the previous point is the answer.
            break;
        }
        v = nv;
    }
    let (pa, pb) = witness(&s, n, &bary);
    let d = pa - pb;
    let dist = d.norm();
    if dist < 1e-9 {
        return depth(a, b);
    }
    let dir = d / dist;
    Separation { distance: dist - ma - mb, pa: pa - dir * ma, pb: pb + dir * mb }
}

fn witness(s: &[Vert; 4], n: usize, bary: &[f64; 4]) -> (Point3<f64>, Point3<f64>) {
    let mut pa = Vector3::zeros();
    let mut pb = Vector3::zeros();
    for k in 0..n {
        pa += s[k].pa.coords * bary[k];
        pb += s[k].pb.coords * bary[k];
    }
    (Point3::from(pa), Point3::from(pb))
}

/// Overlapping shapes: the smallest overlap over candidate axes.
fn depth(a: &Posed, b: &Posed) -> Separation {
    let mut ax = [Vector3::zeros(); 3];
    let mut bx = [Vector3::zeros(); 3];
    let na = a.axes(&mut ax);
    let nb = b.axes(&mut bx);
    let mut best = f64::INFINITY;
    let mut best_u = Vector3::z();
    let t = b.centre() - a.centre();
    let (wa, wb) = (Widths::of(a), Widths::of(b));
    // The overlap along u is a's support along u less b's along -u: both
    // half widths less the centres' spread (no support points needed).
    let mut consider = |u: Vector3<f64>| {
        let n2 = u.norm_squared();
        let len = n2.sqrt(); // u.norm(), the same bits
        if len < 1e-9 {
            return;
        }
        // The overlap along u times its length, without dividing: an axis
        // whose overlap is beyond the best by far more than round-off
        // cannot replace it (most cannot), so the exact one below, and
        // with it the result, is the same as over every axis.
        if best.is_finite() {
            let ((oa, sa), (ob, sb)) = (wa.along_scaled(&u, len, n2), wb.along_scaled(&u, len, n2));
            let (w, s) = (oa + ob, t.dot(&u).abs());
            if w - s - 1e-9 * (w + s) - sa - sb > best * len {
                return;
            }
        }
        let u = u / len;
        let (widths, spread) = (wa.along(&u) + wb.along(&u), t.dot(&u));
        for (o, u) in [(widths - spread, u), (widths + spread, -u)] {
            if o < best {
                best = o;
                best_u = u;
            }
        }
    };
    for u in &ax[..na] {
        consider(*u);
    }
    for u in &bx[..nb] {
        consider(*u);
    }
    for u in &ax[..na] {
        for w in &bx[..nb] {
            consider(u.cross(w));
        }
    }
    // Round shapes: the radial direction between the axes matters too.
    consider(t);
    for u in ax[..na].iter().chain(&bx[..nb]) {
        consider(t - u * u.dot(&t));
    }
    if !best.is_finite() {
        best = 0.0;
    }
    Separation { distance: -best.max(0.0), pa: a.support(&best_u), pb: b.support(&-best_u) }
}

/// Distance of a shape to the floor plane z = 0 (negative below it), with
/// the lowest point of the shape and its foot on the floor.
#[inline]
pub fn floor_distance(a: &Posed) -> Separation {
    let p = a.lowest_point();
    Separation { distance: a.min_z(), pa: p, pb: Point3::new(p.x, p.y, 0.0) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::Shape;
    use crate::kinematics::Iso;
    use nalgebra::{Rotation3, Translation3};
    use rand::{Rng, SeedableRng};

    /// A random shape of catalogue size near the origin.
    fn shape(rng: &mut impl Rng) -> Posed {
        let mut p = || [rng.gen_range(-40.0..40.0), rng.gen_range(-40.0..40.0), rng.gen_range(-40.0..40.0)];
        let (from, to, center) = (p(), p(), p());
        let kind = rng.gen_range(0..4);
        let mut size = || rng.gen_range(5.0..80.0);
        let shape = match kind {
            0 => Shape::Box { center, size: [size(), size(), size()] },
            1 => Shape::Cylinder { from, to, radius: size() / 2.0 },
            2 => Shape::Capsule { from, to, radius: size() / 3.0 },
            _ => Shape::Sphere { center, radius: size() / 2.0 },
        };
        let t = Translation3::new(rng.gen_range(-60.0..60.0), rng.gen_range(-60.0..60.0), rng.gen_range(-60.0..60.0));
        let r =
            Rotation3::from_euler_angles(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        Posed::new(&shape, &Iso::from_parts(t, r))
    }

    #[test]
    fn axis_pretests_and_early_stops_answer_as_plain_gjk() {
        // Plain GJK (no pretest, no early stop) is the reference: below
        // the cutoff the answers are the same to the bit, above it only
        // bounds, and yes/no answers always agree.
        let mut rng = rand::rngs::SmallRng::seed_from_u64(20);
        let (mut apart, mut overlap, mut near) = (0, 0, 0);
        for _ in 0..8_000 {
            let (a, b) = (shape(&mut rng), shape(&mut rng));
            let cutoff = [0.0, 2.0, 10.0][rng.gen_range(0..3)];
            let within = distance_within(&a, &b, cutoff);
            let exact =
                if closed_form(&a, &b) { within } else { general(&a, &b, f64::INFINITY, 0.0, f64::NEG_INFINITY) };
            let plain = if closed_form(&a, &b) { within } else { general(&a, &b, cutoff, 0.0, f64::NEG_INFINITY) };
            if plain.distance < cutoff {
                assert_eq!(within.distance, plain.distance, "{a:?} / {b:?} within {cutoff}");
                near += 1;
            } else {
                assert!(within.distance >= cutoff && within.distance <= exact.distance + 1e-9, "{a:?} / {b:?}");
                apart += 1;
            }
            overlap += usize::from(exact.distance < 0.0);
            assert_eq!(closer_than(&a, &b, cutoff), plain.distance < cutoff, "{a:?} / {b:?} below {cutoff}");
            let lower = distance_lower_bound(&a, &b, cutoff, 0.05);
            assert!(lower <= exact.distance + 1e-9, "{a:?} / {b:?}: bound {lower} above {}", exact.distance);
            if matches!((&a, &b), (Posed::Box { .. }, Posed::Box { .. })) && exact.distance < 0.0 {
                assert_eq!(lower, exact.distance, "overlapping boxes give their depth");
            }
            // Whole distances take the same route as before.
            assert_eq!(distance(&a, &b).distance, exact.distance, "{a:?} / {b:?}");
        }
        assert!(apart > 2_000 && overlap > 1_000 && near > 1_000, "{apart} apart, {overlap} overlapping, {near} near");
    }

    /// `depth` as it was before it passed over axes: every candidate
    /// axis measured, in the same order.
    fn every_axis_depth(a: &Posed, b: &Posed) -> Separation {
        let mut ax = [Vector3::zeros(); 3];
        let mut bx = [Vector3::zeros(); 3];
        let (na, nb) = (a.axes(&mut ax), b.axes(&mut bx));
        let (t, wa, wb) = (b.centre() - a.centre(), Widths::of(a), Widths::of(b));
        let mut axes: Vec<Vector3<f64>> = ax[..na].iter().chain(&bx[..nb]).copied().collect();
        axes.extend(ax[..na].iter().flat_map(|u| bx[..nb].iter().map(move |w| u.cross(w))));
        axes.push(t);
        axes.extend(ax[..na].iter().chain(&bx[..nb]).map(|u| t - u * u.dot(&t)));
        let (mut best, mut best_u) = (f64::INFINITY, Vector3::z());
        for u in axes.into_iter().filter(|u| u.norm() >= 1e-9) {
            let u = u / u.norm();
            let (widths, spread) = (wa.along(&u) + wb.along(&u), t.dot(&u));
            for (o, u) in [(widths - spread, u), (widths + spread, -u)] {
                if o < best {
                    (best, best_u) = (o, u);
                }
            }
        }
        let best = if best.is_finite() { best } else { 0.0 };
        Separation { distance: -best.max(0.0), pa: a.support(&best_u), pb: b.support(&-best_u) }
    }

    #[test]
    fn depth_passes_over_axes_without_changing_a_bit() {
        // Against every axis measured; half the pairs are a shape and a
        // copy turned by a hair (near-parallel axes, where a cylinder's
        // disc term is most sensitive to round-off).
        let mut rng = rand::rngs::SmallRng::seed_from_u64(21);
        let mut overlapping = 0;
        for k in 0..40_000 {
            let a = shape(&mut rng);
            let b = if k % 2 == 0 {
                shape(&mut rng)
            } else {
                let e = 10f64.powf(rng.gen_range(-12.0..-3.0));
                let nudge = Iso::from_parts(
                    Translation3::new(rng.gen_range(-20.0..20.0), rng.gen_range(-20.0..20.0), 0.0),
                    Rotation3::from_euler_angles(e, -e, 0.5 * e),
                );
                a.transformed(&nudge)
            };
            let (bounded, every) = (depth(&a, &b), every_axis_depth(&a, &b));
            assert_eq!(bounded.distance.to_bits(), every.distance.to_bits(), "{a:?} / {b:?}");
            assert_eq!((bounded.pa, bounded.pb), (every.pa, every.pb), "{a:?} / {b:?}");
            overlapping += usize::from(distance(&a, &b).distance < 0.0);
        }
        assert!(overlapping > 10_000, "{overlapping} overlapping");
    }
}
