//! `modarm collide` end to end: exit codes, text, JSON parsed back.

use crate::common::modarm;
use predicates::prelude::*;

fn scheme(file: &str) -> String {
    format!("{}/schemes/{file}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn home_is_clear_and_exits_0() {
    modarm()
        .args(["collide", &scheme("folding.ron")])
        .assert()
        .success()
        .stdout(predicate::str::starts_with("clear at joints [0.000 0.000 0.000 0.000]"));
}

#[test]
fn a_folded_pose_is_a_collision_and_exits_1() {
    modarm()
        .args(["collide", &scheme("folding.ron"), "--joints", "0 170 170 0"])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("collision at joints [0.000 170.000 170.000 0.000]"))
        .stdout(predicate::str::contains("module 1 (rotation) coupling - module 5 (rotation) coupling"))
        .stdout(predicate::str::contains("centres"));
}

#[test]
fn json_names_pairs_checks_distances_and_points() {
    let out = modarm()
        .args(["collide", &scheme("folding.ron"), "--joints", "0 170 170 0", "--format", "json"])
        .assert()
        .code(1)
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).expect("JSON");
    assert_eq!(v["collides"], true);
    assert_eq!(v["joints"], serde_json::json!([0.0, 170.0, 170.0, 0.0]));
    let contacts = v["contacts"].as_array().expect("contacts");
    let shape = contacts
        .iter()
        .find(|c| c["check"] == "shape" && c["a"]["module"] == 1 && c["b"]["module"] == 5)
        .expect("modules 1 and 5");
    assert_eq!(shape["a"]["type"], 1);
    assert_eq!(shape["a"]["name"], "rotation");
    assert!(shape["distance_mm"].as_f64().unwrap() < 0.0);
    assert_eq!(shape["points_mm"].as_array().unwrap().len(), 2);
    assert!(contacts.iter().any(|c| c["check"] == "centre"));
    // Adjacent modules never appear.
    for c in contacts {
        if let (Some(a), Some(b)) = (c["a"]["module"].as_u64(), c["b"]["module"].as_u64()) {
            assert!(b >= a + 2, "{a} and {b}");
        }
    }
}

#[test]
fn all_lists_every_pair_sorted_by_distance() {
    let out = modarm()
        .args(["collide", &scheme("arm8.ron"), "--all", "--format", "json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let d: Vec<f64> = v["contacts"].as_array().unwrap().iter().map(|c| c["distance_mm"].as_f64().unwrap()).collect();
    assert!(d.len() > 100, "{} pairs", d.len());
    assert!(d.windows(2).all(|w| w[0] <= w[1]));
    assert!(v["contacts"].as_array().unwrap().iter().all(|c| c["collides"] == false));
}

#[test]
fn a_motion_reports_its_first_contact() {
    let out = modarm()
        .args([
            "collide",
            &scheme("folding.ron"),
            "--joints",
            "0 -160 -140 0",
            "--to",
            "0 -160 -90 0",
            "--format",
            "json",
        ])
        .assert()
        .code(1)
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(v["collides"], true);
    let f = v["fraction"].as_f64().unwrap();
    assert!(f > 0.0 && f < 0.5, "{f}");
    assert_eq!(v["first"]["collides"], true);
    assert!(v["samples"].as_u64().unwrap() > 1);
    modarm()
        .args(["collide", &scheme("folding.ron"), "--to", "30 40 -40 20"])
        .assert()
        .success()
        .stdout(predicate::str::starts_with("clear along the whole motion"));
}

#[test]
fn bad_joint_values_are_reported() {
    modarm()
        .args(["collide", &scheme("folding.ron"), "--joints", "0 0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--joints has 2 values"));
    modarm().args(["collide", &scheme("folding.ron"), "--joints", "0 x 0 0"]).assert().code(2);
    modarm()
        .args(["collide", &scheme("folding.ron"), "--to", "0 0 0 0", "--resolution", "0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--resolution"));
}
