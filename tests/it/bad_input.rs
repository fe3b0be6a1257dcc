//! Bad input found by review, on the real binary: every rate, speed,
//! distance and jog has a physical lower and upper bound, a refused value
//! is echoed compactly (`1e308`, not 309 digits), teach checks its program
//! like `check`, non-UTF-8 is located wherever it is read, and a wrong
//! count of command-line joint values is a usage error.

use crate::common::{modarm, root};
use crate::common::{write, Out};

fn run_with(args: &[&str], stdin: &[u8]) -> Out {
    Out::of(modarm().args(args).write_stdin(stdin).output().expect("runs"))
}

fn run(args: &[&str]) -> Out {
    run_with(args, b"")
}

/// 1-based line and column of the first occurrence of `needle` in `text`.
fn line_col(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle");
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// No number in a message is written out in 20 or more digits.
fn compact(text: &str) -> bool {
    let mut run = 0;
    for c in text.chars() {
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        if run >= 20 {
            return false;
        }
    }
    true
}

#[test]
fn catalogue_rates_have_a_physical_lower_bound() {
    let dir = tempfile::tempdir().unwrap();
    let cat = modarm::catalog::DEFAULT_RON;
    for (from, to, needle, valid) in [
        ("max_speed: 12,", "max_speed: 5e-324,", "5e-324", "max_speed is a number in 0.1..=100000 deg/s"),
        ("max_speed: 12,", "max_speed: 1e-300,", "1e-300", "max_speed is a number in 0.1..=100000 deg/s"),
        ("max_speed: 60,", "max_speed: 0.05,", "0.05", "max_speed is a number in 0.1..=100000 mm/s"),
        ("max_accel: 24,", "max_accel: 1e-300,", "1e-300", "max_accel is a number in 0.1..=1000000 deg/s^2"),
        (
            "counts_per_unit: 7111.111111111111",
            "counts_per_unit: 1e-300",
            "1e-300",
            "counts_per_unit is a number in 1..=1000000 counts per deg",
        ),
        (
            "counts_per_unit: 800",
            "counts_per_unit: 0.5",
            "0.5",
            "counts_per_unit is a number in 1..=1000000 counts per mm",
        ),
    ] {
        assert!(cat.contains(from), "fixture changed: {from}");
        let text = cat.replacen(from, to, 1);
        let file = write(&dir, "cat.ron", text.as_bytes());
        let (l, c) = line_col(&text, to);
        let c = c + to.find(needle).unwrap();
        for args in [
            vec!["--catalog", &file, "check", "schemes/arm6.ron", "programs/pick_place.prg"],
            vec!["--catalog", &file, "catalog"],
        ] {
            let o = run(&args);
            assert_eq!(o.code, 1, "{to} {args:?}: {}", o.stderr);
            assert!(o.stderr.contains(&format!("error[E0112]: {file}:{l}:{c}:")), "{to}: {}", o.stderr);
            assert!(o.stderr.contains(valid), "{to}: want `{valid}` in {}", o.stderr);
            assert!(compact(&o.stderr) && compact(&o.stdout), "{to}: {}", o.stderr);
            assert!(!o.stdout.contains("ok 0.00 s"), "{to}: nothing is planned on it: {}", o.stdout);
        }
    }
    // The bounds themselves are valid.
    let text =
        cat.replacen("max_speed: 12,", "max_speed: 0.1,", 1).replacen("counts_per_unit: 800", "counts_per_unit: 1", 1);
    let file = write(&dir, "cat.ron", text.as_bytes());
    let o = run(&["--catalog", &file, "catalog"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
}

#[test]
fn bus_move_speed_has_a_hard_range() {
    for bad in ["1e-300", "5e-324", "1e-9", "0.001", "0", "-0.5", "1.5", "NaN", "inf"] {
        let speed = format!("--speed={bad}");
        let o =
            run(&["bus", "move", "schemes/arm6.ron", "--joints", "0 0 0 0 0 0", &speed, "--port", "/nonexistent/port"]);
        assert_eq!(o.code, 2, "{bad}: {}", o.stderr);
        assert!(o.stderr.contains("--speed") && o.stderr.contains("0.01..=1"), "{bad}: {}", o.stderr);
        assert!(!o.stderr.contains("cannot open"), "{bad}: refused before the port is opened: {}", o.stderr);
        assert!(compact(&o.stderr), "{}", o.stderr);
    }
    // In range, it goes on to the port.
    let o = run(&[
        "bus",
        "move",
        "schemes/arm6.ron",
        "--joints",
        "0 0 0 0 0 0",
        "--speed",
        "0.01",
        "--port",
        "/nonexistent/port",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("cannot open /nonexistent/port"), "{}", o.stderr);
}

#[test]
fn render_distance_has_a_documented_range() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let png = png.to_str().unwrap();
    for bad in ["1e308", "1e20", "100001", "1e-300", "5", "0", "-100", "NaN"] {
        let distance = format!("--distance={bad}");
        let o = run(&["render", "schemes/arm6.ron", &distance, "-o", png]);
        assert_eq!(o.code, 2, "{bad}: {}", o.stderr);
        assert!(o.stderr.contains("10..=100000 mm"), "{bad}: {}", o.stderr);
        assert!(compact(&o.stderr), "{bad}: {}", o.stderr);
        assert!(!std::path::Path::new(png).exists(), "{bad}: nothing written");
    }
    let o = run(&["render", "schemes/arm6.ron", "--distance", "100000", "-o", png]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(std::path::Path::new(png).exists());
}

#[test]
fn refused_numbers_are_echoed_compactly() {
    let dir = tempfile::tempdir().unwrap();
    let big = format!("1{}", "0".repeat(38));
    let prog = write(&dir, "d.prg", format!("DELAY {big}\n").as_bytes());
    let o = run(&["check", "schemes/arm6.ron", &prog]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains(&format!("error[E0524]: {prog}:1:7: a DELAY 1e38 is out of range")), "{}", o.stderr);
    let o = run(&["ik", "schemes/arm6.ron", "--pose", "300 0 200 180 0 0", "--budget-ms", "1e308"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("--budget-ms 1e308:"), "{}", o.stderr);
}

#[test]
fn teach_jog_amounts_have_a_hard_range() {
    let dir = tempfile::tempdir().unwrap();
    let pos = dir.path().join("p.ron").display().to_string();
    let input =
        "jog j1 1e308\njog j1 1e6\njog j1 -361\nmode world\njog x 1e308\njog z -1001\njog rz 1e300\nshow\nquit\n";
    let o = run_with(&["teach", "schemes/arm6.ron", "--positions", &pos, "--format", "json"], input.as_bytes());
    assert_eq!(o.code, 1, "{}", o.stderr);
    for want in [
        "line 1: error: jog j1 1e308: one jog moves -360..=360 deg",
        "line 2: error: jog j1 1000000: one jog moves -360..=360 deg",
        "line 3: error: jog j1 -361: one jog moves -360..=360 deg",
        "line 5: error: jog x 1e308: one jog moves -1000..=1000 mm",
        "line 6: error: jog z -1001: one jog moves -1000..=1000 mm",
        "line 7: error: jog rz 1e300: one jog moves -360..=360 deg",
    ] {
        assert!(o.stderr.contains(want), "want `{want}` in {}", o.stderr);
    }
    assert!(compact(&o.stderr) && compact(&o.stdout), "{}", o.stderr);
    // Nothing moved: the last state is still the home pose.
    let last: serde_json::Value = o
        .stdout
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .rfind(|v| v["type"] == "state")
        .expect("a state line");
    assert_eq!(last["state"]["joints"], serde_json::json!([0.0, 20.0, 60.0, 0.0, 40.0, 0.0]), "{last}");
}

#[test]
fn teach_refuses_a_program_with_static_errors_before_the_pendant_opens() {
    let dir = tempfile::tempdir().unwrap();
    let pos = dir.path().join("p.ron").display().to_string();
    let cases: Vec<(String, String, &str)> = vec![
        ("a.prg".into(), "COORD A[0]\nCOORD B[2]\n".into(), "E0504"),
        ("d.prg".into(), "COORD B[2]\nDELAY 1e38\n".into(), "E0521"),
        ("f.prg".into(), "COORD B[2]\nFOR i = 1 TO 10/0\nEND\n".into(), "E0525"),
        ("j.prg".into(), "COORD B[2]\nMOVEJ J(1, 2, 3)\n".into(), "E0"),
    ];
    for (name, text, code) in &cases {
        let prog = write(&dir, name, text.as_bytes());
        let o = run_with(&["teach", "schemes/arm6.ron", "--program", &prog, "--positions", &pos], b"list\nquit\n");
        assert_eq!(o.code, 1, "{text}: {}", o.stderr);
        assert!(o.stderr.contains(&format!("error[{code}")), "{text}: {}", o.stderr);
        assert!(o.stderr.contains(&format!("{prog}:2:")) || o.stderr.contains(&format!("{prog}:1:")), "{}", o.stderr);
        assert!(!o.stderr.contains("teach arm6 on"), "{text}: the pendant must not open: {}", o.stderr);
        assert!(o.stdout.is_empty(), "{text}: {}", o.stdout);
    }
    let prog = root().join("tests/data/programs/syntax_errors.prg").display().to_string();
    let o = run_with(&["teach", "schemes/arm6.ron", "--program", &prog, "--positions", &pos], b"quit\n");
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.matches("error[").count() >= 5, "{}", o.stderr);
    assert!(o.stderr.contains(&format!("{prog}:2:1:")), "{}", o.stderr);
    // A clean program with untaught arrays is what teaching is for.
    let o = run_with(
        &["teach", "schemes/arm6.ron", "--program", "programs/pick_place.prg", "--positions", &pos],
        b"list\nquit\n",
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("PICK"), "{}", o.stdout);
}

#[test]
fn non_utf8_input_is_located_wherever_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    // A scheme on stdin.
    let o = run_with(&["scheme", "validate", "-"], b"Scheme(\n  name: \"\xff\"\n)\n");
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("error[E0100]: <stdin>:2:10: not UTF-8 text"), "{}", o.stderr);
    // An input script.
    let prog = write(&dir, "w.prg", b"WAIT IN 3 ON\n");
    let inputs = write(&dir, "in.txt", b"; script\n1 IN 3 \xfe ON\n");
    let o = run(&["check", "schemes/arm6.ron", &prog, "--inputs", &inputs]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains(&format!("error[E0100]: {inputs}:2:8: not UTF-8 text")), "{}", o.stderr);
    // A line of an `ik --batch` stream: a bad line at its place, the
    // stream goes on.
    let o = run_with(
        &["ik", "schemes/arm6.ron", "--batch", "-", "--budget-ms", "5"],
        b"300 0 200 180 0 0\n3\xff0 0 200 180 0 0\n300 0 200 180 0 0\n",
    );
    assert_eq!(o.code, 1, "{}", o.stderr);
    let lines: Vec<&str> = o.stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{}", o.stdout);
    assert_eq!(lines[1], "error -:2: not UTF-8 text: byte 0xFF at column 2");
    // A positions file, named by USES or by --positions, in every command.
    let text = std::fs::read_to_string(root().join("programs/pick_place.positions.ron")).unwrap();
    let (l, c) = line_col(&text, "PICK");
    let mut bytes = text.clone().into_bytes();
    bytes[text.find("PICK").unwrap() + 1] = 0xff;
    let pos = write(&dir, "pick_place.positions.ron", &bytes);
    let prog = write(&dir, "pick_place.prg", std::fs::read(root().join("programs/pick_place.prg")).unwrap());
    let want = format!("error[E0100]: {pos}:{l}:{}: not UTF-8 text", c + 1);
    let gif = dir.path().join("x.gif").display().to_string();
    for args in [
        vec!["check", "schemes/arm6.ron", &prog],
        vec!["run", "schemes/arm6.ron", &prog, "--port", "/nonexistent/port"],
        vec!["render", "schemes/arm6.ron", "--program", &prog, "-o", &gif],
        vec!["teach", "schemes/arm6.ron", "--program", &prog, "--line"],
        vec!["teach", "schemes/arm6.ron", "--positions", &pos, "--line"],
    ] {
        let o = run_with(&args, b"quit\n");
        assert_eq!(o.code, 1, "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains(&want), "{args:?}: want {want} in {}", o.stderr);
    }
}

#[test]
fn a_wrong_count_of_joint_values_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png").display().to_string();
    for (args, want) in [
        (vec!["fk", "schemes/arm6.ron", "--joints", "0 1"], "--joints has 2 values, the scheme has 6 joints"),
        (vec!["collide", "schemes/arm6.ron", "--joints", "0 1 2"], "--joints has 3 values"),
        (vec!["collide", "schemes/arm6.ron", "--to", "0 1 2 3 4 5 6"], "--to has 7 values"),
        (vec!["ik", "schemes/arm6.ron", "--pose", "300 0 200 180 0 0", "--seed", "0"], "--seed has 1 values"),
        (vec!["render", "schemes/arm6.ron", "--joints", "1 2", "-o", &png], "--joints has 2 values"),
    ] {
        let o = run(&args);
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains(want), "{args:?}: {}", o.stderr);
    }
    // As for a wrong count in --pose.
    let o = run(&["ik", "schemes/arm6.ron", "--pose", "300 0 200"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    // Out-of-limit joints stay an input error (exit 1).
    let o = run(&["fk", "schemes/arm6.ron", "--joints", "0 120 0 0 0 0"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("joint J2 = 120 deg is outside its limits -110..110 deg"), "{}", o.stderr);
}
