//! SARIF 2.1.0 (the OASIS static-analysis format code-scanning services
//! read): one run, the tool's rules taken from the registry (one per
//! diagnostic code and per problem kind, with its meaning as help), one
//! artifact per input file (its summary in the properties), one result
//! per finding located by file, line and column.

use serde_json::{json, Value};

use crate::codes::{Code, ProblemKind};
use crate::diag::Severity;

use super::{Finding, Invocation};

const SCHEMA: &str = "https://docs.oasis-open.org/sarif/sarif/v2.1.0/errata01/os/schemas/sarif-schema-2.1.0.json";

/// The SARIF log of an invocation, pretty-printed, ending in a newline.
pub fn render(inv: &Invocation) -> String {
    let mut s = serde_json::to_string_pretty(&log(inv)).expect("json");
    s.push('\n');
    s
}

/// The SARIF log as a JSON value.
pub fn log(inv: &Invocation) -> Value {
    let rules = rules();
    let index = |id: &str| rules.iter().position(|r| r["id"] == id);
    let mut results = Vec::new();
    for (i, f) in inv.files.iter().enumerate() {
        for d in &f.findings {
            // A finding in another file (a program's positions file) is
            // not that artifact.
            let artifact = (d.file == f.file).then_some(i);
            results.push(result(d, artifact, index(&d.code)));
        }
    }
    let artifacts: Vec<Value> = inv
        .files
        .iter()
        .map(|f| {
            json!({
                "location": { "uri": uri(&f.file) },
                "properties": { "ok": f.ok(), "summary": f.summary },
            })
        })
        .collect();
    let ok = inv.files.iter().all(|f| f.ok());
    json!({
        "$schema": SCHEMA,
        "version": "2.1.0",
        "runs": [{
            "tool": { "driver": {
                "name": "modarm",
                "version": env!("CARGO_PKG_VERSION"),
                "rules": rules,
            }},
            "invocations": [{
                "executionSuccessful": true,
                "properties": { "command": format!("modarm {}", inv.command), "ok": ok },
            }],
            "artifacts": artifacts,
            "results": results,
        }],
    })
}

/// Every rule: the diagnostic codes, then the problem kinds.
fn rules() -> Vec<Value> {
    let mut v: Vec<Value> = Code::ALL
        .iter()
        .map(|c| {
            json!({
                "id": c.as_str(),
                "shortDescription": { "text": c.meaning() },
                "fullDescription": { "text": format!("{} ({}): {}", c, c.group(), c.meaning()) },
                "help": { "text": format!("{c}: {}. See GRAMMAR.md, \"Diagnostics (stable codes)\".", c.meaning()) },
                "properties": { "group": c.group() },
            })
        })
        .collect();
    v.extend(ProblemKind::ALL.iter().map(|k| {
        json!({
            "id": k.as_str(),
            "shortDescription": { "text": k.meaning() },
            "fullDescription": { "text": format!("dry-run problem `{k}`: {}", k.meaning()) },
            "help": { "text": format!("{k}: {}. See GRAMMAR.md, \"Diagnostics (stable codes)\".", k.meaning()) },
            "defaultConfiguration": { "level": level(k.severity()) },
            "properties": { "group": "dry run" },
        })
    }));
    v
}

fn level(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

fn result(f: &Finding, artifact: Option<usize>, rule: Option<usize>) -> Value {
    let mut location = json!({ "artifactLocation": { "uri": uri(&f.file) } });
    if let Some(i) = artifact {
        location["artifactLocation"]["index"] = json!(i);
    }
    if let Some(line) = f.line.filter(|l| *l >= 1) {
        let mut region = json!({ "startLine": line });
        if let Some(col) = f.col.filter(|c| *c >= 1) {
            region["startColumn"] = json!(col);
        }
        location["region"] = region;
    }
    let mut r = json!({
        "ruleId": f.code,
        "level": level(f.severity),
        "message": { "text": f.text() },
        "locations": [{ "physicalLocation": location }],
    });
    if let Some(i) = rule {
        r["ruleIndex"] = json!(i);
    }
    r
}

/// A file name as a relative URI reference: `/` kept, every byte outside
/// the unreserved set percent-encoded.
fn uri(path: &str) -> String {
    let mut s = String::new();
    for b in path.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => s.push(b as char),
            _ => s.push_str(&format!("%{b:02X}")),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_become_uri_references() {
        assert_eq!(uri("programs/pick place.prg"), "programs/pick%20place.prg");
        assert_eq!(uri("a%b/é"), "a%25b/%C3%A9");
    }

    #[test]
    fn every_code_and_kind_is_a_rule_once() {
        let r = rules();
        assert_eq!(r.len(), Code::ALL.len() + ProblemKind::ALL.len());
        let mut ids: Vec<&str> = r.iter().map(|x| x["id"].as_str().unwrap()).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), r.len());
    }
}
