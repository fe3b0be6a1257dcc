//! The one JSON vocabulary (docs/JSON.md): every command with
//! `--format json` prints lines that are records with `schema` and `type`,
//! errors of the one diagnostic shape, `ok` on every other record, units in
//! the field names and numbers to the documented precision.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::process::{Command as Std, Stdio};

use serde_json::Value;

use crate::common::emulator::Emulator;
use crate::common::{json_lines, modarm, root};

/// The seven fields of every error record.
const ERROR_SHAPE: [&str; 7] = ["code", "severity", "message", "file", "line", "col", "help"];

/// Names the vocabulary replaced: a success flag other than `ok`, or a
/// number whose unit the name does not say.
const RETIRED: [&str; 12] = [
    "result",
    "clean",
    "valid",
    "error",
    "seconds",
    "time",
    "duration",
    "cycle_time",
    "path_length",
    "position",
    "rpy",
    "points",
];

/// Records whose numbers are a file's data, printed as the file has them.
const DOCUMENTS: [&str; 2] = ["catalog", "scheme"];

/// The decimals the precision policy allows under `key`.
fn decimals(key: &str) -> i32 {
    if key.ends_with("_s") || key.ends_with("_ms") || key.ends_with("_us") {
        3
    } else if ["quaternion", "matrix", "fraction", "rate", "sigma_min", "mean_iterations"].contains(&key) {
        6
    } else {
        4
    }
}

/// Every key below `v` with the field name that holds each number.
fn check_fields(v: &Value, key: &str, what: &str) {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap();
            let f = 10f64.powi(decimals(key));
            assert!(((x * f).round() / f - x).abs() <= f64::EPSILON * x.abs().max(1.0), "{key} = {x} in {what}");
        }
        Value::Array(a) => a.iter().for_each(|x| check_fields(x, key, what)),
        Value::Object(o) => {
            for (k, x) in o {
                assert!(!RETIRED.contains(&k.as_str()), "retired field `{k}` in {what}");
                check_fields(x, k, what);
            }
            // Nested errors (validation's diagnostics) have the shape too.
            if o.contains_key("code") {
                for f in ERROR_SHAPE {
                    assert!(o.contains_key(f), "`{f}` missing from the error {what}");
                }
                assert!(matches!(o["severity"].as_str(), Some("error" | "warning" | "note")), "{what}");
            }
        }
        _ => {}
    }
}

/// Holds every line of `out` to the vocabulary; returns the records.
fn records(args: &[&str], out: &[u8]) -> Vec<Value> {
    let lines = json_lines(out);
    assert!(!lines.is_empty(), "`modarm {}` printed no record", args.join(" "));
    for v in &lines {
        let what = format!("`modarm {}`: {v}", args.join(" "));
        assert!(v.is_object(), "not an object: {what}");
        assert_eq!(v["schema"], 1, "no schema: {what}");
        let kind = v["type"].as_str().unwrap_or_else(|| panic!("no type: {what}"));
        if v.get("code").is_none() {
            assert!(v["ok"].is_boolean(), "no `ok`: {what}");
        }
        if DOCUMENTS.contains(&kind) {
            assert!(v[kind].is_object(), "{what}");
        } else {
            check_fields(v, "", &what);
        }
    }
    lines
}

/// Runs `modarm --format json ARGS` and checks its records.
fn run(args: &[&str], code: i32) -> Vec<Value> {
    let mut all = vec!["--format", "json"];
    all.extend_from_slice(args);
    let out = modarm().args(&all).output().unwrap();
    assert_eq!(out.status.code(), Some(code), "modarm {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    records(args, &out.stdout)
}

fn types(lines: &[Value]) -> Vec<&str> {
    lines.iter().map(|v| v["type"].as_str().unwrap()).collect()
}

#[test]
fn every_command_prints_records_of_the_one_vocabulary() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("a.png");
    let png = png.to_str().unwrap();
    let positions = dir.path().join("t.positions.ron");
    let positions = positions.to_str().unwrap();
    let mut seen = BTreeSet::new();
    let mut note = |lines: &[Value]| seen.extend(types(lines).into_iter().map(str::to_string));

    note(&run(&["catalog"], 0));
    let v = run(&["scheme", "validate", "schemes/arm6.ron", "tests/data/bad_many.ron", "no/such.ron"], 2);
    assert_eq!(types(&v), ["validation"; 3]);
    assert_eq!(v[2]["diagnostics"][0]["code"], "E0601");
    note(&v);
    note(&run(&["scheme", "encode", "schemes/arm6.ron"], 0));
    note(&run(&["scheme", "show", "schemes/arm6.ron"], 0));
    let matrix = dir.path().join("m.txt");
    std::fs::write(&matrix, "1 2 1\n1 1 1\n1 1 1\n").unwrap();
    note(&run(&["scheme", "decode", matrix.to_str().unwrap()], 0));
    note(&run(&["scheme", "canon", matrix.to_str().unwrap()], 0));
    std::fs::write(&matrix, "1 2 1\n1 1 1\n1 2 1\n").unwrap();
    let ron = dir.path().join("turned.ron");
    let decoded = modarm().args(["scheme", "decode"]).arg(&matrix).output().unwrap();
    std::fs::write(&ron, decoded.stdout).unwrap();
    let v = run(&["scheme", "validate", ron.to_str().unwrap()], 0);
    assert_eq!(v[0]["notes"][0]["code"], "E0338");
    note(&run(&["scheme", "enumerate", "--modules", "1"], 0));
    note(&run(&["scheme", "enumerate", "--modules", "1", "--count"], 0));
    note(&run(&["reach", "schemes/planar3.ron", "--resolution", "100", "--samples", "2000"], 0));
    note(&run(&["design", "--targets", "examples/targets.txt", "--types", "1", "--max-modules", "2", "--top", "1"], 0));
    note(&run(&["fk", "schemes/arm6.ron", "--all"], 0));
    // A wrong value and a usage error: the one error shape, with its code.
    assert_eq!(run(&["fk", "schemes/planar3.ron", "-j", "0 0 500"], 1)[0]["code"], "E0602");
    assert_eq!(run(&["fk", "schemes/planar3.ron", "-j", "0 0"], 2)[0]["code"], "E0601");
    // A file that cannot be read is named in its record, as in the message.
    for args in [
        &["check", "schemes/arm6.ron", "no/such.prg"][..],
        &["check", "schemes/arm6.ron", "programs/pick_place.prg", "--positions", "no/such.ron"],
        &["fk", "no/such.ron"],
        &["ik", "schemes/arm6.ron", "--batch", "no/such.txt"],
    ] {
        let v = run(args, 2);
        let file = args.iter().find(|a| a.starts_with("no/")).unwrap();
        assert_eq!((v[0]["code"].as_str(), v[0]["file"].as_str()), (Some("E0601"), Some(*file)), "{args:?}");
    }
    note(&run(&["ik", "schemes/planar3.ron", "--pose", "200 0 0 0 0 0", "--max-iterations", "200"], 1));
    note(&run(&["ik", "schemes/planar3.ron", "--bench", "3"], 0));
    note(&run(&["collide", "schemes/folding.ron", "--joints", "0 170 170 0"], 1));
    note(&run(&["collide", "schemes/folding.ron", "--joints", "0 -160 -140 0", "--to", "0 -160 -90 0"], 1));
    note(&run(&["check", "schemes/arm6.ron", "programs/pick_place.prg"], 0));
    note(&run(&["torque", "schemes/planar3.ron"], 0));
    let failing = run(&["check", "schemes/folding.ron", "programs/fold_collide.prg"], 1);
    // A failed command never reads as a success.
    for c in failing.iter().filter(|v| v["type"] == "command" && v["ok"] == false) {
        assert!(c["outcome"].as_str().unwrap().starts_with("FAILED"), "{c}");
    }
    note(&failing);
    note(&run(&["check", "schemes/arm6.ron", "tests/data/programs/syntax_errors.prg"], 1));
    note(&run(&["check", "schemes/arm6.ron", "no/such.prg"], 2));
    note(&run(&["render", "schemes/planar3.ron", "--size", "80x60", "-o", png], 0));

    let out = modarm()
        .args(["--format", "json", "teach", "schemes/planar3.ron", "--positions", positions])
        .write_stdin("coord P\nhold\njog j1 +5\nlist\nhelp\nbogus\nquit\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    note(&records(&["teach"], &out.stdout));

    let emu = Emulator::start(3, "--fault", &[]);
    let port = emu.port();
    note(&run(&["bus", "scan", "--port", port, "--scheme", "tests/data/bus3.ron"], 0));
    note(&run(&["bus", "status", "--port", port, "--scheme", "tests/data/bus3.ron"], 0));
    note(&run(&["bus", "move", "tests/data/bus3.ron", "--port", port, "-j", "3 -2 1"], 0));
    note(&run(&["run", "tests/data/bus3.ron", "tests/data/programs/here_run.prg", "--port", port], 0));
    note(&run(&["run", "tests/data/bus3.ron", "tests/data/programs/bus_run.prg", "--port", port], 4));
    note(&run(&["bus", "zero", "tests/data/bus3.ron", "--port", port, "-j", "0 0 0"], 0));
    drop(emu);
    let emu = Emulator::with(3, &["--switch", "1:-700", "--switch", "2:-700", "--switch", "3:-700"]);
    note(&run(&["bus", "reference", "tests/data/bus3_ref.ron", "--port", emu.port()], 0));
    drop(emu);
    note(&[emulator_record()]);

    // Every record type met is documented, and every documented one met.
    let doc = std::fs::read_to_string(root().join("docs/JSON.md")).unwrap();
    let documented: BTreeSet<String> = doc
        .lines()
        .filter_map(|l| l.strip_prefix("### "))
        // `### `a`, `b` — the commands`: the types are before the dash.
        .flat_map(|l| {
            l.split('—').next().unwrap().split('`').skip(1).step_by(2).map(str::to_string).collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(seen, documented, "record types printed vs documented in docs/JSON.md");
}

/// The first line of `bus emulate --format json`, with the emulator stopped.
fn emulator_record() -> Value {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("bus");
    let mut child = Std::new(assert_cmd::cargo::cargo_bin("modarm"))
        .args(["--format", "json", "bus", "emulate", "--drives", "2", "--link"])
        .arg(&link)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    let _ = Std::new("kill").args(["-INT", &child.id().to_string()]).status();
    let _ = child.wait();
    let v = records(&["bus", "emulate"], first.as_bytes()).remove(0);
    assert_eq!((v["type"].as_str(), v["drives"].as_u64()), (Some("emulator"), Some(2)));
    v
}

#[test]
fn a_batch_line_that_is_not_a_pose_is_an_error_record_at_its_place() {
    let out = modarm()
        .args(["--format", "json", "ik", "schemes/planar3.ron", "--batch", "-", "--max-iterations", "100"])
        .write_stdin("# poses\n360 -174.282 521.865 60 0 0\n1 2 x\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v = records(&["ik", "--batch"], &out.stdout);
    assert_eq!(types(&v), ["ik", "diagnostic"]);
    assert_eq!(
        (v[0]["line"].as_u64(), v[0]["ok"].as_bool(), v[0]["reached"].as_bool()),
        (Some(2), Some(true), Some(true))
    );
    assert_eq!(
        (v[1]["code"].as_str(), v[1]["file"].as_str(), v[1]["line"].as_u64()),
        (Some("E0603"), Some("<stdin>"), Some(3))
    );
    assert!(v[1]["message"].as_str().unwrap().contains("`x` is not a number"), "{}", v[1]);
}

#[test]
fn load_errors_of_check_are_records_not_a_pretty_array() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "Scheme(name: \"x\", modules: [(type: 9, place: 1, orientation: 1)])").unwrap();
    let out = modarm().args(["--format", "json", "check"]).arg(&bad).arg("programs/pick_place.prg").output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v = records(&["check", "bad.ron"], &out.stdout);
    assert!(v.iter().all(|r| r["type"] == "diagnostic" && r["file"] == bad.to_str().unwrap()), "{v:?}");
    assert!(v.iter().any(|r| r["code"] == "E0301"), "{v:?}");
}
