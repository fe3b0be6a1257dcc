//! Inverse kinematics, differential steps and straight lines on every
//! example scheme, and `modarm ik` end to end.

use std::path::{Path, PathBuf};
use std::time::Duration;

use nalgebra::Vector3;
use predicates::prelude::*;
use proptest::prelude::*;

use crate::common::modarm;
use modarm::catalog::default_catalog;
use modarm::diag::Source;
use modarm::kinematics::cartesian::{deviation, LineOptions};
use modarm::kinematics::ik::{pose_error, IkOptions, Mask, Solver};
use modarm::kinematics::{Chain, Iso, Pose};

fn schemes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("schemes")
}

fn chain(name: &str) -> Chain {
    let path = schemes_dir().join(format!("{name}.ron"));
    let text = std::fs::read_to_string(&path).unwrap();
    let catalog = default_catalog();
    let scheme = modarm::scheme::load(&Source::new(path.display().to_string(), text), &catalog).unwrap();
    Chain::build(&catalog, &scheme).unwrap()
}

fn example_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(schemes_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter_map(|e| e.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    names
}

/// Full pose where the scheme has 6 or more joints, position otherwise.
fn mask_for(chain: &Chain) -> Mask {
    if chain.dof() >= 6 {
        Mask::FULL
    } else {
        Mask::POSITION
    }
}

/// Deterministic settings: an iteration cap, a wall budget that never binds.
fn test_opts(mask: Mask) -> IkOptions {
    IkOptions { mask, budget: Duration::from_secs(120), max_iterations: 40_000, ..IkOptions::default() }
}

/// Joint values at fractions `u` (0..1) of each joint's range.
fn q_at(chain: &Chain, u: &[f64]) -> Vec<f64> {
    chain.joints.iter().zip(u).map(|(j, u)| j.min + u * (j.max - j.min)).collect()
}

proptest! {
    #![proptest_config(crate::common::props(48))]

    /// q within limits -> FK -> IK (seed mid-range) -> FK is within
    /// 0.01 mm / 1e-5 rad of the target, on every example scheme, and the
    /// answer is within limits.
    #[test]
    fn round_trip_on_every_example(u in proptest::collection::vec(0.0f64..=1.0, 8)) {
        for name in example_names() {
            let chain = chain(&name);
            let mask = mask_for(&chain);
            let target = chain.fk_tool(&q_at(&chain, &u));
            let mut solver = Solver::new(&chain, test_opts(mask)).unwrap();
            let sol = solver.solve(&target, &chain.mid()).unwrap();
            prop_assert!(sol.report.reached, "{}: {:?}", name, sol.report);
            prop_assert!(chain.out_of_limits(&sol.q).is_none(), "{}: {:?}", name, sol.q);
            let (mm, rad) = pose_error(&chain.fk_tool(&sol.q), &target, &mask);
            prop_assert!(mm <= 0.01 && rad <= 1e-5, "{}: {} mm {} rad", name, mm, rad);
        }
    }
}

#[test]
fn seed_decides_which_solution_wins() {
    let chain = chain("arm6");
    let q: Vec<f64> = chain.home().iter().map(|v| v + 0.2).collect();
    let target = chain.fk_tool(&q);
    // Seeded next to q, the answer is q's own configuration.
    let seed: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
    let sol = chain.ik(&target, &seed, &test_opts(Mask::FULL)).unwrap();
    assert!(sol.report.reached);
    assert_eq!(sol.report.restarts, 0);
    let far = sol.q.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(far < 1e-4, "moved {far} rad from the nearby solution");
}

#[test]
fn unreachable_targets_are_reported_with_the_closest_joints() {
    for name in ["arm6", "arm8", "arm5"] {
        let chain = chain(name);
        let mask = mask_for(&chain);
        // 3 m away: no scheme reaches that.
        let target = Iso::translation(3000.0, 500.0, 400.0);
        let opts = IkOptions { max_iterations: 3000, ..test_opts(mask) };
        let sol = chain.ik(&target, &chain.mid(), &opts).unwrap();
        assert!(!sol.report.reached, "{name}");
        assert!(sol.report.position_error > 2000.0, "{name}: {:?}", sol.report);
        assert!(chain.out_of_limits(&sol.q).is_none());
        // The reported error is the real distance of the returned joints.
        let (mm, _) = pose_error(&chain.fk_tool(&sol.q), &target, &mask);
        assert!((mm - sol.report.position_error).abs() < 1e-9);
    }
}

#[test]
fn full_pose_on_a_5_dof_arm_is_mostly_unreachable() {
    // A 5-DOF arm reaches a 6-D pose only on a 5-D subset: a generic pose
    // is reported unreachable, never answered with a wrong pose.
    let chain = chain("arm5");
    let target =
        chain.fk_tool(&chain.home()) * Iso::rotation(Vector3::new(0.0, 0.0, 0.4)) * Iso::translation(0.0, 20.0, 0.0);
    let sol = chain.ik(&target, &chain.home(), &IkOptions { max_iterations: 3000, ..test_opts(Mask::FULL) }).unwrap();
    if sol.report.reached {
        let (mm, rad) = pose_error(&chain.fk_tool(&sol.q), &target, &Mask::FULL);
        assert!(mm <= 0.01 && rad <= 1e-5);
    } else {
        assert!(sol.report.position_error > 0.01 || sol.report.orientation_error > 1e-5);
    }
}

#[test]
fn straight_lines_are_followed_on_arm6_and_arm8() {
    for name in ["arm6", "arm8"] {
        let chain = chain(name);
        // A bent pose well clear of singularities (home has the wrist near one).
        let user = [10.0, 30.0, 50.0, 20.0, 50.0, 10.0, 20.0, 30.0];
        let mut q0 = chain.home();
        for (k, v) in q0.iter_mut().enumerate() {
            *v += chain.joints[k].from_user(user[k]);
        }
        let start = chain.fk_tool(&q0);
        let to = Iso::translation(-30.0, 50.0, 20.0) * start * Iso::rotation(Vector3::new(0.1, 0.0, -0.15));
        let plan = chain.line(&q0, &to, &LineOptions::default()).unwrap();
        assert!(plan.complete(), "{name}: {:?} at {}", plan.stop, plan.done);
        let (mm, rad) = deviation(&chain, &plan, &to, &Mask::FULL);
        assert!(mm <= 0.01 && rad <= 1e-5, "{name}: {mm} {rad}");
        assert!(plan.samples.iter().all(|q| chain.out_of_limits(q).is_none()));
        // 2 mm steps: ~ 60 mm of travel needs at least 30 samples.
        assert!(plan.samples.len() > 30);
    }
}

#[test]
fn a_line_out_of_reach_stops_with_its_fraction() {
    let chain = chain("arm6");
    let q0 = chain.home();
    let start = chain.fk_tool(&q0);
    let mut to = start;
    to.translation.vector += Vector3::new(0.0, 0.0, 1500.0);
    let plan = chain.line(&q0, &to, &LineOptions::default()).unwrap();
    assert!(plan.stop.is_some());
    assert!(plan.done > 0.0 && plan.done < 1.0, "{}", plan.done);
    assert_eq!(*plan.fractions.last().unwrap(), plan.done);
    let (mm, rad) = deviation(&chain, &plan, &to, &Mask::FULL);
    assert!(mm <= 0.01 && rad <= 1e-5);
}

// ---- the command line ----

fn scheme_arg(name: &str) -> String {
    schemes_dir().join(format!("{name}.ron")).display().to_string()
}

fn reachable_pose(name: &str, user_q: &[f64]) -> String {
    let chain = chain(name);
    Pose::from_iso(&chain.fk_tool(&chain.from_user(user_q))).to_string()
}

#[test]
fn cli_solves_a_pose_that_fk_confirms() {
    let pose = reachable_pose("arm6", &[10.0, 30.0, 50.0, -20.0, 40.0, 15.0]);
    let out = modarm().args(["ik", &scheme_arg("arm6"), "--pose", &pose, "--format", "json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["reached"], true);
    assert!(doc["error_mm"].as_f64().unwrap() <= 0.01);
    assert!(doc["error_deg"].as_f64().unwrap() <= 1e-5f64.to_degrees());
    let joints: Vec<String> =
        doc["joints"].as_array().unwrap().iter().map(|v| format!("{:.9}", v.as_f64().unwrap())).collect();
    // modarm fk on the answer gives back the pose.
    let fk = modarm().args(["fk", &scheme_arg("arm6"), "--joints", &joints.join(" ")]).output().unwrap();
    assert!(fk.status.success());
    let back = Pose::parse(String::from_utf8_lossy(&fk.stdout).trim()).unwrap();
    let want = Pose::parse(&pose).unwrap();
    for k in 0..3 {
        assert!((back.xyz[k] - want.xyz[k]).abs() < 0.002);
    }
}

#[test]
fn cli_human_output_and_unreachable_exit_code() {
    let pose = reachable_pose("arm6", &[0.0, 20.0, 60.0, 0.0, 40.0, 0.0]);
    modarm()
        .args(["ik", &scheme_arg("arm6"), "--pose", &pose])
        .assert()
        .success()
        .stdout(predicates::str::contains("joints").and(predicates::str::contains("iterations")));
    modarm()
        .args(["ik", &scheme_arg("arm6"), "--pose", "3000 0 0 0 0 0", "--budget-ms", "20"])
        .assert()
        .code(1)
        .stdout(predicates::str::contains("unreachable: closest").and(predicates::str::contains("joints")));
}

#[test]
fn cli_position_only_and_mask() {
    let pose = reachable_pose("arm5", &[10.0, 30.0, 50.0, -20.0, 40.0]);
    // Position only: reachable whatever the orientation asked.
    let p = Pose::parse(&pose).unwrap();
    let odd = format!("{} {} {} 11 22 33", p.xyz[0], p.xyz[1], p.xyz[2]);
    modarm().args(["ik", &scheme_arg("arm5"), "--pose", &odd, "--position-only"]).assert().success();
    modarm().args(["ik", &scheme_arg("arm5"), "--pose", &odd, "--mask", "1 1 1 0 0 0"]).assert().success();
    modarm().args(["ik", &scheme_arg("arm5"), "--pose", &odd, "--mask", "1 1 1 0 0"]).assert().code(2);
    modarm().args(["ik", &scheme_arg("arm5"), "--pose", "1 2 3"]).assert().code(2);
    modarm().args(["ik", &scheme_arg("arm6"), "--pose", &pose, "--seed", "1 2 3"]).assert().code(2);
}

#[test]
fn cli_batch_answers_one_line_per_pose() {
    let good = reachable_pose("arm6", &[5.0, 25.0, 45.0, 10.0, 30.0, -5.0]);
    let input = format!("# targets\n{good}\n3000 0 0 0 0 0\n\nnot a pose\n");
    let out = modarm()
        .args(["ik", &scheme_arg("arm6"), "--batch", "-", "--format", "json", "--budget-ms", "20"])
        .write_stdin(input.clone())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let lines: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0]["reached"], true);
    assert_eq!(lines[0]["line"], 2);
    assert_eq!(lines[1]["reached"], false);
    assert_eq!(lines[1]["ok"], false);
    // A bad line is an error record like any other, at its place.
    assert_eq!((lines[2]["type"].as_str(), lines[2]["code"].as_str()), (Some("diagnostic"), Some("E0603")));
    assert_eq!((lines[2]["file"].as_str(), lines[2]["line"].as_u64()), (Some("<stdin>"), Some(5)));
    assert!(lines[2]["message"].as_str().unwrap().contains("not"));
    let human = modarm()
        .args(["ik", &scheme_arg("arm6"), "--batch", "-", "--budget-ms", "20"])
        .write_stdin(input)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&human.stdout);
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[0].starts_with("ok "));
    assert!(rows[1].starts_with("unreachable "));
    assert!(rows[2].starts_with("error "));
}

#[test]
fn cli_bench_prints_rate_and_percentiles() {
    let out = modarm().args(["ik", &scheme_arg("arm6"), "--bench", "20", "--format", "json"]).output().unwrap();
    assert!(out.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["targets"], 20);
    for k in ["rate", "mean_us", "median_us", "p99_us"] {
        assert!(doc[k].is_number(), "{k}");
    }
    modarm()
        .args(["ik", &scheme_arg("arm5"), "--bench", "20", "--position-only"])
        .assert()
        .success()
        .stdout(predicates::str::contains("solved").and(predicates::str::contains("median")));
}

#[test]
fn a_larger_iteration_budget_never_gives_a_worse_closest_answer() {
    // The default budget counts iterations: the attempts are a fixed
    // sequence and the best is kept, so the same call gives the same
    // joints and more iterations can only get closer.
    for name in ["arm6", "arm5"] {
        let chain = chain(name);
        let mask = mask_for(&chain);
        let target = Iso::translation(3000.0, 500.0, 400.0) * Iso::rotation(Vector3::new(0.3, 0.0, 0.0));
        let mut last = f64::INFINITY;
        for cap in [50, 500, 3000, 12_000] {
            let opts = IkOptions { mask, max_iterations: cap, ..IkOptions::default() };
            let sol = chain.ik(&target, &chain.mid(), &opts).unwrap();
            let again = chain.ik(&target, &chain.mid(), &opts).unwrap();
            assert_eq!(sol.q, again.q, "{name} at {cap} iterations");
            assert!(!sol.report.reached);
            let r = &sol.report;
            let cost = (r.position_error / opts.length_scale).powi(2) + r.orientation_error.powi(2);
            assert!(cost <= last * (1.0 + 1e-12), "{name}: {cap} iterations got {cost}, fewer got {last}");
            last = cost;
        }
    }
}

#[test]
fn cli_unreachable_answer_is_the_same_bytes_every_run() {
    let run = || {
        modarm()
            .args(["ik", &scheme_arg("arm6"), "--pose", "3000 0 0 0 0 0", "--max-iterations", "4000"])
            .output()
            .unwrap()
    };
    let (a, b) = (run(), run());
    assert_eq!(a.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&a.stdout).contains("unreachable: closest"));
    assert_eq!(a.stdout, b.stdout);
    let out =
        modarm().args(["ik", &scheme_arg("arm6"), "--pose", "0 0 0 0 0 0", "--max-iterations", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("1..=100000000"));
}
