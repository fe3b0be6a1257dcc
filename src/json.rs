//! The one JSON vocabulary of `--format json` (docs/JSON.md): every record
//! is one line, an object with `schema` and `type`; errors are diagnostic
//! records of one shape; numbers are rounded by one precision policy keyed
//! on the unit suffix of their field name.

use serde::Serialize;
use serde_json::{Map, Value};

/// The version of the vocabulary, in every top-level record. Raised when a
/// field is renamed or removed (adding fields does not raise it).
pub const SCHEMA: u32 = 1;

/// Codes of the failures that are not a located finding in an input file
/// (those have their E01xx-E05xx codes).
/// Fields that are ratios, not lengths, angles or times.
const DIMENSIONLESS: &[&str] = &["quaternion", "matrix", "fraction", "rate", "sigma_min", "mean_iterations"];

/// Decimals of a number under the field `key`: times (`_s`, `_ms`, `_us`)
/// to 3, ratios to 6, lengths and angles (mm, deg, joint values, poses) to
/// 4 (0.1 µm and 0.0001 deg are below any module's precision).
fn decimals(key: &str) -> i32 {
    if key.ends_with("_s") || key.ends_with("_ms") || key.ends_with("_us") {
        3
    } else if DIMENSIONLESS.contains(&key) {
        6
    } else {
        4
    }
}

/// Rounds `x` to `d` decimals; -0 prints as 0.
pub fn round(x: f64, d: i32) -> f64 {
    let f = 10f64.powi(d);
    let r = (x * f).round() / f;
    if r == 0.0 || !r.is_finite() {
        0.0
    } else {
        r
    }
}

/// Applies the precision policy to every non-integer number of `v`; an
/// array's numbers take the name of the field that holds it.
pub fn round_numbers(v: &mut Value) {
    fn walk(v: &mut Value, key: &str) {
        match v {
            Value::Number(n) if n.is_f64() => {
                let x = n.as_f64().unwrap_or(0.0);
                *v = Value::from(round(x, decimals(key)));
            }
            Value::Array(a) => a.iter_mut().for_each(|x| walk(x, key)),
            Value::Object(o) => o.iter_mut().for_each(|(k, x)| walk(x, k)),
            _ => {}
        }
    }
    walk(v, "");
}

/// A top-level record of type `kind` with the fields of `fields` (an object),
/// numbers rounded.
pub fn record(kind: &str, fields: impl Serialize) -> Value {
    let mut v = document(kind, fields);
    round_numbers(&mut v);
    v
}

/// A top-level record holding a data document (the catalogue, a scheme)
/// whose numbers print exactly as the file gives them.
pub fn document(kind: &str, fields: impl Serialize) -> Value {
    let mut o = match serde_json::to_value(fields).expect("records serialize") {
        Value::Object(o) => o,
        other => {
            let mut o = Map::new();
            o.insert("value".into(), other);
            o
        }
    };
    o.insert("schema".into(), Value::from(SCHEMA));
    o.insert("type".into(), Value::from(kind));
    Value::Object(o)
}

/// Every diagnostic of a report, one `diagnostic` record each.
pub fn diagnostics(report: &crate::diag::Report) -> Vec<Value> {
    report.to_json().iter().map(|d| record("diagnostic", d)).collect()
}

/// One error or warning, in the shape of every other: a `diagnostic`
/// record with `code, severity, message, file, line, col, help` (absent
/// values are null).
pub struct Error<'a> {
    pub code: &'a str,
    pub message: &'a str,
    pub file: Option<&'a str>,
    pub line: Option<usize>,
    pub col: Option<usize>,
    pub help: Option<&'a str>,
}

impl Error<'_> {
    /// An error with only a registry code and a message.
    pub fn new(code: crate::codes::Code, message: &str) -> Error<'_> {
        Error { code: code.as_str(), message, file: None, line: None, col: None, help: None }
    }

    /// The fields, as nested in a `validation` record's `diagnostics`.
    pub fn fields(&self) -> Value {
        serde_json::json!({
            "code": self.code,
            "severity": crate::diag::Severity::Error,
            "message": self.message,
            "file": self.file,
            "line": self.line,
            "col": self.col,
            "help": self.help,
        })
    }

    /// The top-level `diagnostic` record.
    pub fn record(&self) -> Value {
        record("diagnostic", self.fields())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_by_the_unit_of_their_field() {
        let v = record(
            "t",
            serde_json::json!({"x_mm": 1.234567, "time_s": 0.123456, "rate": 0.12345678, "joints": [-0.00001, 2.5], "n": 3}),
        );
        assert_eq!(v["x_mm"], 1.2346);
        assert_eq!(v["time_s"], 0.123);
        assert_eq!(v["rate"], 0.123457);
        assert_eq!(v["joints"], serde_json::json!([0.0, 2.5]));
        assert_eq!(v["n"], 3);
        assert_eq!(v["schema"], SCHEMA);
        assert_eq!(v["type"], "t");
    }

    #[test]
    fn an_error_has_the_full_shape() {
        let v = Error::new(crate::codes::Code::E0601, "bad").record();
        for k in ["code", "severity", "message", "file", "line", "col", "help"] {
            assert!(v.get(k).is_some(), "{k} missing in {v}");
        }
        assert_eq!(v["severity"], "error");
    }
}
