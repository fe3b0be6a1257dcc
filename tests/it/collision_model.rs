//! The collision engine on the example schemes: the folding snake is
//! clean at home and collides folded, swept motions catch what lies
//! between clean end poses, adjacent pairs are never reported, obstacles
//! and the floor are.

use modarm::catalog::default_catalog;
use modarm::cell::{Cell, CellError};
use modarm::collision::{Check, Checker, Other};
use modarm::diag::Source;
use modarm::scheme::{load, Scheme};

fn scheme_text(file: &str) -> String {
    std::fs::read_to_string(format!("{}/schemes/{file}", env!("CARGO_MANIFEST_DIR"))).expect("example scheme")
}

fn scheme(text: &str) -> Scheme {
    load(&Source::new("test.ron", text.to_string()), &default_catalog()).expect("valid scheme")
}

fn model(file: &str) -> Checker {
    model_of(&scheme(&scheme_text(file)))
}

fn model_of(s: &Scheme) -> Checker {
    Checker::build(&default_catalog(), s).expect("compiles")
}

fn q(m: &Checker, user: &[f64]) -> Vec<f64> {
    m.chain.from_user(user)
}

/// The first colliding fraction of the motion `qa` -> `qb` in a plain
/// pose-by-pose scan of `steps` steps.
fn first_dense_contact(m: &mut Checker, qa: &[f64], qb: &[f64], steps: usize) -> Option<f64> {
    (0..=steps).map(|k| k as f64 / steps as f64).find(|s| {
        let qs: Vec<f64> = qa.iter().zip(qb).map(|(x, y)| x + (y - x) * s).collect();
        m.collides(&qs)
    })
}

#[test]
fn folding_is_clean_at_home_and_collides_folded() {
    let mut m = model("folding.ron");
    let home = m.chain.home();
    assert!(m.check(&home).is_empty(), "home: {:?}", m.check(&home));
    let folded = q(&m, &[0.0, 170.0, 170.0, 0.0]);
    let contacts = m.check(&folded).to_vec();
    // The first and the third rotation modules meet, and overlap.
    let c = contacts
        .iter()
        .find(|c| c.kind == Check::Shape && c.a.module == 1 && matches!(c.b, Other::Module(b) if b.module == 5))
        .expect("module 1 meets module 5");
    assert!(c.distance < 0.0, "they overlap: {}", c.distance);
    // Closest points: for overlaps, the deepest points, that far apart along the separating axis.
    let [pa, pb] = c.points;
    assert!(pa.iter().chain(&pb).all(|v| v.is_finite()));
    // The paper's check sees it too.
    let centres = m.centre_check(&folded).to_vec();
    assert!(centres.iter().any(|c| c.kind == Check::Centre && c.distance < m.min_centre_distance));
    assert!(m.collides(&folded));
}

#[test]
fn shape_distances_of_a_folded_pair_are_exact() {
    // Folded at 160/160 the couplings of modules 1 and 5 are a few mm
    // apart; --all lists every pair with its exact distance.
    let mut m = model("folding.ron");
    let all = m.all_distances(&q(&m, &[0.0, 160.0, 160.0, 0.0]));
    let d = all
        .iter()
        .filter(|c| c.kind == Check::Shape && c.a.module == 1 && matches!(c.b, Other::Module(b) if b.module == 5))
        .map(|c| c.distance)
        .fold(f64::INFINITY, f64::min);
    assert!(d > 2.0 && d < 5.0, "closest pair of modules 1 and 5: {d}");
    for c in &all {
        let [a, b] = c.points;
        if c.kind == Check::Shape && c.distance > 0.0 {
            let gap = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!((gap - c.distance).abs() < 1e-3, "points {gap} apart, distance {}", c.distance);
        }
    }
}

#[test]
fn adjacent_modules_are_never_reported() {
    for file in ["folding.ron", "arm6.ron", "arm8.ron", "scara4.ron", "planar3.ron", "arm5.ron"] {
        let mut m = model(file);
        let n = m.chain.dof();
        let mut seed = 7u64;
        for _ in 0..200 {
            let user: Vec<f64> = m
                .chain
                .joints
                .iter()
                .map(|j| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    let t = (seed >> 11) as f64 / (1u64 << 53) as f64;
                    j.to_user(j.min + (j.max - j.min) * t)
                })
                .collect();
            assert_eq!(user.len(), n);
            let qq = m.chain.from_user(&user);
            let mut seen = m.check(&qq).to_vec();
            seen.extend(m.all_distances(&qq));
            for c in &seen {
                if let Other::Module(b) = c.b {
                    assert!(b.module >= c.a.module + 2, "{file}: modules {} and {} reported", c.a.module, b.module);
                }
            }
        }
    }
}

#[test]
fn a_motion_through_a_fold_is_caught_with_its_fraction() {
    let mut m = model("folding.ron");
    let start = q(&m, &[0.0, -160.0, -140.0, 0.0]);
    let end = q(&m, &[0.0, -160.0, -90.0, 0.0]);
    assert!(m.check(&start).is_empty() && m.check(&end).is_empty(), "both end poses are clean");
    let sweep = m.sweep(&start, &end, 2.0);
    let first = sweep.first.expect("the motion passes through a collision");
    assert!(first.fraction > 0.0 && first.fraction < 0.5, "fraction {}", first.fraction);
    assert!(first.contacts.iter().any(|c| c.kind == Check::Shape && c.a.module == 1));
    // The reported pose is the first contact: a little earlier is clean.
    let before: Vec<f64> = start.iter().zip(&end).map(|(a, b)| a + (b - a) * (first.fraction - 0.01)).collect();
    assert!(m.check(&before).is_empty());
    // A clean motion stays clean.
    let home = m.chain.home();
    let bent = q(&m, &[30.0, 40.0, -40.0, 20.0]);
    assert!(m.check(&bent).is_empty());
    assert!(!m.sweep(&home, &bent, 2.0).collides());
}

#[test]
fn swept_checks_agree_with_dense_sampling() {
    // Finer than the resolution, a plain pose-by-pose scan finds the same
    // first contact (within the resolution) on several motions.
    let mut m = model("folding.ron");
    let motions = [
        ([0.0, -160.0, -140.0, 0.0], [0.0, -160.0, -90.0, 0.0]),
        ([0.0, 0.0, 0.0, 0.0], [0.0, 170.0, 170.0, 0.0]),
        ([-60.0, 120.0, 30.0, 0.0], [60.0, 150.0, 150.0, 90.0]),
        ([0.0, 20.0, 20.0, 0.0], [0.0, 150.0, 140.0, 0.0]),
    ];
    for (a, b) in motions {
        let (qa, qb) = (q(&m, &a), q(&m, &b));
        let sweep = m.sweep(&qa, &qb, 2.0);
        let dense = first_dense_contact(&mut m, &qa, &qb, 4000);
        match (sweep.first.as_ref().map(|f| f.fraction), dense) {
            (None, None) => {}
            (Some(f), Some(d)) => {
                assert!((f - d).abs() < 0.02, "{a:?}->{b:?}: swept {f}, dense {d}")
            }
            (f, d) => panic!("{a:?}->{b:?}: swept {f:?}, dense {d:?}"),
        }
    }
}

#[test]
fn obstacles_and_the_floor_are_reported() {
    let text = scheme_text("arm6.ron");
    let mut s = scheme(&text);
    let mut m = model_of(&s);
    // Something below the floor: tip the arm over.
    let mut found_floor = false;
    for j2 in [90.0, -90.0, 110.0, -110.0] {
        let mut user = m.chain.to_user(&m.chain.home());
        user[1] = j2;
        let qq = m.chain.from_user(&user);
        if m.chain.out_of_limits(&qq).is_some() {
            continue;
        }
        if m.check(&qq).iter().any(|c| c.kind == Check::Floor && c.distance < 0.0 && c.b == Other::Floor) {
            found_floor = true;
        }
    }
    assert!(found_floor, "tipping arm6 over puts something below the floor");
    // An obstacle around the tool point at home (80 mm beyond the last face).
    let tool = m.chain.fk_tool(&m.chain.home()).translation.vector;
    s.obstacles.push(modarm::scheme::Obstacle {
        name: "fixture".into(),
        shape: modarm::catalog::Shape::Sphere { center: [tool.x, tool.y, tool.z], radius: 90.0 },
    });
    let mut m = model_of(&s);
    let home = m.chain.home();
    let hits = m.check(&home).to_vec();
    let fixture = s.obstacles.len() - 1;
    let hit = hits
        .iter()
        .find(|c| c.kind == Check::Obstacle && c.b == Other::Obstacle(fixture))
        .expect("the obstacle is hit");
    assert_eq!(hit.a.module, m.chain.module_count() - 1, "the last module meets it");
    assert!((hit.distance + 10.0).abs() < 1e-6, "overlap 10 mm: {}", hit.distance);
    let report = m.report(&home, &hits);
    assert!(report.collides);
    assert!(report.contacts.iter().any(|c| c.b.name == "fixture"));
}

#[test]
fn allowed_pairs_are_not_reported() {
    let text = scheme_text("folding.ron").replace(
        "collision: (min_centre_distance: 70, clearance: 2),",
        "collision: (min_centre_distance: 70, clearance: 2, allowed: [(1, 5)]),",
    );
    let mut m = model_of(&scheme(&text));
    let folded = q(&m, &[0.0, 170.0, 170.0, 0.0]);
    for c in m.check(&folded) {
        if let Other::Module(b) = c.b {
            assert!(!(c.a.module == 1 && b.module == 5), "allowed pair reported: {c:?}");
        }
    }
}

#[test]
fn validation_rejects_overlap_and_floor_at_home() {
    // The home-pose rules are the cell's: loading the scheme alone builds
    // no collision geometry and accepts it.
    let catalog = default_catalog();
    let cell = |name: &str, text: String| Cell::load(&Source::new(name, text), catalog.clone());
    let invalid = |r: Result<Cell, CellError>| match r {
        Err(CellError::Invalid(report)) => serde_json::to_string(&report.to_json()).unwrap(),
        other => panic!("not a located problem: {other:?}"),
    };
    let folded = scheme_text("folding.ron").replace("home: [0, 0, 0, 0]", "home: [0, 170, 170, 0]");
    assert!(load(&Source::new("folded.ron", folded.clone()), &catalog).is_ok());
    let json = invalid(cell("folded.ron", folded));
    assert!(json.contains("E0315"), "{json}");
    let tipped = scheme_text("folding.ron").replace("home: [0, 0, 0, 0]", "home: [0, 170, 0, 0]");
    let json = invalid(cell("tipped.ron", tipped));
    assert!(json.contains("E0316"), "{json}");
    for file in ["folding.ron", "arm5.ron", "arm6.ron", "arm8.ron", "planar3.ron", "scara4.ron"] {
        assert!(cell(file, scheme_text(file)).is_ok(), "{file} is valid at home");
    }
}

#[test]
fn distances_agree_with_bodies_posed_by_the_chains_fk() {
    use modarm::collision::{distance, Posed};
    use modarm::kinematics::Frames;
    let mut m = model("arm8.ron");
    let qq = q(&m, &[150.0, -60.0, 80.0, 120.0, -45.0, 100.0, -90.0, 30.0]);
    let mut frames = Frames::new(&m.chain);
    m.chain.fk_all(&qq, &mut frames);
    let all = m.all_distances(&qq);
    let posed = |b: usize| {
        let body = &m.bodies[b];
        Posed::new(&body.shape, frames.part(body.module, body.part))
    };
    let mut compared = 0;
    for c in &all {
        match (c.kind, c.b) {
            (Check::Shape, Other::Module(b)) => {
                let d = distance(&posed(c.a.item), &posed(b.item)).distance;
                assert!((d - c.distance).abs() < 1e-4, "{d} vs {}", c.distance);
                compared += 1;
            }
            (Check::Floor, _) => assert!((posed(c.a.item).min_z() - c.distance).abs() < 1e-9),
            _ => {}
        }
    }
    assert!(compared > 100);
    // The centre check uses the chain's centres.
    for c in all.iter().filter(|c| c.kind == Check::Centre) {
        let p = m.chain.centre(&frames, c.a.item);
        assert!((p.x - c.points[0][0]).abs() + (p.y - c.points[0][1]).abs() + (p.z - c.points[0][2]).abs() < 1e-9);
    }
}

#[test]
fn the_centre_check_agrees_with_brute_force_at_random_poses() {
    // Independently of the engine's layout and single-precision screen:
    // every centre from the chain's own FK, every pair the rules check.
    use modarm::collision::checked_pair;
    use modarm::kinematics::Frames;
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
    for file in ["arm6.ron", "arm8.ron", "arm5.ron", "planar3.ron", "scara4.ron", "folding.ron"] {
        // The shipped minimum, and ones that make contacts common or rare.
        for min in [None, Some(150.0), Some(5.0)] {
            let mut s = scheme(&scheme_text(file));
            if let Some(min) = min {
                s.collision.min_centre_distance = min;
            }
            let mut m = model_of(&s);
            let mut frames = Frames::new(&m.chain);
            let (mut with, mut without) = (0, 0);
            for _ in 0..1500 {
                let q: Vec<f64> = m.chain.joints.iter().map(|j| rng.gen_range(j.min..=j.max)).collect();
                m.chain.fk_all(&q, &mut frames);
                let centres = &m.chain.centres;
                let at: Vec<_> = centres.iter().map(|c| frames.part(c.module, c.part) * c.at).collect();
                let mut expect = Vec::new();
                for i in 0..at.len() {
                    for j in i + 1..at.len() {
                        let d = (at[j] - at[i]).norm();
                        if checked_pair(centres[i].module, centres[j].module, &s.collision.allowed)
                            && d < m.min_centre_distance
                        {
                            expect.push((i, j, d));
                        }
                    }
                }
                let got = m.centre_check(&q).to_vec();
                // The same check at frames computed apart.
                let frames = m.frames(&q);
                assert_eq!(m.centre_check_at(&frames), &got[..], "{file} min {min:?} at {q:?}");
                assert_eq!(got.len(), expect.len(), "{file} min {min:?} at {q:?}: {got:?} vs {expect:?}");
                for (c, (i, j, d)) in got.iter().zip(&expect) {
                    let Other::Module(b) = c.b else { panic!("a centre pair") };
                    assert_eq!((c.a.item, b.item), (*i, *j), "{file}");
                    assert!((c.distance - d).abs() < 1e-9, "{file}: {} vs {d}", c.distance);
                }
                assert_eq!(m.centres_clear(), expect.is_empty(), "{file} min {min:?}");
                if expect.is_empty() {
                    without += 1;
                } else {
                    with += 1;
                }
            }
            // The poses tried both sides of the check.
            match min {
                None | Some(5.0) => assert!(without > 0, "{file} min {min:?}: no clean pose"),
                _ => assert!(with > 0, "{file}: no contact at 150 mm"),
            }
        }
    }
}

#[test]
fn swept_checks_never_miss_what_dense_sampling_finds() {
    // Random motions of the arms with a linear base or level joints (the
    // floor's rate leaves those out): the swept check finds every contact
    // a fine pose-by-pose scan finds, no later than the scan (within the
    // resolution), and what it reports is a real contact.
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
    let (mut hits, mut clear) = (0, 0);
    for file in ["arm8.ron", "scara4.ron", "arm6.ron"] {
        let mut m = model(file);
        for _ in 0..16 {
            let mut pose = || -> Vec<f64> { m.chain.joints.iter().map(|j| rng.gen_range(j.min..=j.max)).collect() };
            let (qa, qb) = (pose(), pose());
            if m.collides(&qa) {
                continue;
            }
            let sweep = m.sweep(&qa, &qb, 2.0);
            let dense = first_dense_contact(&mut m, &qa, &qb, 1000);
            if let Some(d) = dense {
                let f = sweep.first.as_ref().map(|f| f.fraction);
                assert!(f.is_some_and(|f| f <= d + 0.02), "{file} {qa:?}->{qb:?}: swept {f:?}, dense {d}");
            }
            match &sweep.first {
                Some(first) => {
                    hits += 1;
                    assert!(m.collides(&first.joints), "{file}: the reported pose is a contact");
                }
                None => clear += 1,
            }
        }
    }
    assert!(hits > 0 && clear > 0, "{hits} motions with contacts, {clear} clear");
}

#[test]
fn one_geometry_is_shared_by_threads_with_the_answers_of_one() {
    // The geometry is immutable: threads share it (Arc) and each poses
    // into its own checker; the answers are those of a single thread.
    fn shareable<T: Send + Sync>() {}
    shareable::<modarm::collision::Geometry>();
    use rand::{Rng, SeedableRng};
    use std::sync::Arc;
    let geometry = Arc::clone(model("arm8.ron").geometry());
    let mut rng = rand::rngs::SmallRng::seed_from_u64(17);
    let poses: Vec<Vec<f64>> =
        (0..400).map(|_| geometry.chain.joints.iter().map(|j| rng.gen_range(j.min..=j.max)).collect()).collect();
    let answers = |checker: &mut Checker, poses: &[Vec<f64>]| -> Vec<(Vec<modarm::collision::Contact>, bool)> {
        poses
            .iter()
            .zip(poses.iter().skip(1))
            .map(|(a, b)| (checker.check(a).to_vec(), checker.sweep(a, b, 2.0).collides()))
            .collect()
    };
    let alone = answers(&mut geometry.checker(), &poses);
    assert!(alone.iter().any(|a| !a.0.is_empty()) && alone.iter().any(|a| a.0.is_empty()), "both kinds of pose");
    let shared: Vec<_> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                let g = Arc::clone(&geometry);
                let poses = &poses;
                s.spawn(move || answers(&mut Checker::new(g), poses))
            })
            .collect();
        workers.into_iter().map(|w| w.join().expect("no panic")).collect()
    });
    for got in shared {
        assert_eq!(got, alone);
    }
}
