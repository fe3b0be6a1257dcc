//! Referencing the drives (issue 21) end to end on the emulator: `bus
//! zero`, `bus reference` (the drives' own switch search), and the
//! refusal of `run`, `bus move` and `teach --port` to move drives not
//! referenced since they powered up.

use std::time::Duration;

use serde_json::Value;

use crate::common::emulator::Emulator;
use crate::common::modarm;

const SCHEME: &str = "tests/data/bus3.ron";
const PROGRAM: &str = "tests/data/programs/bus_run.prg";
const COUNTS_PER_DEG: f64 = 7111.111111111111;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn counts(deg: f64) -> i64 {
    (deg * COUNTS_PER_DEG).round() as i64
}

/// `bus status --format json` of drives 1..=3.
fn status(port: &str) -> Vec<Value> {
    let out = modarm().args(["bus", "status", "--port", port, "--up-to", "3", "--format", "json"]).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["drives"].as_array().unwrap().clone()
}

fn zero(port: &str, scheme: &str, joints: &str) -> std::process::Output {
    modarm().args(["bus", "zero", scheme, "--port", port, "-j", joints]).output().unwrap()
}

fn run_program(port: &str, extra: &[&str]) -> std::process::Output {
    modarm().args(["run", SCHEME, PROGRAM, "--port", port]).args(extra).output().unwrap()
}

#[test]
fn unreferenced_drives_are_refused_then_zero_lets_the_program_run() {
    let emu = Emulator::with(3, &[]);
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.txt");
    let out = run_program(emu.port(), &["--trace", trace.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("error[E0606]") && err.contains("J1 (drive 1), J2 (drive 2), J3 (drive 3)"), "{err}");
    assert!(err.contains(&format!("modarm bus zero {SCHEME} --port {}", emu.port())), "{err}");
    assert!(err.contains("modarm bus reference"), "{err}");
    let t = std::fs::read_to_string(&trace).unwrap();
    assert!(!t.contains("MVP") && !t.contains("SAP"), "a motion frame went out:\n{t}");

    // The arm stands at its home (the program's start): zero there.
    let out = zero(emu.port(), SCHEME, "0 0 0");
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("J3     3"), "{}", text(&out.stdout));
    let out = run_program(emu.port(), &[]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for (d, want) in status(emu.port()).iter().zip([-1.0, 2.0, 2.0]) {
        assert_eq!(d["actual_counts"].as_i64().unwrap(), counts(want));
    }
}

#[test]
fn zero_sets_each_counter_to_the_joint_values_and_reports_each_drive() {
    let emu = Emulator::with(3, &[]);
    let out = modarm()
        .args(["bus", "zero", SCHEME, "--port", emu.port(), "-j", "10 -20.5 0.25", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["type"].as_str(), v["ok"].as_bool()), (Some("bus_zero"), Some(true)));
    let drives = v["drives"].as_array().unwrap();
    for (d, want) in drives.iter().zip([10.0, -20.5, 0.25]) {
        assert_eq!(d["counts"].as_i64().unwrap(), counts(want), "{d}");
        assert_eq!(d["before_counts"], 0);
        assert_eq!(d["value"].as_f64().unwrap(), want);
    }
    for (d, want) in status(emu.port()).iter().zip([10.0, -20.5, 0.25]) {
        assert_eq!(d["actual_counts"].as_i64().unwrap(), counts(want));
        assert_eq!(d["speed_counts"], 0, "zeroing must not move a drive");
    }
    // The counters now say where the joints are: a move from there works.
    let out = modarm().args(["bus", "move", SCHEME, "--port", emu.port(), "-j", "9 -20 0"]).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Values outside the limits are refused before the bus is opened.
    let out = zero(emu.port(), SCHEME, "500 0 0");
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
}

#[test]
fn a_drive_power_cycled_after_zero_makes_run_refuse_before_any_motion_frame() {
    let emu = Emulator::with(3, &["--fault", "reset:2:0.6"]);
    let out = zero(emu.port(), SCHEME, "0 0 0");
    assert!(out.status.success(), "{}", text(&out.stderr));
    std::thread::sleep(Duration::from_millis(800));
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.txt");
    let out = run_program(emu.port(), &["--trace", trace.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("drives not zeroed or referenced since they powered up: J2 (drive 2);"), "{err}");
    let t = std::fs::read_to_string(&trace).unwrap();
    assert!(t.contains("GGP"), "the marker was not read:\n{t}");
    assert!(!t.contains("MVP") && !t.contains("SAP"), "a motion frame went out:\n{t}");
    // bus move refuses the same way; the override moves, loudly.
    let out = modarm().args(["bus", "move", SCHEME, "--port", emu.port(), "-j", "1 1 1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("E0606"));
    let out = run_program(emu.port(), &["--unreferenced-ok"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("WARNING: --unreferenced-ok"), "{}", text(&out.stderr));
}

#[test]
fn the_teach_pendant_on_the_bus_refuses_unreferenced_drives() {
    let emu = Emulator::with(3, &[]);
    let dir = tempfile::tempdir().unwrap();
    let positions = dir.path().join("p.ron");
    let teach = |extra: &[&str]| {
        modarm()
            .args(["teach", SCHEME, "--line", "--port", emu.port(), "--positions"])
            .arg(&positions)
            .args(extra)
            .write_stdin("show\nquit\n")
            .output()
            .unwrap()
    };
    let out = teach(&[]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("E0606"), "{}", text(&out.stderr));
    let out = teach(&["--unreferenced-ok"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("WARNING"), "{}", text(&out.stderr));
}

#[test]
fn reference_finds_each_switch_and_leaves_the_counters_at_the_joint_values() {
    let switches = ["1:-7000", "2:-14000", "3:-20000:-"];
    let emu = Emulator::with(3, &["--switch", switches[0], "--switch", switches[1], "--switch", switches[2]]);
    let out = modarm()
        .args(["bus", "reference", "tests/data/bus3_ref.ron", "--port", emu.port(), "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["type"].as_str(), v["ok"].as_bool()), (Some("bus_reference"), Some(true)), "{v}");
    let joints = v["joints"].as_array().unwrap();
    // From the tool towards the base.
    assert_eq!(joints.iter().map(|j| j["joint"].as_u64().unwrap()).collect::<Vec<_>>(), [3, 2, 1]);
    let at = [-1.5, -2.0, -2.5];
    for j in joints {
        let i = j["joint"].as_u64().unwrap() as usize - 1;
        let switch = [-7000, -14000, -20000][i];
        assert!((j["switch_counts"].as_i64().unwrap() - switch).abs() <= 1, "{j}");
        assert_eq!(j["counts"].as_i64().unwrap(), counts(at[i]), "{j}");
    }
    for (d, want) in status(emu.port()).iter().zip(at) {
        assert_eq!(d["actual_counts"].as_i64().unwrap(), counts(want));
    }
    // Referenced: the arm may move, and its counters say where it is.
    let out = modarm().args(["bus", "move", SCHEME, "--port", emu.port(), "-j", "0 0 0"]).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    // One joint only.
    let out = modarm()
        .args(["bus", "reference", "tests/data/bus3_ref.ron", "--port", emu.port(), "--joints", "2"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let printed = text(&out.stdout);
    assert!(printed.contains("J2 (drive 2)") && !printed.contains("J1 ") && !printed.contains("J3 "), "{printed}");
}

#[test]
fn a_reference_search_into_a_collision_is_stopped_by_the_supervision() {
    // J1 searches moving positive; its switch is past the wall.
    let emu = Emulator::with(3, &["--switch", "1:140000:+"]);
    let out =
        modarm().args(["bus", "reference", "tests/data/bus3_wall_ref.ron", "--port", emu.port()]).output().unwrap();
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("danger: collision") && err.contains("\"wall\""), "{err}");
    assert!(err.contains("while searching J1's switch") && err.contains("stopped drives: [1, 2, 3]"), "{err}");
    let d = &status(emu.port())[0];
    assert_eq!(d["speed_counts"], 0);
    let at = d["actual_counts"].as_i64().unwrap();
    assert!(at > counts(5.0) && at < counts(12.0), "J1 stopped at {at} counts");
    // Not referenced: the arm may not move.
    let out = modarm().args(["bus", "move", SCHEME, "--port", emu.port(), "-j", "0 0 0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
}

#[test]
fn reference_settings_are_checked_where_they_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.ron");
    std::fs::write(
        &file,
        "Scheme(name: \"r\", modules: [(type: 1, place: 1, orientation: 1)],\n\
         reference: (order: [1, 1], joints: [\n\
         (joint: 1, speed: 50, at: 200),\n\
         (joint: 4, speed: 5, at: 0),\n\
         ]))\n",
    )
    .unwrap();
    let out = modarm().args(["scheme", "validate", "--format", "json"]).arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let got: Vec<(String, u64, u64)> = v["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| (d["code"].as_str().unwrap().to_string(), d["line"].as_u64().unwrap(), d["col"].as_u64().unwrap()))
        .collect();
    // Speed over the max, the switch outside the limits, a joint the
    // scheme lacks, a joint twice in the order: each at its value.
    let want = [("E0328", 3, 19), ("E0328", 3, 27), ("E0327", 4, 9), ("E0329", 2, 24)];
    let want: Vec<(String, u64, u64)> = want.iter().map(|(c, l, k)| (c.to_string(), *l, *k)).collect();
    assert_eq!(got, want);
    let err = v["diagnostics"][0]["help"].as_str().unwrap();
    assert!(err.contains("at most the joint's max speed, 12 deg/s"), "{err}");
    // A scheme without settings: `bus reference` says what to add.
    let out = modarm().args(["bus", "reference", SCHEME, "--port", "/nonexistent/tty"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("reference: (joints: [(joint: 1"), "{}", text(&out.stderr));
}

#[test]
fn bad_switch_and_reset_specs_are_usage_errors_with_the_syntax() {
    let out = modarm().args(["bus", "emulate", "--switch", "1:x"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("ADDR:COUNTS[:-|+]"), "{}", text(&out.stderr));
    let out = modarm().args(["bus", "emulate", "--fault", "reset:1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("reset:ADDR:SECONDS"), "{}", text(&out.stderr));
    // A switch on a drive the bus does not have, or two on one drive.
    for args in [["--switch", "9:5", "--switch", "1:0"], ["--switch", "1:5", "--switch", "1:7"]] {
        let out = modarm().args(["bus", "emulate", "--drives", "3"]).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(text(&out.stderr).contains("--switch"), "{}", text(&out.stderr));
    }
}
