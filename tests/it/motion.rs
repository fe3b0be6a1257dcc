//! Blends, arcs and the path timing in the dry run: MOVEC against a
//! hand-computed arc, BLEND 0 as the exact stops it always was, blended
//! corners within their radius and faster than exact stops, BREAK, the
//! located errors of bad radii and arcs, and every joint within its speed
//! and acceleration along a timed path (sampled).

use modarm::catalog::default_catalog;
use modarm::cell::Cell;
use modarm::diag::Source;
use modarm::job::Job;
use modarm::program::interp::{Command, Outcome, Problem, Sink, Summary};
use modarm::program::{inputs::Inputs, Limits, Positions};

use crate::common::modarm;

const BENT: &str = "tests/data/bus3_bent.ron";

fn cell(path: &str) -> Cell {
    let path = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
    Cell::load(&Source::new(&path, std::fs::read_to_string(&path).unwrap()), default_catalog()).unwrap()
}

/// Every sample, problem and listing line of a dry run.
#[derive(Default)]
struct Record {
    samples: Vec<(f64, Vec<f64>)>,
    problems: Vec<Problem>,
    lines: Vec<(usize, String, f64)>,
}

impl Sink for Record {
    fn done(&mut self, c: &Command, o: &Outcome) {
        self.lines.push((c.line, o.result.clone(), o.duration));
    }
    fn problem(&mut self, p: &Problem) {
        self.problems.push(p.clone());
    }
    fn sample(&mut self, t: f64, q: &[f64]) {
        self.samples.push((t, q.to_vec()));
    }
}

fn dry_run(cell: &Cell, text: &str) -> (Summary, Record) {
    let job = Job::with_positions(
        cell,
        Source::new("t.prg", text),
        Positions::default(),
        Inputs::default(),
        Limits::default(),
    );
    assert!(!job.has_errors(), "{:?}", job.diagnostics);
    let mut r = Record::default();
    let s = job.run(&mut r);
    (s, r)
}

fn tool(cell: &Cell, q: &[f64]) -> nalgebra::Vector3<f64> {
    cell.chain.fk_tool(q).translation.vector
}

#[test]
fn movec_follows_the_circle_through_its_three_points() {
    let c = cell(BENT);
    // The arm moves in the plane of its tool's z and y (three parallel
    // joints): a half circle there, from home to 20 mm back along z,
    // through the point 10 mm off that diameter along y.
    let s = tool(&c, &c.chain.home());
    let end = |text: &str| {
        let (_, r) = dry_run(&c, text);
        assert!(r.problems.iter().all(|p| p.kind == "overload-rated"), "{:?}", r.problems);
        tool(&c, &r.samples.last().unwrap().1)
    };
    let far = end("DEPARTS 20\n");
    let side = (end("MOVE TOOL DY 20\n") - s).normalize();
    let centre = (s + far) / 2.0;
    let radius = (far - s).norm() / 2.0;
    let via = centre + side * radius;
    let pose = |p: nalgebra::Vector3<f64>| format!("W({:.4}, {:.4}, {:.4}, 50, 0, 0)", p.x, p.y, p.z);
    let text = format!("MOVEC {}, {}\n", pose(via), pose(far));
    let (sum, r) = dry_run(&c, &text);
    let arc_problems: Vec<_> = r.problems.iter().filter(|p| p.kind != "overload-rated").collect();
    assert!(arc_problems.is_empty(), "{arc_problems:?}");
    assert!(r.samples.len() > 20);
    for (_, q) in &r.samples[1..] {
        let p = tool(&c, q);
        assert!(((p - centre).norm() - radius).abs() < 0.05, "{p:?} is {} mm from the centre", (p - centre).norm());
    }
    // Half the circle, not the other half: past the via side.
    assert!(r.samples.iter().any(|(_, q)| (tool(&c, q) - via).norm() < 1.0));
    assert!((sum.path_length - std::f64::consts::PI * radius).abs() < 0.5, "{}", sum.path_length);
}

#[test]
fn blend_0_is_the_exact_stop_it_always_was() {
    let c = cell(BENT);
    let moves = "DEPARTS 20\nMOVE TOOL DY 20\nDEPARTS -20\nMOVEJ J(10, 20, 20)\n";
    let (a, ra) = dry_run(&c, moves);
    let (b, rb) = dry_run(&c, &format!("BLEND 0\n{moves}"));
    assert_eq!(a.cycle_time, b.cycle_time);
    assert_eq!(ra.samples, rb.samples);
    assert!(ra.lines.iter().all(|(_, r, _)| !r.contains("blended")));
}

#[test]
fn a_blended_corner_stays_within_its_radius_and_does_not_stop() {
    let c = cell(BENT);
    let exact = "DEPARTS 20\nMOVE TOOL DY 20\n";
    let (a, ra) = dry_run(&c, exact);
    let (b, rb) = dry_run(&c, &format!("BLEND 5\n{exact}"));
    assert!(b.cycle_time < a.cycle_time - 0.1, "blended {} s, exact {} s", b.cycle_time, a.cycle_time);
    assert!(rb.lines.iter().any(|(l, r, _)| *l == 2 && r.ends_with("blended")), "{:?}", rb.lines);
    // The corner: where the first move ends without a blend.
    let corner_q = &ra.samples.iter().rev().find(|(t, _)| *t <= ra.lines[0].2 + 1e-9).unwrap().1;
    let corner = tool(&c, corner_q);
    let nearest = rb.samples.iter().map(|(_, q)| (tool(&c, q) - corner).norm()).fold(f64::INFINITY, f64::min);
    assert!(nearest > 0.5 && nearest < 5.0, "the blend passes {nearest} mm from the corner");
    // Never farther from the two lines than the radius allows, and no
    // sample holds still at the corner: the path speed stays up.
    let times: Vec<f64> = rb.samples.iter().map(|(t, _)| *t).collect();
    let near: Vec<usize> =
        (1..rb.samples.len() - 1).filter(|k| (tool(&c, &rb.samples[*k].1) - corner).norm() < 5.0).collect();
    assert!(!near.is_empty());
    for k in near {
        let step = (tool(&c, &rb.samples[k + 1].1) - tool(&c, &rb.samples[k].1)).norm();
        let speed = step / (times[k + 1] - times[k]);
        assert!(speed > 2.0, "{speed} mm/s at sample {k}, near the corner");
    }
}

#[test]
fn break_stops_exactly_at_the_target_before_it() {
    let c = cell(BENT);
    let (a, _) = dry_run(&c, "DEPARTS 20\nMOVE TOOL DY 20\n");
    let (b, rb) = dry_run(&c, "BLEND 5\nDEPARTS 20\nBREAK\nMOVE TOOL DY 20\n");
    assert!((a.cycle_time - b.cycle_time).abs() < 1e-9, "{} vs {}", a.cycle_time, b.cycle_time);
    assert!(rb.lines.iter().any(|(l, r, _)| *l == 3 && r == "exact stop"));
}

#[test]
fn a_blend_too_small_for_three_decimals_is_not_shown_as_0() {
    let dir = tempfile::tempdir().unwrap();
    let prg = dir.path().join("b.prg");
    std::fs::write(&prg, "BLEND 0.0001\nBLEND 0.0005\nBLEND 0\nDEPARTS 5\n").unwrap();
    let out = modarm().args(["check", BENT]).arg(&prg).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let shown: Vec<&str> =
        text.lines().filter_map(|l| l.find("blend ").and_then(|i| l[i..].split("  ").next())).collect();
    assert_eq!(shown, ["blend 1e-4 mm", "blend 0.001 mm", "blend off (exact stops)"], "{text}");
}

#[test]
fn blend_radius_bounds_are_located_errors() {
    for (text, col) in [("BLEND -1\n", 7), ("BLEND 1001\n", 7), ("SET r = 2000\nBLEND r\n", 7)] {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.prg");
        std::fs::write(&p, format!("{text}DEPARTS 10\n")).unwrap();
        let out = modarm().args(["check", BENT, p.to_str().unwrap(), "--format", "json"]).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{text}");
        let line = text.lines().count() as u64;
        let found: Vec<serde_json::Value> =
            String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert!(
            found.iter().any(|r| r["code"] == "E0540" && r["line"] == line && r["col"] == col),
            "{text}: {found:?}"
        );
    }
    // The bounds themselves are valid.
    let (_, r) = dry_run(&cell(BENT), "BLEND 0\nBLEND 1000\nBLEND 0.5\nDEPARTS 10\n");
    assert!(r.problems.iter().all(|p| p.code.is_none()), "{:?}", r.problems);
}

#[test]
fn movec_of_coincident_or_collinear_points_is_a_located_error() {
    let c = cell(BENT);
    let s = tool(&c, &c.chain.home());
    let pose = |p: nalgebra::Vector3<f64>| format!("W({:.4}, {:.4}, {:.4}, 50, 0, 0)", p.x, p.y, p.z);
    let x = nalgebra::Vector3::new(0.0, 0.0, 10.0);
    for (via, target, code) in [(s, s + x, "E0541"), (s + x, s + x * 2.0, "E0542"), (s + x, s, "E0541")] {
        let (_, r) = dry_run(&c, &format!("MOVEC {}, {}\n", pose(via), pose(target)));
        let p = r.problems.iter().find(|p| p.kind == "bad-arc").unwrap_or_else(|| panic!("{:?}", r.problems));
        assert_eq!(p.code.map(|c| c.as_str()), Some(code), "{}", p.message);
        assert_eq!(p.line, 1);
        assert!(p.col == 7 || p.col > 20, "col {}", p.col);
    }
}

#[test]
fn a_timed_straight_path_keeps_every_joint_within_its_speed_and_acceleration() {
    let c = cell(BENT);
    let (_, r) = dry_run(&c, "BLEND 5\nDEPARTS 20\nMOVE TOOL DY 20\nDEPARTS -20\n");
    let j = &c.chain.joints;
    // Velocities between samples, accelerations between those: within
    // each joint's limits (finite differences of the planned samples).
    let v: Vec<(f64, Vec<f64>)> = r
        .samples
        .windows(2)
        .filter(|w| w[1].0 > w[0].0)
        .map(|w| {
            let dt = w[1].0 - w[0].0;
            (0.5 * (w[0].0 + w[1].0), (0..j.len()).map(|i| (w[1].1[i] - w[0].1[i]) / dt).collect())
        })
        .collect();
    for (t, vel) in &v {
        for (i, (joint, v)) in j.iter().zip(vel).enumerate() {
            assert!(v.abs() <= joint.max_speed * 1.000001, "J{} at {v} rad/s at {t}", i + 1);
        }
    }
    for w in v.windows(2) {
        let dt = w[1].0 - w[0].0;
        for (i, joint) in j.iter().enumerate() {
            let a = (w[1].1[i] - w[0].1[i]) / dt;
            assert!(a.abs() <= joint.max_accel * 1.05, "J{} at {a} rad/s² at {}", i + 1, w[0].0);
        }
    }
}

/// `bus zero` at the bent arm's home, then `run` the program `text` with
/// `--format json`; the report and the emulator's velocity log.
fn run_on_emulator(text: &str) -> (serde_json::Value, Vec<(f64, bool)>) {
    use crate::common::emulator::Emulator;
    let dir = tempfile::tempdir().unwrap();
    let (log, prg) = (dir.path().join("velocity.log"), dir.path().join("p.prg"));
    std::fs::write(&prg, text).unwrap();
    let emu = Emulator::timed(3, &["--referenced", "--velocity-log", log.to_str().unwrap()]);
    let z = modarm().args(["bus", "zero", BENT, "--port", emu.port(), "-j", "10 15 25"]).output().unwrap();
    assert!(z.status.success(), "{}", String::from_utf8_lossy(&z.stderr));
    let out = modarm().args(["run", BENT]).arg(&prg).args(["--port", emu.port(), "--format", "json"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    drop(emu); // the log is complete once the emulator ends
    (report, arm_moving(&log))
}

/// From the emulator's velocity log: per log time, whether any drive was
/// moving then (a joint turning round passes 0 alone; the arm stops only
/// when every drive does).
fn arm_moving(log: &std::path::Path) -> Vec<(f64, bool)> {
    let text = std::fs::read_to_string(log).unwrap();
    let mut out: Vec<(f64, bool)> = Vec::new();
    for l in text.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        let moving = f[3] > 0.0 && f[2] != 0.0;
        match out.last_mut() {
            Some((t, m)) if *t == f[0] => *m |= moving,
            _ => out.push((f[0], moving)),
        }
    }
    out
}

/// How many times the arm came to rest between its first and last motion.
fn stops(moving: &[(f64, bool)]) -> usize {
    let first = moving.iter().position(|m| m.1).unwrap_or(0);
    let last = moving.iter().rposition(|m| m.1).unwrap_or(0);
    moving[first..=last].windows(2).filter(|w| w[0].1 && !w[1].1).count()
}

#[test]
fn a_blended_sequence_streams_without_stopping_at_its_targets() {
    let (r, moved) = run_on_emulator("SPEED 1/2\nBLEND 5\nDEPARTS 15\nMOVE TOOL DY 15\n");
    assert_eq!(stops(&moved), 0, "the arm stopped at the blended target: {r}");
    assert!(r["worst_tool_mm"]["mm"].as_f64().unwrap() <= 1.0, "{r}");
    let (planned, took) = (r["planned_s"].as_f64().unwrap(), r["elapsed_s"].as_f64().unwrap());
    assert!(took < planned * 1.3 + 0.3, "planned {planned} s, took {took} s");
}

#[test]
fn break_stops_the_drives_at_the_target_before_it() {
    let (r, moved) = run_on_emulator("SPEED 1/2\nBLEND 5\nDEPARTS 15\nBREAK\nMOVE TOOL DY 15\n");
    assert_eq!(stops(&moved), 1, "the arm did not stop once, at the BREAK: {r}");
}

#[test]
fn a_streamed_movec_stays_on_its_arc() {
    let c = cell(BENT);
    let s = tool(&c, &c.chain.home());
    let end = |text: &str| {
        let (_, r) = dry_run(&c, text);
        tool(&c, &r.samples.last().unwrap().1)
    };
    let far = end("DEPARTS 20\n");
    let side = (end("MOVE TOOL DY 20\n") - s).normalize();
    let (centre, radius) = ((s + far) / 2.0, (far - s).norm() / 2.0);
    let pose = |p: nalgebra::Vector3<f64>| format!("W({:.4}, {:.4}, {:.4}, 50, 0, 0)", p.x, p.y, p.z);
    let (r, moved) = run_on_emulator(&format!("SPEED 1/2\nMOVEC {}, {}\n", pose(centre + side * radius), pose(far)));
    // The tool's deviation from the planned arc, measured at every poll.
    let mm = r["worst_tool_mm"]["mm"].as_f64().unwrap();
    assert!(mm <= 1.0, "{mm} mm off the arc: {r}");
    assert_eq!(stops(&moved), 0, "the arm stopped on the arc: {r}");
}
