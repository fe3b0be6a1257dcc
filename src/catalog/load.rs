//! Loading a catalogue (the embedded default or `--catalog FILE`), with the
//! same located diagnostics as schemes, plus its own consistency checks.

use crate::diag::{Diagnostic, Report, Source};

use super::{Catalog, DEFAULT_NAME, DEFAULT_RON};

/// The embedded default catalogue.
pub fn default_catalog() -> Catalog {
    load(&Source::new(DEFAULT_NAME, DEFAULT_RON)).expect("the embedded catalogue is valid")
}

/// Parses and checks a catalogue.
pub fn load(source: &Source) -> Result<Catalog, Report> {
    let catalog: Catalog = crate::ron_file::parse(source)?;
    let problems = check(&catalog);
    if problems.is_empty() {
        Ok(catalog)
    } else {
        Err(Report::new(source.clone(), problems))
    }
}

/// Consistency rules a scheme relies on.
fn check(c: &Catalog) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let mut seen = vec![c.base.id];
    for m in &c.modules {
        let at = format!("module type {} ({})", m.id, m.name);
        if seen.contains(&m.id) {
            out.push(Diagnostic::error("E0110", format!("type number {} is used twice", m.id)).place(at.clone()));
        }
        seen.push(m.id);
        if let Some(j) = &m.joint {
            if j.min.partial_cmp(&j.max) != Some(std::cmp::Ordering::Less) {
                out.push(
                    Diagnostic::error("E0111", format!("joint limits {}..{} are empty", j.min, j.max))
                        .place(at.clone())
                        .help("min must be below max"),
                );
            }
            if !(j.max_speed > 0.0 && j.max_accel > 0.0 && j.counts_per_unit > 0.0) {
                out.push(
                    Diagnostic::error("E0112", "max_speed, max_accel and counts_per_unit must be positive")
                        .place(at.clone()),
                );
            }
            if nalgebra::Vector3::from(j.axis).norm() < 1e-9 {
                out.push(Diagnostic::error("E0113", "the joint axis is the zero vector").place(at.clone()));
            }
        }
        for p in &m.places {
            let n = nalgebra::Vector3::from(p.normal);
            let x = nalgebra::Vector3::from(p.x);
            if n.norm() < 1e-9 || x.cross(&n).norm() < 1e-9 * x.norm().max(1.0) {
                out.push(
                    Diagnostic::error(
                        "E0114",
                        format!("place {}: normal and x must be non-zero and not parallel", p.id),
                    )
                    .place(at.clone()),
                );
            }
        }
        if m.places.is_empty() && m.joint.is_some() {
            // A last module with no place cannot carry a tool: allowed, but unusual.
        }
    }
    out
}
