//! The scheme's `io` section: each rule with a failing example, located.

use crate::common::{load_text, problems};

const MODULES: &str =
    "(type: 1, place: 1, orientation: 1), (type: 2, place: 1, orientation: 1), (type: 1, place: 1, orientation: 2)";

fn scheme(io: &str) -> String {
    format!("Scheme(\n  name: \"t\",\n  modules: [{MODULES}],\n  io: {io},\n)\n")
}

#[test]
fn a_scheme_with_io_loads_and_one_without_has_none() {
    let s = load_text(&scheme(
        "(outputs: [(n: 1, drive: 1, port: 0), (n: 2, drive: 2, port: 7)], inputs: [(n: 1, drive: 2, port: 0)], grip: Some((output: 2, close: Off)))",
    ))
    .expect("valid io");
    assert_eq!(s.io.output(2).map(|p| (p.drive, p.port)), Some((2, 7)));
    assert_eq!(s.io.input(1).map(|p| (p.drive, p.port)), Some((2, 0)));
    assert_eq!(s.io.grip.map(|g| (g.output, g.close.is_on())), Some((2, false)));
    let plain = load_text(&format!("Scheme(\n  name: \"t\",\n  modules: [{MODULES}],\n)\n")).expect("valid");
    assert!(plain.io.is_empty());
    // The gripper closes on On unless told otherwise.
    let s = load_text(&scheme("(outputs: [(n: 1, drive: 1, port: 0)], grip: Some((output: 1)))")).unwrap();
    assert!(s.io.grip.unwrap().close.is_on());
}

#[test]
fn a_port_on_a_drive_not_on_the_bus() {
    assert_eq!(problems(&scheme("(outputs: [(n: 1, drive: 5, port: 0)])")), vec![("E0321", 4, 32)]);
}

#[test]
fn a_port_out_of_range() {
    assert_eq!(problems(&scheme("(inputs: [(n: 1, drive: 1, port: 8)])")), vec![("E0322", 4, 40)]);
}

#[test]
fn a_number_mapped_twice() {
    assert_eq!(
        problems(&scheme("(outputs: [(n: 1, drive: 1, port: 0), (n: 1, drive: 2, port: 1)])")),
        vec![("E0323", 4, 49)]
    );
}

#[test]
fn a_gripper_on_an_unmapped_output() {
    assert_eq!(
        problems(&scheme("(outputs: [(n: 1, drive: 1, port: 0)], grip: Some((output: 3)))")),
        vec![("E0324", 4, 66)]
    );
}
