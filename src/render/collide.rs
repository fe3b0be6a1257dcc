//! Collision marks for a picture: the modules (and obstacles) of every
//! contact the collision engine finds are drawn red, and each pair's
//! closest points are joined by a line.

use nalgebra::Point3;

use crate::collision::{Check, Checker, Contact, Geometry, Other};

use super::scene::Highlight;

/// The marks for `contacts` (any check: centres, shapes, floor, obstacles).
pub fn highlight(contacts: &[Contact]) -> Highlight {
    let mut h = Highlight::default();
    for c in contacts {
        push(&mut h.modules, c.a.module);
        match c.b {
            Other::Module(m) => push(&mut h.modules, m.module),
            Other::Obstacle(k) => push(&mut h.obstacles, k),
            Other::Floor => {}
        }
        let [a, b] = c.points.map(Point3::from);
        // A centre pair is joined centre to centre; shapes by their closest
        // points; a body below the floor from its lowest point to the floor.
        if (a - b).norm() > 1e-6 || c.kind != Check::Floor {
            h.lines.push((a, b));
        }
    }
    h.modules.sort_unstable();
    h
}

/// Checks `q` (internal units) and returns its marks.
pub fn check(model: &mut Checker, q: &[f64]) -> Highlight {
    highlight(model.check(q))
}

/// One line per contact, for captions and stderr: `module 3 (rotation) -
/// module 7 (rotation): shape -1.2 mm`.
pub fn describe(model: &Geometry, contacts: &[Contact]) -> Vec<String> {
    contacts
        .iter()
        .map(|c| {
            let r = model.record(c);
            let kind = match r.check {
                Check::Centre => "centres",
                Check::Shape => "shapes",
                Check::Floor => "floor",
                Check::Obstacle => "obstacle",
            };
            format!("{} - {}: {kind} {:.1} mm", r.a, r.b, r.distance_mm)
        })
        .collect()
}

fn push(v: &mut Vec<usize>, x: usize) {
    if !v.contains(&x) {
        v.push(x);
    }
}
