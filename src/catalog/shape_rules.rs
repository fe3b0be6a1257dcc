//! The numbers of a shape (bodies, obstacles) checked where they are read:
//! finite, in range, sizes positive, cylinders with a length.

use crate::codes::Code;
use crate::diag::Num;
use crate::field_path::FieldPath;
use crate::rules::{coordinates, problem, Problem, MAX_LENGTH};

use super::Shape;

/// Every number of a shape (`what`, e.g. "obstacle `table`") finite and
/// within [`MAX_LENGTH`] (`code`, at the exact coordinate); true when one
/// is not.
pub fn shape_numbers(s: &Shape, what: &str, at: FieldPath, code: Code, out: &mut Vec<Problem>) -> bool {
    let before = out.len();
    let point = |field: &'static str, p: &[f64; 3], out: &mut Vec<Problem>| {
        coordinates(
            out,
            (code, &at.clone().f(field)),
            (p, ["x", "y", "z"], MAX_LENGTH),
            |axis, v| format!("{what}: {field} {axis} is {v} mm"),
            &format!("coordinates are finite mm in -{MAX_LENGTH}..{MAX_LENGTH}"),
        )
    };
    let size = |field: &'static str, v: f64, path: FieldPath, out: &mut Vec<Problem>| {
        // Zero and negative sizes have their own rule (E0320).
        if !(v.is_finite() && v <= MAX_LENGTH) {
            let v = Num(v);
            out.push(problem(
                code,
                path,
                format!("{what}: {field} is {v} mm"),
                format!("sizes and radii are positive mm, at most {MAX_LENGTH}"),
            ));
        }
    };
    match s {
        Shape::Box { center, size: sz } => {
            point("center", center, out);
            for (k, v) in sz.iter().enumerate() {
                size("size", *v, at.clone().f("size").i(k), out);
            }
        }
        Shape::Cylinder { radius, from, to } | Shape::Capsule { radius, from, to } => {
            point("from", from, out);
            point("to", to, out);
            size("radius", *radius, at.clone().f("radius"), out);
        }
        Shape::Sphere { center, radius } => {
            point("center", center, out);
            size("radius", *radius, at.clone().f("radius"), out);
        }
    }
    out.len() > before
}

/// Above zero (NaN is not).
fn positive(v: f64) -> bool {
    v > 0.0
}

/// The field of `s` (under `at`) that breaks "sizes and radii are
/// positive, cylinders and capsules have a length", if any.
pub fn shape_flaw(s: &Shape, at: FieldPath) -> Option<FieldPath> {
    match s {
        Shape::Box { size, .. } => size.iter().position(|v| !positive(*v)).map(|k| at.f("size").i(k)),
        Shape::Cylinder { radius, from, to } | Shape::Capsule { radius, from, to } => {
            if !positive(*radius) {
                Some(at.f("radius"))
            } else if from == to {
                Some(at.f("to"))
            } else {
                None
            }
        }
        Shape::Sphere { radius, .. } => (!positive(*radius)).then(|| at.f("radius")),
    }
}
