//! Safety of the bus end to end, on the emulator over a pseudo-terminal:
//! the emergency stop reaches every healthy drive first (measured from the
//! trace's timestamps), a silent drive is lost within a bound, no setting
//! switches the supervision off, and bus errors that recover are not
//! safety stops.

use std::path::Path;

use serde_json::Value;

use crate::common::emulator::Emulator;
use crate::common::modarm;

const SCHEME: &str = "tests/data/bus3.ron";

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// One line of a `--trace` file.
#[derive(Debug)]
struct Line {
    t: f64,
    dir: String,
    bytes: Vec<u8>,
    what: String,
}

fn read_trace(path: &Path) -> Vec<Line> {
    let t = std::fs::read_to_string(path).unwrap();
    t.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let mut it = l.split_whitespace().peekable();
            let t: f64 = it.next().unwrap().parse().unwrap();
            let dir = it.next().unwrap().to_string();
            let mut bytes = Vec::new();
            while bytes.len() < 9 {
                match it.peek().filter(|w| w.len() == 2).and_then(|w| u8::from_str_radix(w, 16).ok()) {
                    Some(b) if dir != "!!" => {
                        bytes.push(b);
                        it.next();
                    }
                    _ => break,
                }
            }
            Line { t, dir, bytes, what: it.collect::<Vec<_>>().join(" ") }
        })
        .collect()
}

/// A valid reply frame from `drive` to command `op` with status 100.
fn ok_reply(l: &Line, drive: u8, op: u8) -> bool {
    l.dir == "<-"
        && l.bytes.len() == 9
        && l.bytes[0] == 2
        && l.bytes[1] == drive
        && l.bytes[2] == 100
        && l.bytes[3] == op
}

const MST: u8 = 3;

/// Drives `dead` of 3 go silent during a move at `--retries 50`: the first
/// one found silent is lost within `lost_within` seconds of the first
/// frame it left unanswered, and every other drive confirms MST within
/// 50 ms of the stop decision. Returns (stop latency of each healthy drive, lost-detection
/// time), seconds.
fn silent_drives_during_a_move(dead: &[u8], extra: &[&str], lost_within: f64) -> (Vec<(u8, f64)>, f64) {
    silent_drives_during_a_move_of(Arm { scheme: SCHEME, drives: 3, joints: "15 15 15" }, dead, extra, lost_within)
}

/// The arm a move runs on: scheme, number of drives (addresses 1..=N),
/// target joints.
struct Arm {
    scheme: &'static str,
    drives: u8,
    joints: &'static str,
}

fn silent_drives_during_a_move_of(arm: Arm, dead: &[u8], extra: &[&str], lost_within: f64) -> (Vec<(u8, f64)>, f64) {
    let faults: Vec<String> = dead.iter().map(|a| format!("silent:{a}:0.3")).collect();
    let faults: Vec<&str> = faults.iter().map(String::as_str).collect();
    let emu = Emulator::start(arm.drives, "--fault", &faults);
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.txt");
    let out = modarm()
        .args(["bus", "move", arm.scheme, "--port", emu.port(), "-j", arm.joints, "--retries", "50", "--trace"])
        .arg(&trace)
        .args(extra)
        .output()
        .unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    let healthy: Vec<u8> = (1..=arm.drives).filter(|a| !dead.contains(a)).collect();
    assert!(err.contains(&format!("stopped drives: {healthy:?}")), "{err}");
    for a in dead {
        assert!(err.contains(&format!("drive {a} NOT confirmed stopped")), "{err}");
    }

    let lines = read_trace(&trace);
    let decision = lines
        .iter()
        .position(|l| l.dir == "!!" && l.what.starts_with("stop decision:"))
        .unwrap_or_else(|| panic!("no stop decision in the trace"));
    let t_stop = lines[decision].t;
    let lost: u8 = lines[decision]
        .what
        .split("drive ")
        .nth(1)
        .and_then(|w| w.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no lost drive in `{}`", lines[decision].what));
    assert!(dead.contains(&lost) && err.contains(&format!("drive {lost} lost")), "{err}");
    let latencies: Vec<(u8, f64)> = healthy
        .iter()
        .map(|d| {
            let confirm = lines[decision..]
                .iter()
                .find(|l| ok_reply(l, *d, MST))
                .unwrap_or_else(|| panic!("drive {d} never confirmed MST"));
            (*d, confirm.t - t_stop)
        })
        .collect();
    for (d, dt) in &latencies {
        assert!(*dt <= 0.050, "drive {d} got its MST {:.1} ms after the stop decision ({extra:?})", dt * 1e3);
    }
    // Lost: from the first frame to the lost drive after its last reply.
    let last_ok = lines[..decision].iter().rposition(|l| l.dir == "<-" && l.bytes.len() == 9 && l.bytes[1] == lost);
    let first_unanswered = lines[last_ok.expect("a reply before the silence") + 1..decision]
        .iter()
        .find(|l| l.dir == "->" && l.bytes.first() == Some(&lost))
        .expect("a frame to the lost drive");
    let detection = t_stop - first_unanswered.t;
    assert!(
        detection <= lost_within,
        "drive {lost} declared lost {:.0} ms after it fell silent ({extra:?})",
        detection * 1e3
    );
    eprintln!(
        "dead {dead:?} {extra:?}: drive {lost} lost after {:.1} ms; MST confirmed after {}",
        detection * 1e3,
        latencies.iter().map(|(d, t)| format!("drive {d} {:.1} ms", t * 1e3)).collect::<Vec<_>>().join(", ")
    );
    (latencies, detection)
}

#[test]
fn a_dead_first_drive_does_not_delay_the_stop_of_the_others() {
    // The default timeout (50 ms): lost after 4 attempts, 200 ms.
    silent_drives_during_a_move(&[1], &[], 0.300);
}

#[test]
fn a_dead_middle_drive_does_not_delay_the_stop_of_the_others() {
    // Two attempts of 120 ms, within the 250 ms give-up time (plus load noise).
    silent_drives_during_a_move(&[2], &["--timeout", "120"], 0.350);
}

#[test]
fn a_dead_last_drive_does_not_delay_the_stop_of_the_others() {
    silent_drives_during_a_move(&[3], &["--timeout", "20"], 0.350);
}

#[test]
fn a_dead_drive_not_yet_found_costs_one_stop_timeout() {
    // Drive 1 is found lost; drive 2, silent too, is only found in the
    // stop's pass, before drive 3.
    let (latencies, _) = silent_drives_during_a_move(&[1, 2], &["--timeout", "120"], 0.350);
    assert!(latencies[0].1 >= 0.005, "drive 2 was not waited for: {latencies:?}");
}

#[test]
fn seven_drives_falling_silent_at_once_do_not_delay_the_stop_of_the_eighth() {
    // A cable break behind drive 7 of 8: drive 1 is found lost, drives 2..=7
    // only in the stop's pass, each costing one stop timeout before drive 8.
    let arm8 = Arm { scheme: "schemes/arm8.ron", drives: 8, joints: "110 5 25 65 5 45 5 5" };
    let (latencies, _) = silent_drives_during_a_move_of(arm8, &[1, 2, 3, 4, 5, 6, 7], &["--timeout", "120"], 0.350);
    assert_eq!(latencies.len(), 1);
}

/// `(args, the range the error must name)`.
fn refused(args: &[&str], range: &str) {
    let out = modarm().args(args).output().unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(range), "{args:?}: the error does not name {range}: {err}");
}

#[test]
fn no_tolerance_switches_the_path_check_off() {
    for t in ["inf", "1000", "0", "-1", "NaN", "10.5", "0.001", "-inf"] {
        let tol = format!("--tolerance={t}");
        refused(&["bus", "move", SCHEME, "--port", "/nonexistent/tty", "-j", "1 1 1", &tol], "0.01..=10 deg / mm");
        refused(&["run", SCHEME, "tests/data/programs/bus_run.prg", "--port", "/nonexistent/tty", &tol], "0.01..=10");
    }
}

#[test]
fn bus_settings_out_of_range_are_usage_errors_naming_the_range() {
    let mv = ["bus", "move", SCHEME, "--port", "/nonexistent/tty", "-j", "1 1 1"];
    for (flag, range) in [
        ("--retries=51", "0..=50"),
        ("--retries=-1", "0..=50"),
        ("--timeout=0", "5..=120"),
        ("--timeout=4", "5..=120"),
        ("--timeout=100000", "5..=120"),
        ("--baud=0", "9600..=1000000"),
        ("--baud=2000000", "9600..=1000000"),
    ] {
        refused(&[&mv[..], &[flag]].concat(), range);
        refused(&["bus", "scan", "--port", "/nonexistent/tty", flag], range);
        refused(&["run", SCHEME, "tests/data/programs/bus_run.prg", "--port", "/nonexistent/tty", flag], range);
    }
    // The pendant on the bus: checked by the library before the port opens.
    let dir = tempfile::tempdir().unwrap();
    let pos = dir.path().join("p.positions.ron");
    for (flag, range) in [("--timeout=0", "5..=120"), ("--timeout=9999", "5..=120"), ("--baud=1", "9600..=1000000")] {
        let out = modarm()
            .args(["teach", SCHEME, "--line", "--port", "/nonexistent/tty", flag, "--positions"])
            .arg(&pos)
            .write_stdin("quit\n")
            .output()
            .unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {err}");
        assert!(err.contains(range), "{flag}: {err}");
    }
}

#[test]
fn the_start_pose_check_does_not_widen_with_the_tolerance() {
    let emu = Emulator::start(3, "--fault", &[]);
    let out = modarm().args(["bus", "move", SCHEME, "--port", emu.port(), "-j", "0.5 0 0"]).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    // 0.5 deg off the program's start (home): refused even at the widest
    // path tolerance, and nothing moves.
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.txt");
    let out = modarm()
        .args(["run", SCHEME, "tests/data/programs/bus_run.prg", "--port", emu.port(), "--tolerance", "10"])
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{err}");
    assert!(err.contains("J1 is at 0.500 deg, the program starts at 0.000 deg"), "{err}");
    let moves = read_trace(&trace).iter().filter(|l| l.dir == "->" && l.bytes.get(1) == Some(&4)).count();
    assert_eq!(moves, 0, "a drive was sent MVP");
}

/// `bus move` with `fault` on the emulator finishes (exit 0) with the
/// retries in the JSON report; returns its "bus" object.
fn move_recovers(fault: &str) -> Value {
    let emu = Emulator::start(3, "--fault", &[fault]);
    let out = modarm()
        .args(["bus", "move", SCHEME, "--port", emu.port(), "-j", "2 -2 1", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "--fault {fault}: {}\n{}", text(&out.stdout), text(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["outcome"].as_str(), v["ok"].as_bool()), (Some("done"), Some(true)), "{fault}: {v}");
    assert_eq!(v["joints"], serde_json::json!([2.0, -2.0, 1.0]), "{fault}: {v}");
    v["bus"].clone()
}

#[test]
fn every_dropped_reply_rate_recovers_with_the_retries_counted() {
    for k in 2..=7 {
        let bus = move_recovers(&format!("drop:{k}"));
        assert!(bus["retries"].as_u64().unwrap() >= 1 && bus["timeouts"].as_u64().unwrap() >= 1, "drop:{k}: {bus}");
    }
}

#[test]
fn every_corrupted_reply_rate_recovers_with_the_retries_counted() {
    for k in 2..=7 {
        let bus = move_recovers(&format!("corrupt:{k}"));
        assert!(
            bus["retries"].as_u64().unwrap() >= 1 && bus["bad_replies"].as_u64().unwrap() >= 1,
            "corrupt:{k}: {bus}"
        );
    }
}

#[test]
fn the_readme_run_finishes_through_recovered_bus_errors() {
    for fault in ["drop:2", "corrupt:3", "delay:30"] {
        let emu = Emulator::start(3, "--fault", &[fault]);
        let out =
            modarm().args(["run", SCHEME, "tests/data/programs/bus_run.prg", "--port", emu.port()]).output().unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "--fault {fault}: {err}");
        assert_eq!(text(&out.stdout).trim(), "-1.000 2.000 2.000", "{fault}");
        let retries: u64 = err
            .split(" retries)")
            .next()
            .and_then(|s| s.rsplit(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no retry count in: {err}"));
        if fault.starts_with("delay") {
            // Late but within the 50 ms timeout: nothing to retry.
            continue;
        }
        assert!(retries >= 1, "{fault}: {err}");
    }
}
