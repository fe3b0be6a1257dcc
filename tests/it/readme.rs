//! The examples in README.md and GRAMMAR.md are run and must print what
//! they show: every ```console block, each `$ COMMAND` line run by `sh` in
//! a sandbox copy of the repository (schemes/, programs/, examples/,
//! tests/data/, docs/) with the freshly built `modarm` first on PATH, its
//! stdout and stderr compared with the lines under it.
//!
//! - A line `...` stands for any number of lines, `[..]` within a line for
//!   any text.
//! - `/tmp/` in a command is a directory of the sandbox (so runs in
//!   parallel do not share the emulator's link), and is printed back as
//!   `/tmp/`.
//! - A command ending in ` &` runs in the background (the drive emulator)
//!   until the next background command or the end of its section, then
//!   gets Ctrl-C; its first lines are compared.
//! - `$?` is the status of the step before, as in one shell session.
//! - The blocks under one heading run in order in one sandbox; headings
//!   run in parallel.
//! - Blocks fenced ```text or ```sh are not run (real hardware, a full
//!   screen terminal).
//!
//! Updated only on purpose, with the same switch as the golden images:
//! `MODARM_UPDATE_GOLDEN=1 cargo test --test it readme::` writes what the
//! program prints now into every block that does not match (re-add `...`
//! where an output is too long to show) and copies the pictures the README
//! renders into docs/. Without it the pictures are compared with docs/.

use crate::common;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// One `$ COMMAND` line and the output shown under it.
struct Step {
    line: usize,
    cmd: String,
    expected: Vec<String>,
    /// Where `expected` sits in the file (0-based line range), for updates.
    lines: std::ops::Range<usize>,
    /// The heading it is under: sections run in parallel, each in its own
    /// sandbox, the steps of one section in order.
    section: usize,
}

fn console_steps(text: &str) -> Vec<Step> {
    let mut steps: Vec<Step> = Vec::new();
    let (mut fence, mut section) = (None, 0);
    for (i, l) in text.lines().enumerate() {
        match fence {
            None if l.starts_with("```") => fence = Some(l.trim_end() == "```console"),
            None if l.starts_with('#') => section += 1,
            None => {}
            Some(_) if l.starts_with("```") => fence = None,
            Some(false) => {}
            Some(true) => {
                if let Some(cmd) = l.strip_prefix("$ ") {
                    let lines = i + 1..i + 1;
                    steps.push(Step { line: i + 1, cmd: cmd.to_string(), expected: Vec::new(), lines, section });
                } else if let Some(s) = steps.last_mut().filter(|s| s.lines.end == i) {
                    s.expected.push(l.to_string());
                    s.lines.end = i + 1;
                } else {
                    panic!("line {}: output before the first `$ ` command of a console block", i + 1);
                }
            }
        }
    }
    for s in &mut steps {
        // The blank lines between two commands are not output.
        while s.expected.last().is_some_and(|l| l.trim().is_empty()) {
            s.expected.pop();
            s.lines.end -= 1;
        }
    }
    steps
}

/// `want` (with `...` and `[..]`) matches `got`, line by line.
fn matches(want: &[String], got: &[String]) -> bool {
    match want.split_first() {
        None => got.is_empty(),
        Some((w, rest)) if w.trim() == "..." => (0..=got.len()).any(|k| matches(rest, &got[k..])),
        Some((w, rest)) => got.split_first().is_some_and(|(g, grest)| line_matches(w, g) && matches(rest, grest)),
    }
}

fn line_matches(want: &str, got: &str) -> bool {
    let (want, got) = (want.trim_end(), got.trim_end());
    let mut parts = want.split("[..]");
    let first = parts.next().unwrap_or("");
    let Some(mut rest) = got.strip_prefix(first) else { return false };
    let parts: Vec<&str> = parts.collect();
    for (k, p) in parts.iter().enumerate() {
        if k + 1 == parts.len() {
            return rest.ends_with(p);
        }
        match rest.find(p) {
            Some(at) => rest = &rest[at + p.len()..],
            None => return false,
        }
    }
    rest.is_empty()
}

struct Sandbox {
    dir: tempfile::TempDir,
    path: String,
    background: Option<Child>,
    /// The exit status of the last step, for a following `echo $?`.
    status: i32,
}

impl Sandbox {
    fn new() -> Sandbox {
        let dir = tempfile::tempdir().unwrap();
        for d in ["schemes", "programs", "examples", "tests/data", "docs"] {
            copy_dir(&common::root().join(d), &dir.path().join(d));
        }
        // What a reader's own run of the teach example taught (git-ignored).
        let _ = std::fs::remove_file(dir.path().join("examples/cycle.positions.ron"));
        std::fs::create_dir(dir.path().join("tmp")).unwrap();
        let bin = assert_cmd::cargo::cargo_bin("modarm");
        let path = format!("{}:{}", bin.parent().unwrap().display(), std::env::var("PATH").unwrap_or_default());
        Sandbox { dir, path, background: None, status: 0 }
    }

    fn tmp(&self) -> String {
        format!("{}/", self.dir.path().join("tmp").display())
    }

    fn shell(&self, cmd: &str) -> Command {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(format!("exec 2>&1; (exit {}); {}", self.status, cmd.replace("/tmp/", &self.tmp())))
            .current_dir(self.dir.path())
            .env("PATH", &self.path)
            .env("NO_COLOR", "1")
            .env_remove("MODARM_UPDATE_GOLDEN")
            .stdin(Stdio::null())
            .stdout(Stdio::piped());
        c
    }

    fn lines(&self, out: &str) -> Vec<String> {
        let mut v: Vec<String> = out.replace(&self.tmp(), "/tmp/").lines().map(str::to_string).collect();
        while v.last().is_some_and(|l| l.trim().is_empty()) {
            v.pop();
        }
        v
    }

    /// Runs one step and returns its output lines.
    fn run(&mut self, step: &Step) -> Vec<String> {
        let Some(cmd) = step.cmd.strip_suffix(" &") else {
            let out = self.shell(&step.cmd).output().unwrap();
            self.status = out.status.code().unwrap_or(-1);
            return self.lines(&String::from_utf8_lossy(&out.stdout));
        };
        self.stop_background();
        let mut child = self.shell(&format!("exec {cmd}")).spawn().unwrap();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let out = child.stdout.take().unwrap();
        let sink = Arc::clone(&seen);
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                sink.lock().unwrap().push(l);
            }
        });
        let want = step.expected.len();
        let t0 = Instant::now();
        while seen.lock().unwrap().len() < want && t0.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(10));
        }
        let got = seen.lock().unwrap().join("\n");
        self.background = Some(child);
        self.lines(&got)
    }

    /// Ctrl-C to the background command, and wait until it has cleaned up.
    fn stop_background(&mut self) {
        if let Some(mut child) = self.background.take() {
            let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(3) {
                if let Ok(Some(_)) = child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Drop for Sandbox {
    fn drop(&mut self) {
        self.stop_background();
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}

fn updating() -> bool {
    std::env::var_os("MODARM_UPDATE_GOLDEN").is_some_and(|v| v == "1")
}

/// Runs every console block of `file`, its sections in parallel; returns
/// the failures, or rewrites the file when updating. The pictures rendered
/// are compared (or copied) from each section's sandbox.
fn run_file(file: &str) -> Vec<String> {
    let path = common::root().join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let steps = console_steps(&text);
    assert!(!steps.is_empty(), "{file}: no console block found");
    let mut sections: Vec<Vec<&Step>> = Vec::new();
    for s in &steps {
        match sections.last_mut() {
            Some(v) if v[0].section == s.section => v.push(s),
            _ => sections.push(vec![s]),
        }
    }
    let results: Vec<(Vec<Vec<String>>, Vec<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = sections
            .iter()
            .map(|steps| {
                scope.spawn(move || {
                    let mut sandbox = Sandbox::new();
                    let got: Vec<Vec<String>> = steps.iter().map(|s| sandbox.run(s)).collect();
                    sandbox.stop_background();
                    let pictures = steps.iter().filter_map(|s| picture(s, &sandbox)).collect();
                    (got, pictures)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut failures = Vec::new();
    let mut updates: Vec<(std::ops::Range<usize>, Vec<String>)> = Vec::new();
    for (section, (got, pictures)) in sections.iter().zip(results) {
        failures.extend(pictures);
        for (step, got) in section.iter().zip(got) {
            if !matches(&step.expected, &got) {
                failures.push(format!(
                    "{file}:{}: `{}` printed:\n{}\n--- but the file shows:\n{}\n",
                    step.line,
                    step.cmd,
                    got.join("\n"),
                    step.expected.join("\n")
                ));
                updates.push((step.lines.clone(), got));
            }
        }
    }
    if updating() && !updates.is_empty() {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        for (range, got) in updates.into_iter().rev() {
            lines.splice(range, got);
        }
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        return Vec::new();
    }
    failures
}

/// A step that renders `-o docs/NAME.png`: its picture against the one
/// shipped in docs/ (copied there when updating).
fn picture(step: &Step, sandbox: &Sandbox) -> Option<String> {
    let name = step.cmd.split_whitespace().skip_while(|w| *w != "-o").nth(1)?;
    if !(name.starts_with("docs/") && name.ends_with(".png")) {
        return None;
    }
    let (made, shipped) = (sandbox.dir.path().join(name), common::root().join(name));
    if updating() {
        std::fs::copy(&made, &shipped).unwrap();
        return None;
    }
    let why = differs(&made, &shipped)?;
    Some(format!("line {}: {name}: {why} (regenerate with MODARM_UPDATE_GOLDEN=1)", step.line))
}

/// The golden-image rule of tests/render.rs: at most 0.5 % of the pixels
/// may differ by more than 24 in a channel.
fn differs(made: &Path, shipped: &Path) -> Option<String> {
    let a = match image::open(made) {
        Ok(a) => a.to_rgb8(),
        Err(e) => return Some(format!("not rendered: {e}")),
    };
    let b = match image::open(shipped) {
        Ok(b) => b.to_rgb8(),
        Err(e) => return Some(e.to_string()),
    };
    if a.dimensions() != b.dimensions() {
        return Some(format!("size {:?}, shipped {:?}", a.dimensions(), b.dimensions()));
    }
    let bad = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| (i32::from(p[c]) - i32::from(q[c])).abs() > 24))
        .count();
    let total = (a.width() * a.height()) as usize;
    (bad * 200 > total).then(|| format!("{bad} of {total} pixels differ"))
}

#[test]
fn readme_and_grammar_examples_print_what_they_show() {
    let mut failures = run_file("README.md");
    failures.extend(run_file("GRAMMAR.md"));
    assert!(failures.is_empty(), "{} example(s) drifted:\n\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn elisions_match_only_what_they_stand_for() {
    let v = |s: &[&str]| s.iter().map(|l| l.to_string()).collect::<Vec<_>>();
    assert!(matches(&v(&["a", "...", "d"]), &v(&["a", "b", "c", "d"])));
    assert!(matches(&v(&["a", "...", "d"]), &v(&["a", "d"])));
    assert!(!matches(&v(&["a", "...", "d"]), &v(&["a", "b", "c"])));
    assert!(!matches(&v(&["a", "b"]), &v(&["a", "b", "c"])));
    assert!(line_matches("done in [..] s ([..] polls)", "done in 2.00 s (330 polls)"));
    assert!(line_matches("/dev/pts/[..]", "/dev/pts/12"));
    assert!(!line_matches("done in [..] s", "done in 2.00 ms"));
    assert!(!line_matches("exit 1", "exit 12"));
}
