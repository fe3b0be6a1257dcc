//! One arm `design` found, its rank and its JSON record: the record is
//! what shards write (`--format json`) and `--merge` reads back, so the
//! ranking uses the figures as the record holds them (rounded by the JSON
//! policy) and a merge ranks exactly as one unsharded run.

use std::cmp::Ordering;

use serde::Deserialize;
use serde_json::{json, Value};

use crate::json::round;
use crate::scheme::{ModuleRef, Scheme};

/// An arm that reaches, holds and clears every target.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Found {
    /// The canonical matrix as a name (`m-111-212`, one per arm).
    pub name: String,
    /// The 3-row matrix: types, places, orientations.
    pub matrix: [Vec<u8>; 3],
    pub tool_place: u8,
    pub joints: usize,
    /// The highest load over the targets' solutions as a share of a
    /// joint's rated effort (%); null when no joint has a rating.
    pub utilisation_pct: Option<f64>,
    /// The synchronised joint moves from home through the targets in
    /// order, at full speed (s).
    pub cycle_s: f64,
    pub payload_kg: f64,
    /// The joint values at each target (deg / mm).
    pub solutions: Vec<Vec<f64>>,
}

impl Found {
    /// Rounds the figures as the record prints them (the ranking's keys).
    pub fn new(
        scheme: &Scheme,
        utilisation_pct: Option<f64>,
        cycle_s: f64,
        payload_kg: f64,
        solutions: Vec<Vec<f64>>,
    ) -> Found {
        let m = crate::scheme::matrix::Matrix::of(scheme);
        Found {
            name: scheme.name.clone(),
            matrix: m.rows(),
            tool_place: scheme.tool.place,
            joints: solutions.first().map_or(0, Vec::len),
            utilisation_pct: utilisation_pct.map(|u| round(u, 4)),
            cycle_s: round(cycle_s, 3),
            payload_kg: round(payload_kg, 4),
            solutions: solutions.into_iter().map(|q| q.into_iter().map(|v| round(v, 4)).collect()).collect(),
        }
    }

    pub fn modules(&self) -> usize {
        self.matrix[0].len()
    }

    /// The scheme, ready to assemble: the matrix, the tool place, home at
    /// zero.
    pub fn scheme(&self) -> Scheme {
        let cols = (0..self.modules())
            .map(|i| ModuleRef { kind: self.matrix[0][i], place: self.matrix[1][i], orientation: self.matrix[2][i] })
            .collect();
        let mut s = Scheme::from_modules(self.name.clone(), cols);
        s.tool.place = self.tool_place;
        s.description = format!(
            "designed by `modarm design`: {} modules, {} joints; cycle {} s over the targets",
            self.modules(),
            self.joints,
            self.cycle_s
        );
        s
    }

    /// The ranking: fewer modules, then lower utilisation (none counts as
    /// 0), then the shorter cycle, then the name (unique per arm).
    pub fn rank(&self, o: &Found) -> Ordering {
        self.modules()
            .cmp(&o.modules())
            .then(self.utilisation_pct.unwrap_or(0.0).total_cmp(&o.utilisation_pct.unwrap_or(0.0)))
            .then(self.cycle_s.total_cmp(&o.cycle_s))
            .then_with(|| self.name.cmp(&o.name))
    }

    /// The `design` record of rank `rank` (1-based); `proved` says the
    /// search behind the ranking was whole (not stopped by a time limit),
    /// so no arm of fewer modules does the task.
    pub fn record(&self, rank: usize, proved: bool) -> Value {
        let doc = json!({
            "ok": true, "rank": rank, "proved": proved, "name": self.name, "modules": self.modules(), "joints": self.joints,
            "matrix": self.matrix, "tool_place": self.tool_place, "utilisation_pct": self.utilisation_pct,
            "cycle_s": self.cycle_s, "payload_kg": self.payload_kg, "solutions": self.solutions,
        });
        crate::json::record("design", doc)
    }

    /// A record read back (a line of a shard's output).
    pub fn from_record(v: &Value) -> Result<Found, String> {
        if v.get("type").and_then(Value::as_str) != Some("design") {
            return Err("not a `design` record (give the JSON lines of `modarm design --format json`)".into());
        }
        Found::deserialize(v).map_err(|e| format!("a `design` record that does not read: {e}"))
    }
}

/// Ranks `found` and keeps the best `top`.
pub fn best(mut found: Vec<Found>, top: usize) -> Vec<Found> {
    found.sort_by(Found::rank);
    // One arm found twice (the same shard's output given twice) counts once.
    found.dedup_by(|a, b| a.name == b.name);
    found.truncate(top);
    found
}

/// Merges shard outputs (their `design` records, one JSON a line; other
/// lines are refused with their place) into the ranked best `top`, and
/// whether every record came from a whole search (records written before
/// `proved` existed count as whole: only a time limit stops a search).
pub fn merge(files: &[(String, String)], top: usize) -> Result<(Vec<Found>, bool), String> {
    let mut all = Vec::new();
    let mut proved = true;
    for (name, text) in files {
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let v: Value = serde_json::from_str(line).map_err(|e| format!("{name}:{}: not a JSON line: {e}", i + 1))?;
            all.push(Found::from_record(&v).map_err(|e| format!("{name}:{}: {e}", i + 1))?);
            proved &= v.get("proved").and_then(Value::as_bool).unwrap_or(true);
        }
    }
    Ok((best(all, top), proved))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn found(name: &str, modules: usize, util: Option<f64>, cycle: f64) -> Found {
        Found {
            name: name.into(),
            matrix: [vec![1; modules], vec![1; modules], vec![1; modules]],
            tool_place: 1,
            joints: modules,
            utilisation_pct: util,
            cycle_s: cycle,
            payload_kg: 0.0,
            solutions: vec![vec![0.0; modules]],
        }
    }

    #[test]
    fn ranks_by_modules_then_use_then_cycle_then_name() {
        let v = vec![
            found("m-b", 3, Some(10.0), 2.0),
            found("m-a", 3, Some(10.0), 2.0),
            found("m-c", 2, Some(90.0), 9.0),
            found("m-d", 3, Some(5.0), 8.0),
            found("m-e", 3, Some(10.0), 1.0),
        ];
        let names: Vec<String> = best(v, 4).into_iter().map(|f| f.name).collect();
        assert_eq!(names, ["m-c", "m-d", "m-e", "m-a"]);
    }

    #[test]
    fn a_record_reads_back_as_itself() {
        let f = found("m-111", 1, None, 0.25);
        let line = f.record(1, true).to_string();
        let merged = merge(&[("a".into(), line.clone()), ("b".into(), String::new())], 5).unwrap();
        assert_eq!(merged, (vec![f.clone()], true));
        // One record of a stopped search leaves the whole merge unproved.
        let g = found("m-112", 1, None, 0.5);
        let merged = merge(&[("a".into(), line.clone()), ("b".into(), g.record(1, false).to_string())], 5).unwrap();
        assert_eq!(merged, (vec![f, g], false));
        let err = merge(&[("s.jsonl".into(), format!("{line}\n{{\"type\":\"reach\"}}"))], 5).unwrap_err();
        assert!(err.starts_with("s.jsonl:2: not a `design` record"), "{err}");
    }
}
