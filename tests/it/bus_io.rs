//! Digital I/O of `modarm run` end to end over a real pseudo-terminal:
//! `OUT`, `GRIP`, `WAIT IN` and `IF IN` on the emulator's drive ports.

use std::process::{Command as Std, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const SCHEME: &str = "tests/data/bus3_io.ron";

use crate::common::emulator::Emulator;
use crate::common::modarm;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `bus status --format json` of drives 1..3.
fn status(port: &str) -> Vec<Value> {
    let out = modarm().args(["bus", "status", "--port", port, "--up-to", "3", "--format", "json"]).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["drives"].as_array().unwrap().clone()
}

fn outputs_on(port: &str) -> Vec<Value> {
    status(port).iter().map(|d| d["outputs_on"].clone()).collect()
}

fn run(emu: &Emulator, program: &str, extra: &[&str]) -> std::process::Output {
    modarm().args(["run", SCHEME, program, "--port", emu.port()]).args(extra).output().unwrap()
}

#[test]
fn out_grip_and_wait_in_run_to_the_end_with_the_outputs_set() {
    // IN 1 is drive 2 port 0: raised 0.8 s after the drive's first frame.
    let emu = Emulator::start(3, "--input", &["2:0:ON:0.8"]);
    let t0 = Instant::now();
    let out = run(&emu, "tests/data/programs/bus_io.prg", &[]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(t0.elapsed() >= Duration::from_millis(800), "the run did not wait for IN 1");
    let err = text(&out.stderr);
    for line in ["line    5: OUT 1 ON", "line    6: WAIT IN 1 ON TIMEOUT 5", "line    7: GRIP CLOSE"] {
        assert!(err.contains(line), "{err}");
    }
    // OUT 1 = drive 1 port 0; the gripper is OUT 2 = drive 3 port 1.
    assert_eq!(outputs_on(emu.port()), vec![serde_json::json!([0]), serde_json::json!([]), serde_json::json!([1])]);
    let last = status(emu.port());
    assert_eq!(last[2]["actual_counts"].as_i64().unwrap(), (2.0f64 * 7111.111111111111).round() as i64);
}

#[test]
fn a_wait_that_never_comes_times_out_exit_4_with_every_drive_stopped() {
    let emu = Emulator::start(3, "--input", &[]);
    let out = run(&emu, "tests/data/programs/bus_io_timeout.prg", &[]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("IN 2 did not turn ON within 0.5 s") && err.contains("line 4"), "{err}");
    assert!(err.contains("stopped drives: [1, 2, 3]"), "{err}");
    let a = status(emu.port());
    std::thread::sleep(Duration::from_millis(150));
    let b = status(emu.port());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x["speed_counts"], 0);
        assert_eq!(x["actual_counts"], y["actual_counts"]);
        // The second motion never started: still at the first point.
        assert_eq!(x["target_counts"], y["target_counts"]);
    }
    assert_eq!(a[0]["actual_counts"].as_i64().unwrap(), (3.0f64 * 7111.111111111111).round() as i64);
}

#[test]
fn io_without_a_mapping_is_refused_before_any_frame() {
    let emu = Emulator::start(3, "--input", &[]);
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.txt");
    let out = run(&emu, "tests/data/programs/bus_io_unmapped.prg", &["--trace", trace.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("error[E0605]: tests/data/programs/bus_io_unmapped.prg:4:1: `OUT 5 ON`: output 5 is not mapped"),
        "{err}"
    );
    assert!(!trace.exists(), "the port was opened");
    // The same on a scheme without any `io` section.
    let out = modarm()
        .args(["run", "tests/data/bus3.ron", "tests/data/programs/bus_io.prg", "--port", emu.port(), "--trace"])
        .arg(&trace)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("output 1 is not mapped"), "{}", text(&out.stderr));
    assert!(!trace.exists(), "the port was opened");
    for d in status(emu.port()) {
        assert_eq!(d["target_counts"], 0);
        assert_eq!(d["outputs_on"], serde_json::json!([]));
    }
}

#[test]
fn an_input_that_differs_from_the_dry_run_stops_before_the_unchecked_branch() {
    // IN 2 (drive 2 port 3) is ON; the dry run read it OFF and took ELSE.
    let emu = Emulator::start(3, "--input", &["2:3:ON"]);
    let out = run(&emu, "tests/data/programs/bus_io_if.prg", &[]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("IN 2 is ON, the dry run assumed OFF") && err.contains("modarm check --inputs"), "{err}");
    for d in status(emu.port()) {
        assert_eq!(d["target_counts"], 0, "a branch motion was sent");
    }
    // With an input script saying so, the THEN branch is checked and runs.
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("in.txt");
    std::fs::write(&script, "0 IN 2 ON\n").unwrap();
    let out = run(&emu, "tests/data/programs/bus_io_if.prg", &["--inputs", script.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(status(emu.port())[0]["actual_counts"].as_i64().unwrap(), (3.0f64 * 7111.111111111111).round() as i64);
}

#[test]
fn a_bad_input_spec_is_a_usage_error_with_the_syntax() {
    let out = modarm().args(["bus", "emulate", "--input", "2:9:ON"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("ADDR:PORT:ON|OFF"), "{}", text(&out.stderr));
}

#[test]
fn sigint_during_a_wait_stops_every_drive_and_names_the_line() {
    let emu = Emulator::start(3, "--input", &[]);
    let child = Std::new(assert_cmd::cargo::cargo_bin("modarm"))
        .args(["run", SCHEME, "tests/data/programs/bus_io_wait.prg", "--port", emu.port()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The first move takes well under a second; then it waits for IN 2.
    std::thread::sleep(Duration::from_millis(2000));
    Std::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("interrupted") && err.contains("while running line 4"), "{err}");
    assert!(err.contains("stopped drives: [1, 2, 3]"), "{err}");
    let d = status(emu.port());
    assert_eq!(d[0]["target_counts"].as_i64().unwrap(), (3.0f64 * 7111.111111111111).round() as i64);
}
