//! The language's review findings (issue 16): long SUB chains in the
//! static analyses, values carried round a loop, the pendant's goto over
//! POINTs and SET variables, exact degree trigonometry, reserved words as
//! variable names, the unknown-variable wording.

use crate::common::{run, write, UNRATED_CATALOG};

/// `modarm --catalog UNRATED check schemes/arm6.ron` on `text`.
fn check(text: &str) -> crate::common::Out {
    let dir = tempfile::tempdir().unwrap();
    let prg = write(&dir, "q.prg", text);
    run(&["--catalog", UNRATED_CATALOG, "check", "schemes/arm6.ron", &prg])
}

#[test]
fn a_chain_of_twenty_thousand_sub_calls_is_checked_without_overflow() {
    let n = 20_000;
    let mut text: String = (0..n).map(|i| format!("SUB s{i}\nCALL s{}\nEND\n", i + 1)).collect();
    text.push_str(&format!("SUB s{n}\nPRINT \"x\"\nEND\nCALL s0\n"));
    let t = std::time::Instant::now();
    let out = check(&text);
    // Not killed by a stack overflow (Out::of requires an exit code): the
    // run stops at its call depth limit, a located problem.
    assert_eq!(out.code, 1, "{}{}", out.stdout, out.stderr);
    assert!(out.stdout.contains("ended by STOP") || out.stdout.contains("problems"), "{}", out.stdout);
    assert!(t.elapsed().as_secs_f64() < 8.0, "took {:?}", t.elapsed());
}

#[test]
fn a_value_carried_round_a_loop_is_checked_at_run_time() {
    // Assigned at the end of the first pass, used on the second.
    let out = check("FOR i = 1 TO 2\n  IF i = 2 THEN\n    MOVEJ prev\n  END\n  HERE prev\nEND\n");
    assert_eq!(out.code, 0, "{}{}", out.stdout, out.stderr);
    let out =
        check("SET n = 0\nWHILE n < 2\n  IF n = 1 THEN\n    DELAY d\n  END\n  SET d = 0.1\n  SET n = n + 1\nEND\n");
    assert_eq!(out.code, 0, "{}{}", out.stdout, out.stderr);
    // Used on the first pass: not E0534, but the run's `unassigned` there.
    let out = check("FOR i = 1 TO 2\n  IF i = 1 THEN\n    MOVEJ prev\n  END\n  HERE prev\nEND\n");
    assert_eq!(out.code, 1, "{}{}", out.stdout, out.stderr);
    assert!(!out.stderr.contains("E0534"), "{}", out.stderr);
    assert!(out.stdout.contains("[unassigned]: line 3:11"), "{}", out.stdout);
    // Assigned nowhere before or in the loop: still E0534.
    let out = check("FOR i = 1 TO 2\n  MOVEJ prev\nEND\nHERE prev\n");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("E0534") && out.stderr.contains(":2:9"), "{}", out.stderr);
}

#[test]
fn degree_trigonometry_is_exact_at_exact_multiples() {
    let out = check(
        "IF COS(90) = 0 AND SIN(30) = 0.5 AND TAN(45) = 1 AND COS(180) = -1 THEN\n  PRINT \"exact\"\nELSE\n  PRINT \"inexact\"\nEND\n",
    );
    assert_eq!(out.code, 0, "{}{}", out.stdout, out.stderr);
    assert!(out.stdout.contains("PRINT exact"), "{}", out.stdout);
}

#[test]
fn the_language_words_are_not_variable_names() {
    for (text, word, col) in
        [("SET in = 1\n", "in", 5), ("SET NOT = 1\n", "NOT", 5), ("HERE to\n", "to", 6), ("SET sin = 1\n", "sin", 5)]
    {
        let out = check(text);
        assert_eq!(out.code, 1, "{text}");
        assert!(out.stderr.contains("E0535"), "{text}: {}", out.stderr);
        assert!(out.stderr.contains(&format!("`{word}` is a word of the language")), "{text}: {}", out.stderr);
        assert!(out.stderr.contains(&format!("q.prg:1:{col}")), "{text}: {}", out.stderr);
    }
    // A joint's name would read like the joint in `MOVE JOINT J1 +J1`,
    // for a FOR variable too (which may be `j`: it never reads as `J(...)`).
    for (text, word, col, what) in [
        ("SET J1 = 5\nMOVE JOINT J1 +J1\n", "J1", 5, "a joint's name"),
        ("HERE j2\n", "j2", 6, "a joint's name"),
        ("FOR J3 = 1 TO 2\n  DELAY 0.1\nEND\n", "J3", 5, "a joint's name"),
    ] {
        let out = check(text);
        assert_eq!(out.code, 1, "{text}");
        assert!(out.stderr.contains("E0535"), "{text}: {}", out.stderr);
        assert!(out.stderr.contains(&format!("`{word}` is {what}")), "{text}: {}", out.stderr);
        assert!(out.stderr.contains(&format!("q.prg:1:{col}")), "{text}: {}", out.stderr);
    }
    // Names that only contain a word or start like a joint stay free.
    let out =
        check("SET index = 1\nSET note = index + 1\nSET joint2 = 2\nSET j2x = 1\nDELAY note / 10 + joint2 + j2x\n");
    assert_eq!(out.code, 0, "{}", out.stderr);
}

#[test]
fn an_unknown_variable_is_not_offered_the_one_being_assigned() {
    let out = check("SET count = cuont + 1\n");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("E0518") && out.stderr.contains("no variable `cuont` here"), "{}", out.stderr);
    assert!(out.stderr.contains("not a FOR variable in scope nor a SET / HERE variable"), "{}", out.stderr);
    assert!(!out.stderr.contains("did you mean `count`"), "{}", out.stderr);
    // Given a value before, it is the likely meaning.
    let out = check("SET count = 0\nSET count = cuont + 1\n");
    assert!(out.stderr.contains("did you mean `count`"), "{}", out.stderr);
}

#[test]
fn the_pendant_goto_knows_the_programs_points_and_variables() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crate::common::root().join("programs/pallet.positions.ron")).unwrap();
    let pos = write(&dir, "p.ron", text);
    let input = "goto feed\ngoto feed : TRANS(0, 0, -10, 0, 0, 0)\ngoto CORNER[4]\ngoto SHIFT(pallet BY 0, 0, 1)\n\
                 goto place\nquit\n";
    let out = crate::common::modarm()
        .args(["--catalog", UNRATED_CATALOG, "teach", "schemes/arm6.ron", "--program", "programs/pallet.prg"])
        .args(["--format", "json", "--positions", &pos])
        .write_stdin(input)
        .output()
        .unwrap();
    let lines = crate::common::json_lines(&out.stdout);
    let (poses, errors) = crate::common::pendant_poses_and_errors(&lines);
    // POINT feed = J(55, 100, 125, 0, 45, 55) has its tool at (206.810,
    // 114.842, 46.080), tool z down: 10 mm back along it is 10 mm up.
    let near = |p: &[f64], want: [f64; 3]| (0..3).all(|i| (p[i] - want[i]).abs() < 0.02);
    assert!(poses.iter().any(|p| near(p, [206.810, 114.842, 46.080])), "{poses:?}");
    assert!(poses.iter().any(|p| near(p, [206.810, 114.842, 56.080])), "{poses:?}");
    assert_eq!(errors.len(), 3, "{errors:?}");
    assert!(errors[0].contains("index 4 is outside `CORNER[1..3]`"), "{}", errors[0]);
    for (e, var) in errors[1..].iter().zip(["pallet", "place"]) {
        assert!(e.contains(&format!("`{var}` is a SET / HERE variable")) && e.contains("only a run"), "{e}");
    }
}

#[test]
fn the_pendant_says_go_to_for_a_point_it_goes_to() {
    // A POINT's name has no bracket: the message must still be a go-to's.
    let out = crate::common::modarm()
        .args(["teach", "schemes/arm6.ron", "--program", "programs/pick_place.prg"])
        .write_stdin("goto clear\nquit\n")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("go to clear: done in"), "{text}");
    assert!(!text.contains("jog clear"), "{text}");
}
