//! Field-path problems of any RON file (scheme, catalogue, positions): the
//! problem type, the number checks every reader shares, and their report
//! as diagnostics located at the text of each field. Below catalogue and
//! scheme, so both (and programs' positions) use one implementation.

use crate::codes::Code;
use crate::diag::{Diagnostic, Num, Report, Source};
use crate::field_path::FieldPath;
use crate::ron_tree;

/// Largest coordinate or size (mm) a scheme or catalogue may give: 10 m,
/// far beyond any arm of these modules, so a typo (or NaN, 1e308) is caught
/// where it is read instead of turning FK and the collision checks to NaN.
pub const MAX_LENGTH: f64 = 10_000.0;

/// True when `v` is a finite number in `lo..=hi`.
pub fn in_range(v: f64, lo: f64, hi: f64) -> bool {
    v.is_finite() && v >= lo && v <= hi
}

/// Each of three numbers finite and within ±`limit`: a problem (`code`,
/// at `at[k]`, `message(axis, value)`, `help`) for every one that is not.
pub fn coordinates(
    out: &mut Vec<Problem>,
    (code, at): (Code, &FieldPath),
    (p, axes, limit): (&[f64; 3], [&str; 3], f64),
    message: impl Fn(&str, Num) -> String,
    help: &str,
) {
    for (k, v) in p.iter().enumerate() {
        if !in_range(*v, -limit, limit) {
            out.push(problem(code, at.clone().i(k), message(axes[k], Num(*v)), help.to_string()));
        }
    }
}

/// One violated rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub code: Code,
    pub message: String,
    pub path: FieldPath,
    /// What would be valid.
    pub help: String,
}

pub fn problem(code: Code, path: FieldPath, message: String, help: String) -> Problem {
    Problem { code, message, path, help }
}

/// Field-path problems of any RON file (scheme, catalogue, positions) as
/// diagnostics pointing at the text of each field; `map` rewrites a path
/// into the file's own layout first.
pub fn locate(source: &Source, problems: Vec<Problem>, map: impl Fn(&FieldPath) -> FieldPath) -> Report {
    locate_in(source, ron_tree::parse(&source.text), problems, map)
}

/// As [`locate`], with the span tree of `source` already parsed.
pub fn locate_in(
    source: &Source,
    tree: Option<ron_tree::Node>,
    problems: Vec<Problem>,
    map: impl Fn(&FieldPath) -> FieldPath,
) -> Report {
    let items = problems
        .into_iter()
        .map(|p| {
            let span = tree.as_ref().map(|t| t.locate(&map(&p.path)).span.clone()).unwrap_or(0..0);
            Diagnostic::error(p.code, p.message).at(span).label(format!("{}", p.path)).help(p.help)
        })
        .collect();
    Report::new(source.clone(), items)
}
