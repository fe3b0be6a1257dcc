//! Every validation rule, each with a failing example, reported with its
//! code and the place of the offending text.

use crate::common;
use crate::common::{load_text, problems};

fn codes(text: &str) -> Vec<&'static str> {
    problems(text).into_iter().map(|p| p.0).collect()
}

const OK_MODULES: &str =
    "(type: 1, place: 1, orientation: 1), (type: 2, place: 1, orientation: 1), (type: 1, place: 1, orientation: 2)";

fn scheme(modules: &str, rest: &str) -> String {
    format!("Scheme(\n  name: \"t\",\n  modules: [{modules}],\n  {rest}\n)\n")
}

#[test]
fn a_valid_scheme_loads() {
    assert!(load_text(&scheme(OK_MODULES, "")).is_ok());
}

#[test]
fn unknown_module_type() {
    let p = problems(&scheme("(type: 9, place: 1, orientation: 1)", ""));
    assert_eq!(p, vec![("E0301", 3, 20)]);
}

#[test]
fn place_not_on_the_parent() {
    // The base has places 1..5, an extension link only place 1.
    assert_eq!(codes(&scheme("(type: 1, place: 6, orientation: 1)", "")), vec!["E0302"]);
    assert_eq!(
        codes(&scheme("(type: 2, place: 1, orientation: 1), (type: 1, place: 2, orientation: 1)", "")),
        vec!["E0302"]
    );
}

#[test]
fn orientation_out_of_range() {
    assert_eq!(codes(&scheme("(type: 1, place: 1, orientation: 0)", "")), vec!["E0303"]);
    assert_eq!(codes(&scheme("(type: 1, place: 1, orientation: 5)", "")), vec!["E0303"]);
}

#[test]
fn linear_module_only_first() {
    assert_eq!(
        codes(&scheme("(type: 1, place: 1, orientation: 1), (type: 3, place: 1, orientation: 1)", "")),
        vec!["E0304"]
    );
}

#[test]
fn at_most_eight_actuated_modules() {
    let nine = ["(type: 1, place: 1, orientation: 2)"; 9].join(", ");
    assert_eq!(codes(&scheme(&nine, "")), vec!["E0305"]);
}

#[test]
fn joint_override_of_a_missing_joint() {
    assert_eq!(codes(&scheme(OK_MODULES, "joints: [(joint: 3, min: -10)],")), vec!["E0306"]);
}

#[test]
fn bus_address_out_of_range_and_duplicated() {
    assert_eq!(codes(&scheme(OK_MODULES, "joints: [(joint: 1, address: 9)],")), vec!["E0307"]);
    assert_eq!(codes(&scheme(OK_MODULES, "joints: [(joint: 1, address: 2)],")), vec!["E0308"]);
}

#[test]
fn limits_inside_the_catalogue() {
    assert_eq!(codes(&scheme(OK_MODULES, "joints: [(joint: 1, min: -180)],")), vec!["E0309"]);
    assert!(codes(&scheme(OK_MODULES, "joints: [(joint: 1, min: 50, max: 10)],")).contains(&"E0310"));
}

#[test]
fn home_inside_limits_and_of_the_right_length() {
    assert_eq!(codes(&scheme(OK_MODULES, "home: [0],")), vec!["E0311"]);
    let p = problems(&scheme(OK_MODULES, "joints: [(joint: 2, max: 30)],\n  home: [0, 45],"));
    assert_eq!(p, vec![("E0312", 5, 13)]);
}

#[test]
fn tool_place_must_exist() {
    assert_eq!(codes(&scheme(OK_MODULES, "tool: (place: 5),")), vec!["E0313"]);
}

#[test]
fn no_modules() {
    assert_eq!(codes(&scheme("", "")), vec!["E0314"]);
}

#[test]
fn negative_collision_settings_and_bad_obstacles() {
    assert_eq!(codes(&scheme(OK_MODULES, "collision: (clearance: -1),")), vec!["E0317"]);
    assert_eq!(codes(&scheme(OK_MODULES, "collision: (allowed: [(1, 7)]),")), vec!["E0319"]);
    assert_eq!(
        codes(&scheme(OK_MODULES, "obstacles: [(name: \"t\", shape: Sphere(center: (0, 0, 0), radius: 0))],")),
        vec!["E0320"]
    );
}

#[test]
fn duplicate_joint_override() {
    assert_eq!(codes(&scheme(OK_MODULES, "joints: [(joint: 1, min: -10), (joint: 1, max: 10)],")), vec!["E0318"]);
}

#[test]
fn syntax_unknown_fields_and_wrong_types_are_located() {
    let p =
        problems("Scheme(\n  name: \"t\",\n  modules: [(type: 1, place: 1, orientation: 1)],\n  tol: (place: 1),\n)\n");
    assert_eq!(p, vec![("E0102", 4, 3)]);
    let p = problems("Scheme(\n  name: \"t\",\n  modules: [(type: \"one\", place: 1, orientation: 1)],\n)\n");
    assert_eq!(p[0].0, "E0106");
    assert_eq!(p[0].1, 3);
    let p = problems("Scheme(\n  name: \"t\",\n  modules: [(type: 1, place: 1, orientation: 1)\n");
    assert_eq!(p[0].0, "E0101");
    assert_eq!(codes("Scheme(name: \"t\")"), vec!["E0103"]);
}

#[test]
fn a_scheme_may_be_written_as_its_matrix() {
    let s = load_text("Scheme(name: \"m\", matrix: [[1, 2, 1], [1, 1, 1], [1, 1, 2]])").expect("valid");
    assert_eq!(s.modules.len(), 3);
    assert_eq!(s.modules[2].orientation, 2);
    // Problems in a matrix point at the matrix entry.
    let p = problems("Scheme(name: \"m\", matrix: [[1, 2, 1], [1, 1, 1], [1, 1, 7]])");
    assert_eq!(p, vec![("E0303", 1, 57)]);
    assert_eq!(codes("Scheme(name: \"m\", matrix: [[1, 2], [1, 1]])"), vec!["E0202"]);
    assert_eq!(codes("Scheme(name: \"m\", matrix: [[1, 2], [1, 1], [1]])"), vec!["E0203"]);
    assert_eq!(
        codes("Scheme(name: \"m\", modules: [(type: 1, place: 1, orientation: 1)], matrix: [[1], [1], [1]])"),
        vec!["E0107"]
    );
}

#[test]
fn every_problem_is_reported_in_one_run() {
    let text = std::fs::read_to_string(common::root().join("tests/data/bad_many.ron")).expect("fixture");
    let p = problems(&text);
    let found: Vec<_> = p.iter().map(|x| x.0).collect();
    for code in ["E0301", "E0303", "E0304", "E0306", "E0308", "E0309", "E0311", "E0313"] {
        assert!(found.contains(&code), "{code} missing from {found:?}");
    }
    // Each one has its own place.
    assert!(p.iter().all(|(_, l, c)| *l > 1 && *c > 0));
}

#[test]
fn malformed_catalogue_gets_located_diagnostics() {
    let text = modarm::catalog::DEFAULT_RON.replacen("max_speed: 12", "max_sped: 12", 1);
    let report = modarm::catalog::load(&modarm::diag::Source::new("cat.ron", text)).expect_err("invalid");
    assert_eq!(report.items[0].code, "E0102");
    let (l, _) = report.source.line_col(report.items[0].span.clone().expect("located").start);
    assert!(l > 10);
}
