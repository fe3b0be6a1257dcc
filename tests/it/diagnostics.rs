//! Diagnostics on the real binary never panic and cost linear time: a
//! problem past column 65,535, bytes that are not UTF-8, and a program
//! with tens of thousands of erroneous lines.

use std::time::Instant;

use crate::common::modarm;
use crate::common::write;
use serde_json::Value;

/// miette's graphical handler panicked on any column past 65,535.
#[test]
fn a_problem_past_column_65535_is_reported_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("DELAY 1\n{}BOGUS 1\n", " ".repeat(70_000));
    let prg = write(&dir, "far.prg", text.as_bytes());
    let out = modarm().args(["check", "schemes/arm6.ron", &prg]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&format!("error[E0503]: {prg}:2:70001: unknown command `BOGUS`")), "{stderr}");
    assert!(stderr.contains(&format!("╭─[{prg}:2:70001]")), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // The snippet is clipped around the caret: no 70,000-column line.
    assert!(stderr.lines().all(|l| l.chars().count() < 300), "an unclipped line");
}

#[test]
fn non_utf8_input_is_located_at_its_first_bad_byte() {
    let dir = tempfile::tempdir().unwrap();
    let prg = write(&dir, "bad.prg", b"DELAY 1\nDELAY 2 ; caf\xE9\n");
    let out = modarm().args(["check", "schemes/arm6.ron", &prg]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&format!("error[E0100]: {prg}:2:14: not UTF-8 text: byte 0xE9")), "{stderr}");
    // A scheme too, with JSON for scripts.
    let scheme = write(&dir, "s.ron", b"Scheme(name: \"\xFF\")");
    let out = modarm().args(["--format", "json", "scheme", "validate", &scheme]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let d = v.pointer("/diagnostics/0").expect("a diagnostic");
    assert_eq!((d["code"].as_str(), d["line"].as_u64(), d["col"].as_u64()), (Some("E0100"), Some(1), Some(15)), "{v}");
}

/// Reporting was quadratic (32,000 erroneous lines took over a minute).
#[test]
fn tens_of_thousands_of_errors_are_reported_in_linear_time() {
    let dir = tempfile::tempdir().unwrap();
    let n = 30_000;
    let prg = write(&dir, "many.prg", "MOVJ X\n".repeat(n).as_bytes());
    let t = Instant::now();
    let out = modarm().args(["check", "schemes/arm6.ron", &prg]).output().unwrap();
    let took = t.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(stderr.matches("error[E0503]").count(), n);
    assert!(stderr.contains(&format!("{prg}:{n}:1: unknown command")));
    // Generous against load and a debug build; quadratic took minutes.
    assert!(took < 30.0, "{took:.1} s for {n} errors");
    // Deep nesting (15 s before): every line reported, fast.
    let prg = write(&dir, "deep.prg", "IF IN 1 ON THEN\n".repeat(8_000).as_bytes());
    let t = Instant::now();
    let out = modarm().args(["check", "schemes/arm6.ron", &prg]).output().unwrap();
    let took = t.elapsed().as_secs_f64();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("8000 problems"));
    assert!(String::from_utf8_lossy(&out.stderr).contains(&format!("{prg}:8000:1:")));
    assert!(took < 15.0, "{took:.1} s for 8,000 unclosed blocks");
}
