//! `modarm design` and `reach --payload` (issue 17): the search finds arms
//! that really reach targets made from a shipped scheme (checked here by
//! FK, IK and collision, not by the design code), shards merge into the
//! unsharded result, a payload shrinks a reach map, and impossible
//! requests get their codes.

use std::collections::BTreeSet;

use modarm::catalog::default_catalog;
use modarm::cell::Cell;
use modarm::diag::Source;
use modarm::kinematics::ik::{IkOptions, Mask};
use modarm::kinematics::Pose;

use crate::common::{self, json_lines, run, write};
use modarm::design::{Design, Request};
use modarm::space::Space;
use rand::{Rng, SeedableRng};

/// Tool points of two rotation modules (the second crossed) at joint
/// values (deg): targets the smallest search reaches.
fn two_modules(joints: &[[f64; 2]]) -> Vec<Pose> {
    let text =
        "Scheme(name: \"r2\", modules: [(type: 1, place: 1, orientation: 1), (type: 1, place: 1, orientation: 2)])";
    let cell = Cell::load(&Source::new("r2.ron", text), default_catalog()).unwrap();
    joints.iter().map(|q| Pose::from_iso(&cell.chain.fk_tool(&[q[0].to_radians(), q[1].to_radians()]))).collect()
}

fn targets_file(dir: &tempfile::TempDir, poses: &[Pose], position_only: bool) -> String {
    let mut text = String::from("# from an arm's FK\n");
    for p in poses {
        let [x, y, z] = p.xyz;
        let [a, b, c] = p.rpy;
        if position_only {
            text.push_str(&format!("{x:.4} {y:.4} {z:.4}\n"));
        } else {
            text.push_str(&format!("{x:.4} {y:.4} {z:.4} {a:.4} {b:.4} {c:.4}\n"));
        }
    }
    write(dir, "targets.txt", text)
}

/// Targets made by a scheme's FK: its tool place (no tool offset, its
/// matrix as `design` builds it: home at zero, catalogue collision rules)
/// at joint values drawn within the scheme file's limits from `seed`,
/// kept where the arm is free of collisions (as `design` checks it and in
/// its own cell) and holds its own weight within the rated torques (no
/// payload: the README's example has none). The lines of a targets file,
/// each with the joints (deg) in a comment.
fn fk_targets(file: &str, n: usize, seed: u64) -> String {
    let path = common::root().join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let cell = Cell::load(&Source::new(file, text), default_catalog()).unwrap();
    let cols = cell.scheme.modules.clone();
    let space = Space::new(default_catalog(), cols.len(), None, None).unwrap();
    let (scheme, geometry) = space.check(&cols, true).expect("a realisable canonical scheme");
    let chain = modarm::kinematics::Chain::build(&default_catalog(), &scheme).unwrap();
    let (mut as_designed, mut own) = (geometry.checker(), cell.checker());
    let mut hold = modarm::sim::hold::Hold::new(&chain);
    let mut rng = rand::rngs::SmallRng::seed_from_u64(seed);
    let mut out = format!(
        "# {n} poses of {}'s tool place (`{}`) at random joints, seed {seed}: x y z rx ry rz\n",
        cell.scheme.name, scheme.name
    );
    let mut kept = 0;
    while kept < n {
        let q: Vec<f64> = cell.chain.joints.iter().map(|j| rng.gen_range(j.min..=j.max)).collect();
        if as_designed.collides(&q) || own.collides(&q) || !hold.at(&q, None).within_rated {
            continue;
        }
        let Pose { xyz: [x, y, z], rpy: [a, b, c] } = Pose::from_iso(&chain.fk_tool(&q));
        let joints: Vec<String> = chain.to_user(&q).iter().map(|v| format!("{v:.1}")).collect();
        out.push_str(&format!("{x:.3} {y:.3} {z:.3} {a:.3} {b:.3} {c:.3}  # joints {}\n", joints.join(" ")));
        kept += 1;
    }
    out
}

/// The design figure's targets (README): 5 of arm6's, seed 17.
const ARM6_TARGETS: &str = "examples/arm6-targets.txt";

#[test]
fn the_arm6_targets_are_poses_arm6_reaches_holds_and_clears() {
    let made = fk_targets("schemes/arm6.ron", 5, 17);
    let path = common::root().join(ARM6_TARGETS);
    if std::env::var_os("MODARM_UPDATE_GOLDEN").is_some_and(|v| v == "1") {
        std::fs::write(&path, &made).unwrap();
    }
    assert_eq!(std::fs::read_to_string(&path).unwrap(), made, "regenerate with MODARM_UPDATE_GOLDEN=1");
    // The search's own evaluation accepts arm6 there: a full search finds
    // an arm of at most its 8 modules.
    let targets = modarm::design::targets::read(&Source::new(ARM6_TARGETS, made), false).unwrap();
    let req = Request {
        targets,
        position_only: false,
        payload: None,
        max_modules: 8,
        types: None,
        joints: None,
        top: 1,
        shard: (1, 1),
        scout: false,
        deadline: None,
    };
    let design = Design::new(default_catalog(), req).unwrap();
    let arm6 = Cell::load(
        &Source::new("arm6", std::fs::read_to_string(common::root().join("schemes/arm6.ron")).unwrap()),
        default_catalog(),
    )
    .unwrap();
    let space = Space::new(default_catalog(), 8, None, None).unwrap();
    let (scheme, geometry) = space.check(&arm6.scheme.modules, true).unwrap();
    let found = design.evaluate(&scheme, &geometry).expect("arm6 reaches, holds and clears its own targets");
    assert_eq!((found.modules(), found.joints), (8, 6));
}

/// Three targets of a 3-module arm with a link (rotation, extension,
/// crossed rotation), made by [`fk_targets`] from its scheme in `dir`.
fn r3_targets(dir: &tempfile::TempDir) -> String {
    let scheme = write(
        dir,
        "r3.ron",
        "Scheme(name: \"r3\", modules: [(type: 1, place: 1, orientation: 1), (type: 2, place: 1, orientation: 1), (type: 1, place: 1, orientation: 2)])",
    );
    fk_targets(&scheme, 3, 5)
}

#[test]
fn design_finds_a_known_reachable_arm_with_an_extension() {
    // Targets of a 3-module arm with a link (rotation, extension, crossed
    // rotation): the search of up to 3 modules finds an arm of at most 3.
    let dir = tempfile::tempdir().unwrap();
    let text = r3_targets(&dir);
    let targets = write(&dir, "targets.txt", text.clone());
    let out = run(&[
        "design",
        "--targets",
        &targets,
        "--types",
        "1,2",
        "--max-modules",
        "3",
        "--top",
        "1",
        "--format",
        "json",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let best = &json_lines(out.stdout.as_bytes())[0];
    assert!(best["modules"].as_u64().unwrap() <= 3, "{best}");
    // Its solutions put its tool on every target (FK here, not the search's).
    let found = modarm::design::Found::from_record(best).unwrap();
    let chain = modarm::kinematics::Chain::build(&default_catalog(), &found.scheme()).unwrap();
    let poses = modarm::design::targets::read(&Source::new("t", text), false).unwrap();
    for (t, sol) in poses.iter().zip(&found.solutions) {
        let q: Vec<f64> = sol.iter().zip(&chain.joints).map(|(v, j)| j.from_user(*v)).collect();
        let (mm, rad) = modarm::kinematics::ik::pose_error(&chain.fk_tool(&q), &t.iso(), &Mask::FULL);
        assert!(mm < 0.2 && rad < 2e-3, "{}: {mm} mm, {rad} rad off line {}", found.name, t.line);
    }
}

/// The small search of these tests: rotation modules only, up to 3.
const SMALL: [&str; 6] = ["--types", "1", "--max-modules", "3", "--top", "2"];

// Targets of a shipped scheme (arm6: the README's figure) take a release
// build; in a debug test, those of a two-module arm, full poses.
#[test]
fn design_finds_an_arm_that_really_reaches_targets_made_by_fk() {
    let dir = tempfile::tempdir().unwrap();
    let poses = two_modules(&[[20.0, 30.0], [-30.0, 45.0], [60.0, -20.0]]);
    let targets = targets_file(&dir, &poses, false);
    let out_dir = dir.path().join("arms");
    let mut args = vec!["design", "--targets", &targets, "--format", "json"];
    args.extend(SMALL);
    args.extend(["-o", out_dir.to_str().unwrap()]);
    let out = run(&args);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let records = json_lines(out.stdout.as_bytes());
    assert!(!records.is_empty());
    let best = &records[0];
    assert_eq!(best["type"], "design");
    assert_eq!(best["rank"], 1);
    // At most as many modules as the arm the targets come from.
    let modules = best["modules"].as_u64().unwrap();
    assert!(modules <= 2, "{modules}");
    // Ranked: modules, then utilisation, then cycle.
    let key = |r: &serde_json::Value| {
        (r["modules"].as_u64().unwrap(), r["utilisation_pct"].as_f64().unwrap(), r["cycle_s"].as_f64().unwrap())
    };
    for w in records.windows(2) {
        assert!(key(&w[0]) <= key(&w[1]), "{} before {}", w[0], w[1]);
    }
    // The written scheme, checked on its own: its solutions put the tool
    // on every target, within limits, free of collisions; IK from home
    // reaches every target too.
    let name = best["name"].as_str().unwrap();
    let ron = out_dir.join(format!("{name}.ron"));
    assert!(out_dir.join(format!("{name}-assembly.png")).is_file());
    let text = std::fs::read_to_string(&ron).unwrap();
    let cell = Cell::load(&Source::new(ron.display().to_string(), text), default_catalog()).expect("a valid scheme");
    let chain = &cell.chain;
    let mut checker = cell.checker();
    let solutions = best["solutions"].as_array().unwrap();
    assert_eq!(solutions.len(), poses.len());
    let opts = IkOptions { tol_mm: 0.1, tol_rad: 1e-3, ..IkOptions::default() };
    for (pose, sol) in poses.iter().zip(solutions) {
        let q: Vec<f64> =
            sol.as_array().unwrap().iter().zip(&chain.joints).map(|(v, j)| j.from_user(v.as_f64().unwrap())).collect();
        assert!(chain.out_of_limits(&q).is_none());
        assert!(!checker.collides(&q), "{name} collides at {sol}");
        let (mm, rad) = modarm::kinematics::ik::pose_error(&chain.fk_tool(&q), &pose.to_iso(), &Mask::FULL);
        assert!(mm < 0.2 && rad < 2e-3, "{name}: {mm} mm, {rad} rad off {pose}");
        let ik = chain.ik(&pose.to_iso(), &chain.home(), &opts).unwrap();
        assert!(ik.report.reached, "{name}: IK from home misses {:?}", pose.xyz);
    }
}

/// The search of the merge test: rotation modules only, up to 2.
const TINY: [&str; 6] = ["--types", "1", "--max-modules", "2", "--top", "4"];

#[test]
fn the_merge_of_all_shards_equals_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let targets = targets_file(&dir, &two_modules(&[[20.0, 30.0], [-30.0, 45.0]]), true);
    let search = |extra: &[&str]| {
        let mut a = vec!["design", "--targets", &targets, "--position-only", "--format", "json"];
        a.extend(TINY);
        a.extend(extra.iter().copied());
        let out = run(&a);
        assert_eq!(out.code, 0, "{}", out.stderr);
        out.stdout
    };
    let whole = search(&[]);
    assert!(json_lines(whole.as_bytes()).len() >= 2, "{whole}");
    assert!(json_lines(whole.as_bytes()).iter().all(|r| r["proved"] == true), "{whole}");
    let mut parts = Vec::new();
    for k in 1..=3 {
        parts.push(write(&dir, &format!("part{k}.jsonl"), search(&["--shard", &format!("{k}/3")])));
    }
    let mut merge = vec!["design", "--merge"];
    merge.extend(parts.iter().map(String::as_str));
    merge.extend(["--top", "4", "--format", "json"]);
    let out = run(&merge);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.stdout, whole);
    // In any order of the files; the human table alike.
    parts.reverse();
    let mut merge = vec!["design", "--top", "4", "--merge"];
    merge.extend(parts.iter().map(String::as_str));
    assert_eq!(run(&merge).stdout, {
        let mut a = vec!["design", "--targets", &targets, "--position-only"];
        a.extend(TINY);
        run(&a).stdout
    });
    // A file that is not a shard's output is refused with its line.
    let bad = write(&dir, "bad.jsonl", "{\"type\":\"reach\"}\n");
    let out = run(&["design", "--merge", &bad]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("bad.jsonl:1: not a `design` record"), "{}", out.stderr);
}

#[test]
fn nothing_found_is_exit_1_with_what_to_try() {
    let dir = tempfile::tempdir().unwrap();
    // 3 m away: no arm of up to 3 modules gets there (cut by reach).
    let targets = write(&dir, "far.txt", "3000 0 300\n");
    let out = run(&["design", "--targets", &targets, "--position-only", "--types", "1", "--max-modules", "3"]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(out.stdout.is_empty());
    assert!(out.stderr.contains("no arm of up to 3 modules"), "{}", out.stderr);
    // Every chain was cut by the reach bound: none needed IK.
    assert!(out.stderr.contains(" 0 arms solved"), "{}", out.stderr);
}

/// (code, line, col) of each diagnostic record of a JSON run.
fn codes(out: &common::Out) -> Vec<(String, u64, u64)> {
    json_lines(out.stdout.as_bytes())
        .iter()
        .map(|r| {
            (r["code"].as_str().unwrap().to_string(), r["line"].as_u64().unwrap_or(0), r["col"].as_u64().unwrap_or(0))
        })
        .collect()
}

#[test]
fn impossible_requests_and_bad_targets_get_their_codes() {
    let dir = tempfile::tempdir().unwrap();
    let ok = write(&dir, "ok.txt", "200 0 300 0 0 0\n");
    let cases: Vec<(Vec<&str>, &str, i32)> = vec![
        (vec!["--types", ""], "E0420", 2),
        (vec!["--types", "1,x"], "E0420", 2),
        (vec!["--types", "9"], "E0420", 2),
        (vec!["--max-modules", "0"], "E0421", 2),
        (vec!["--max-modules", "9", "--types", "1"], "E0422", 2),
        (vec!["--payload", "-1"], "E0426", 2),
        (vec!["--payload", "nan"], "E0426", 2),
    ];
    for (extra, code, exit) in cases {
        let mut a = vec!["design", "--targets", &ok, "--format", "json"];
        a.extend(extra.iter().copied());
        let out = run(&a);
        assert_eq!(out.code, exit, "{extra:?}: {}", out.stderr);
        assert_eq!(codes(&out).first().map(|c| c.0.as_str()), Some(code), "{extra:?}: {}", out.stdout);
        // The human form names the code and what would be valid.
        let mut a = vec!["design", "--targets", &ok];
        a.extend(extra.iter().copied());
        let human = run(&a);
        assert!(human.stderr.contains(&format!("error[{code}]")), "{extra:?}: {}", human.stderr);
        assert!(human.stderr.contains("help:"), "{extra:?}: {}", human.stderr);
    }
    // The targets file: unreadable, empty, malformed and out of range,
    // each at its line and column.
    let missing = dir.path().join("missing.txt");
    let out = run(&["design", "--targets", missing.to_str().unwrap(), "--format", "json"]);
    assert_eq!((out.code, codes(&out)[0].0.as_str()), (2, "E0423"), "{}", out.stdout);
    let empty = write(&dir, "empty.txt", "# nothing yet\n\n");
    let out = run(&["design", "--targets", &empty, "--format", "json"]);
    assert_eq!((out.code, codes(&out)[0].0.as_str()), (1, "E0423"));
    let bad = write(&dir, "bad.txt", "200 0 300 0 0 0\n200 0 x 0 0 0\n1 2 3\n1 2 3 0 0 inf\n1e9 0 0 0 0 0\n");
    let out = run(&["design", "--targets", &bad, "--format", "json"]);
    assert_eq!(out.code, 1);
    let want: Vec<(String, u64, u64)> =
        [("E0424", 2, 7), ("E0424", 3, 1), ("E0425", 4, 11), ("E0425", 5, 1)].map(|(c, l, k)| (c.into(), l, k)).into();
    assert_eq!(codes(&out), want);
    let human = run(&["design", "--targets", &bad]);
    assert!(human.stderr.contains("error[E0424]: ") && human.stderr.contains("bad.txt:2:7"), "{}", human.stderr);
}

/// Voxel centres of planar3's map (50 mm, 20,000 draws) with `extra` flags.
fn voxels(extra: &[&str]) -> (BTreeSet<(i64, i64, i64)>, String) {
    let mut a = vec!["reach", "schemes/planar3.ron", "--resolution", "50", "--samples", "20000", "--format", "csv"];
    a.extend(extra.iter().copied());
    let out = run(&a);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let set = out
        .stdout
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0].round() as i64, v[1].round() as i64, v[2].round() as i64)
        })
        .collect();
    (set, out.stderr)
}

#[test]
fn a_payload_shrinks_the_reach_map_and_poses_over_rated_drop_out() {
    let (free, _) = voxels(&[]);
    let (light, _) = voxels(&["--payload", "0"]);
    let (heavy, _) = voxels(&["--payload", "1"]);
    assert!(heavy.is_subset(&light) && light.is_subset(&free));
    assert!(heavy.len() < light.len(), "{} of {}", heavy.len(), light.len());
    // Planar3 stretched out sideways: over its rated torques with 1 kg
    // (as `torque` computes it), so the voxel of its tool point is out
    // of the map that holds 1 kg and in the free one.
    let torque = run(&["torque", "schemes/planar3.ron", "--joints", "90 0 0", "--payload", "1", "--format", "json"]);
    let rec = &json_lines(torque.stdout.as_bytes())[0];
    let over = rec["joints"].as_array().unwrap().iter().any(|j| j["utilisation_pct"].as_f64().unwrap() > 100.0);
    assert!(over, "{rec}");
    let fk = run(&["fk", "schemes/planar3.ron", "--joints", "90 0 0", "--format", "json"]);
    let p = &json_lines(fk.stdout.as_bytes())[0]["tool"]["position_mm"];
    let p: Vec<f64> = p.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let holds = |set: &BTreeSet<(i64, i64, i64)>| {
        set.iter().any(|c| {
            (c.0 as f64 - p[0]).abs() <= 25.0 && (c.1 as f64 - p[1]).abs() <= 25.0 && (c.2 as f64 - p[2]).abs() <= 25.0
        })
    };
    assert!(holds(&free), "the stretched pose's voxel {p:?} is in the free map");
    assert!(!holds(&heavy), "the stretched pose's voxel {p:?} is excluded with 1 kg");
    // The output says so; without ratings, a note instead.
    let out = run(&["reach", "schemes/planar3.ron", "--resolution", "50", "--samples", "2000", "--payload", "1"]);
    assert!(out.stdout.contains("1 kg held within every joint's rated torque"), "{}", out.stdout);
    let unrated = [
        "--catalog",
        common::UNRATED_CATALOG,
        "reach",
        "schemes/planar3.ron",
        "--resolution",
        "50",
        "--samples",
        "2000",
        "--payload",
        "1",
        "--format",
        "json",
    ];
    let out = run(&unrated);
    let rec = &json_lines(out.stdout.as_bytes())[0];
    assert_eq!((rec["payload_kg"].as_f64(), rec["payload_checked"].as_bool()), (Some(1.0), Some(false)));
    let out = run(&["reach", "schemes/planar3.ron", "--payload", "-2"]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("error[E0426]"), "{}", out.stderr);
}

#[test]
fn the_scout_finds_arms_the_exact_search_accepts_and_changes_no_result() {
    // The r3 targets (rotation, extension, crossed rotation): the scout's
    // arms are canonical arms of the space that the exact search's own
    // test accepts as they are, the same on one thread as on two; and the
    // search's result is the same with the scout beside it as without.
    let dir = tempfile::tempdir().unwrap();
    let text = r3_targets(&dir);
    let targets = modarm::design::targets::read(&Source::new("t", text), false).unwrap();
    let req = |scout: bool| Request {
        targets: targets.clone(),
        position_only: false,
        payload: None,
        max_modules: 3,
        types: Some(vec![1, 2]),
        joints: None,
        top: 2,
        shard: (1, 1),
        scout,
        deadline: None,
    };
    let scouted = Design::new(default_catalog(), req(true)).unwrap();
    let arms = scouted.scout_alone();
    assert!(!arms.is_empty());
    for arm in &arms {
        let space = Space::new(default_catalog(), arm.modules(), Some(&[1, 2]), None).unwrap();
        let (scheme, geometry) = space.canonical(&arm.scheme().modules).expect("realisable in the space");
        assert_eq!(scheme.name, arm.name, "the scout's arm is in canonical form");
        assert_eq!(scouted.evaluate(&scheme, &geometry).as_ref(), Some(arm));
    }
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    assert_eq!(one.install(|| scouted.scout_alone()), arms, "the same arms on one thread");
    let with = scouted.run(|_| {});
    let without = Design::new(default_catalog(), req(false)).unwrap().run(|_| {});
    assert_eq!(with.found, without.found);
    assert!(!with.found.is_empty() && with.stopped.is_none());
}

#[test]
fn a_time_limit_stops_the_search_with_the_best_seen() {
    let dir = tempfile::tempdir().unwrap();
    let targets = targets_file(&dir, &two_modules(&[[20.0, 30.0], [-30.0, 45.0]]), true);
    // Seven modules of two types and a top no level fills: far more than
    // two seconds of search.
    let started = std::time::Instant::now();
    let out = run(&[
        "design",
        "--targets",
        &targets,
        "--position-only",
        "--types",
        "1,2",
        "--max-modules",
        "7",
        "--top",
        "100000",
        "--time-limit",
        "2",
        "--format",
        "json",
    ]);
    assert!(started.elapsed().as_secs() < 60, "{:?}", started.elapsed());
    assert!(out.stderr.contains("stopped by --time-limit after"), "{}", out.stderr);
    // What was seen in the time (the scout's arm, or the first levels'),
    // ranked as ever; a slow machine may have seen none yet.
    let records = json_lines(out.stdout.as_bytes());
    if out.code == 0 {
        assert!(out.stderr.contains("not proved the fewest"), "{}", out.stderr);
        let modules: Vec<u64> = records.iter().map(|r| r["modules"].as_u64().unwrap()).collect();
        assert!(!modules.is_empty() && modules.windows(2).all(|w| w[0] <= w[1]) && modules[0] <= 7, "{modules:?}");
        // A script reads it too: every record says it is not proved, and
        // a merge of them stays unproved.
        assert!(records.iter().all(|r| r["proved"] == false), "{}", out.stdout);
        let stopped = write(&dir, "stopped.jsonl", &out.stdout);
        let merged = run(&["design", "--merge", &stopped, "--format", "json"]);
        assert_eq!(merged.code, 0, "{}", merged.stderr);
        assert!(json_lines(merged.stdout.as_bytes()).iter().all(|r| r["proved"] == false), "{}", merged.stdout);
    } else {
        assert_eq!(out.code, 1, "{}", out.stderr);
        assert!(out.stderr.contains("no arm found so far") && records.is_empty(), "{}", out.stderr);
    }
    // Nothing found in the time is no claim that nothing exists: a point
    // under the floor, within reach (so not cut), found by no arm.
    let under = write(&dir, "under.txt", "200 0 -100\n");
    let out = run(&[
        "design",
        "--targets",
        &under,
        "--position-only",
        "--types",
        "1,2",
        "--max-modules",
        "7",
        "--time-limit",
        "1",
    ]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(out.stderr.contains("no arm found so far: give it more time"), "{}", out.stderr);
    assert!(!out.stderr.contains("no arm of up to"), "{}", out.stderr);
    // Bad limits are refused with what would be valid.
    for bad in ["0", "-1", "nan", "inf", "1e9"] {
        let out = run(&["design", "--targets", &targets, "--position-only", "--time-limit", bad]);
        assert_eq!(out.code, 2, "{bad}: {}", out.stderr);
        assert!(out.stderr.contains("give seconds in (0, 86400]"), "{bad}: {}", out.stderr);
    }
    let out = run(&["design", "--targets", &targets, "--time-limit", "5", "--shard", "1/2"]);
    assert_eq!(out.code, 2, "{}", out.stderr);
}
