//! `modarm collide`: the collision check of one pose, or of a straight
//! joint-space motion with `--to`.

use crate::collision::SweepReport;
use crate::exit;

use super::args::CollideArgs;
use super::{Context, Failure};

/// The range of `--resolution` (mm).
const RESOLUTION: std::ops::RangeInclusive<f64> = 0.01..=100.0;

pub fn run(ctx: &Context, a: &CollideArgs) -> Result<u8, Failure> {
    let cell = ctx.cell(&a.scheme)?;
    let chain = &cell.chain;
    let q0 = ctx.joints(chain, a.joints.as_deref())?;
    // Finer than 0.01 mm a sweep takes millions of poses (1e-300 never ends).
    if !(RESOLUTION.contains(&a.resolution)) {
        return Err(Failure::Usage(format!(
            "--resolution {}: give the largest point motion between checked poses in {}..{} mm",
            crate::diag::Num(a.resolution),
            RESOLUTION.start(),
            RESOLUTION.end()
        )));
    }
    let mut model = cell.checker();
    if let Some(to) = &a.to {
        let q1 = super::context::joint_values(chain, Some(to.as_str()), "--to")?;
        let sweep = model.sweep(&q0, &q1, a.resolution);
        let first = sweep.first.as_ref().map(|f| model.report(&f.joints, &f.contacts));
        let report = SweepReport {
            from: chain.to_user(&q0),
            to: chain.to_user(&q1),
            collides: sweep.collides(),
            samples: sweep.samples,
            fraction: sweep.first.as_ref().map(|f| f.fraction),
            first,
        };
        emit(if ctx.json() { json("sweep", &report, report.collides) } else { report.text() });
        return Ok(if report.collides { exit::INVALID } else { exit::OK });
    }
    let contacts = if a.all { model.all_distances(&q0) } else { model.check(&q0).to_vec() };
    let mut report = model.report(&q0, &contacts);
    if a.all {
        report.contacts.sort_by(|x, y| x.distance_mm.total_cmp(&y.distance_mm));
    }
    emit(if ctx.json() { json("collision", &report, report.collides) } else { report.text() });
    Ok(if report.collides { exit::INVALID } else { exit::OK })
}

/// The report as one record: `ok` when nothing collides.
fn json<T: serde::Serialize>(kind: &str, v: &T, collides: bool) -> String {
    let mut r = crate::json::record(kind, v);
    r["ok"] = serde_json::Value::Bool(!collides);
    format!("{r}\n")
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
fn emit(text: String) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}
