//! `modarm check`: the dry run. Parses and checks each program, then runs
//! it on the kinematic model, printing every command as it executes (human
//! lines, or JSON lines with `--format json`) and a summary; or, with a CI
//! format, one SARIF / JUnit / GitHub report of every program. Several
//! programs share the one cell and run on `--jobs` threads, each buffered
//! and printed in the order given, so the output never depends on timing.

use std::io::{BufRead, Write};
use std::path::Path;

use serde_json::json;

use crate::ci::{FileResult, Finding, Invocation};
use crate::diag::Severity;
use crate::exit;
use crate::program::interp::{Command, Outcome, Problem, Sink, Summary};

use super::args::{CheckArgs, Format};
use super::ordered::{self, Emitted};
use super::{Context, Failure};

pub fn run(ctx: &Context, a: &CheckArgs) -> Result<u8, Failure> {
    if a.step && a.programs.len() > 1 {
        return Err(Failure::Usage(format!(
            "--step checks one program at a time, and {} are given; leave out --step or give one PROGRAM",
            a.programs.len()
        )));
    }
    if a.report.is_some() && a.programs.len() > 1 {
        return Err(Failure::Usage(format!(
            "--report writes the page of one program, and {} are given; give one PROGRAM per --report FILE",
            a.programs.len()
        )));
    }
    let cell = match ctx.cell(&a.scheme) {
        Ok(cell) => cell,
        // A CI report is written whatever went wrong, with the scheme's findings.
        Err(f) if ctx.format.is_ci() => {
            let (code, result) = failed_file(f, &a.scheme.display().to_string());
            print_ci(ctx.format, "check", &[result]);
            return Ok(code);
        }
        Err(f) => return Err(f),
    };
    // One program in a listing format streams as it runs, as it always has.
    if a.programs.len() == 1 && !ctx.format.is_ci() {
        let stdout = std::io::stdout();
        let mut out = std::io::BufWriter::new(stdout.lock());
        let checked = check_one(ctx, a, &cell, &a.programs[0], &mut out, &mut std::io::stderr(), false)?;
        return Ok(checked.code);
    }
    let mut codes = Vec::with_capacity(a.programs.len());
    let mut results = Vec::new();
    let mut shown = Shown::default();
    check_all(ctx, a, &cell, |i, b| {
        codes.push(b.code);
        if ctx.format.is_ci() {
            results.extend(b.result);
        } else {
            shown.print(ctx, &a.programs[i], &b);
        }
    });
    let code = codes.iter().copied().max().unwrap_or(exit::OK);
    if ctx.format.is_ci() {
        print_ci(ctx.format, "check", &results);
    } else if !ctx.json() {
        let clean = codes.iter().filter(|c| **c == exit::OK).count();
        let mut out = std::io::stdout().lock();
        let _ =
            writeln!(out, "\nchecked {} programs: {clean} clean, {} with problems", codes.len(), codes.len() - clean);
        let _ = out.flush();
    }
    Ok(code)
}

/// Every program checked on `--jobs` threads (default: one per core, or
/// `RAYON_NUM_THREADS`), each into its own buffer, handed to `each` in
/// input order as soon as its turn comes.
fn check_all(ctx: &Context, a: &CheckArgs, cell: &crate::cell::Cell, mut each: impl FnMut(usize, Buffered) + Send) {
    let threads = ordered::threads(a.jobs.map(usize::from)).min(a.programs.len());
    let multi = a.programs.len() > 1;
    let mut programs = a.programs.iter().enumerate();
    let work = |_: &mut (), (i, program): (usize, &std::path::PathBuf)| {
        let mut b = Buffered { code: exit::OK, out: Vec::new(), err: Vec::new(), result: None };
        let name = program.display().to_string();
        match check_one(ctx, a, cell, program, &mut b.out, &mut b.err, multi) {
            Ok(c) => {
                b.code = c.code;
                b.result = Some(FileResult { file: name, findings: c.findings, summary: c.summary });
            }
            Err(f) if ctx.format.is_ci() => {
                let (code, result) = failed_file(f, &name);
                b.code = code;
                b.result = Some(result);
            }
            Err(f) => b.code = ctx.write_failure(f, Some(&name), &mut b.out, &mut b.err),
        }
        (i, b)
    };
    let emit = |(i, b): (usize, Buffered)| {
        each(i, b);
        Emitted::More
    };
    // A window of two per thread: a finished program waits for the ones
    // before it, not for the whole list.
    ordered::run(threads, 2 * threads, || programs.next(), || (), work, emit);
}

/// Prints several programs' outputs, each after its header (a file's
/// messages before its listing, as one program prints them).
#[derive(Default)]
struct Shown {
    count: usize,
}

impl Shown {
    fn print(&mut self, ctx: &Context, program: &Path, b: &Buffered) {
        let mut out = std::io::stdout().lock();
        let mut err = std::io::stderr().lock();
        if !ctx.json() {
            let _ = writeln!(out, "{}==> {} <==", if self.count > 0 { "\n" } else { "" }, program.display());
            let _ = out.flush();
        }
        self.count += 1;
        let _ = err.write_all(&b.err);
        let _ = err.flush();
        let _ = out.write_all(&b.out);
        let _ = out.flush();
    }
}

/// One program's output, kept until the programs before it are printed.
struct Buffered {
    code: u8,
    out: Vec<u8>,
    err: Vec<u8>,
    /// For the CI formats.
    result: Option<FileResult>,
}

/// What one program's check found.
struct Checked {
    code: u8,
    findings: Vec<Finding>,
    summary: String,
}

/// Checks and dry-runs `program` on `cell`, its listing to `out` and its
/// diagnostics to `err`; `tag_file` adds `file` to the JSON records that
/// lack it (several programs in one output).
fn check_one(
    ctx: &Context,
    a: &CheckArgs,
    cell: &crate::cell::Cell,
    program: &Path,
    out: &mut dyn Write,
    err: &mut dyn Write,
    tag_file: bool,
) -> Result<Checked, Failure> {
    let job = ctx.job(cell, program, a.positions.as_deref(), a.inputs.as_deref(), a.limits.limits())?;
    let diags = &job.diagnostics;
    let file = job.source.name.as_str();
    let warnings = diags.iter().filter(|d| d.severity == Severity::Warning).count() as u64;
    let errors = diags.len() as u64 - warnings;
    let report = job.report();
    let mut findings = Finding::from_report(&report);
    if ctx.json() {
        for v in crate::json::diagnostics(&report) {
            let _ = writeln!(out, "{v}");
        }
    } else if ctx.format == Format::Human && !report.items.is_empty() {
        let _ = write!(err, "{}", report.render(ctx.color));
        let _ = err.flush();
    }
    let tag = tag_file.then_some(file);
    if errors > 0 {
        let summary = Summary { problems: errors, warnings, ..Summary::default() };
        let text = finish(ctx, out, &summary, false, tag);
        write_report(ctx, a, &job, &summary, None)?;
        return Ok(Checked { code: exit::INVALID, findings, summary: text.trim_end().to_string() });
    }

    let mut trace = a.report.as_ref().map(|_| crate::report::Trace::default());
    let (mut summary, problems) = {
        let mut sink = Printer {
            format: ctx.format,
            step: a.step,
            out: &mut *out,
            pending: Vec::new(),
            problems: Vec::new(),
            file,
            tag,
        };
        let summary = match trace.as_mut() {
            Some(t) => job.run(&mut crate::report::Tee(&mut sink, t)),
            None => job.run(&mut sink),
        };
        (summary, sink.problems)
    };
    findings.extend(problems.iter().map(|p| Finding::from_problem(p, file)));
    summary.warnings += warnings;
    let text = finish(ctx, out, &summary, true, tag);
    write_report(ctx, a, &job, &summary, trace.as_ref())?;
    let code = if summary.problems > 0 || summary.aborted { exit::INVALID } else { exit::OK };
    Ok(Checked { code, findings, summary: text.trim_end().to_string() })
}

/// Writes `--report FILE` when asked: the page of the run (or of the
/// static errors that kept it from running), atomically.
fn write_report(
    ctx: &Context,
    a: &CheckArgs,
    job: &crate::job::Job<'_>,
    summary: &Summary,
    trace: Option<&crate::report::Trace>,
) -> Result<(), Failure> {
    let Some(path) = &a.report else { return Ok(()) };
    let input = crate::report::Input { job, summary, trace, loads: None };
    let page = crate::report::html(&input).map_err(|e| Failure::Wrong(format!("{}: {e}", path.display())))?;
    crate::fsutil::write_atomic(path, page.as_bytes())
        .map_err(|e| Failure::Usage(format!("cannot write the report {}: {e}", path.display())))?;
    // On stderr: stdout stays the listing (or the JSON lines) it always was.
    if ctx.format == Format::Human {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// A program (or the scheme) that could not be checked, as a CI file
/// result: its findings and what the human output says.
fn failed_file(f: Failure, file: &str) -> (u8, FileResult) {
    let (code, findings) = match f {
        Failure::Usage(m) => (exit::USAGE, vec![Finding::error(crate::codes::Code::E0601, m, file)]),
        Failure::Unreadable { file, message } => {
            (exit::USAGE, vec![Finding::error(crate::codes::Code::E0601, message, &file)])
        }
        Failure::Wrong(m) => (exit::INVALID, vec![Finding::error(crate::codes::Code::E0602, m, file)]),
        Failure::Invalid(r) => (exit::INVALID, Finding::from_report(&r)),
        Failure::UnreadableAt(r) => (exit::USAGE, Finding::from_report(&r)),
    };
    let n = findings.len();
    let summary = format!("not checked: {n} error{}", if n == 1 { "" } else { "s" });
    (code, FileResult { file: file.to_string(), findings, summary })
}

/// Prints the report of `files` in a CI format.
pub(super) fn print_ci(format: Format, command: &str, files: &[FileResult]) {
    let inv = Invocation { command, files };
    let text = match format {
        Format::Sarif => crate::ci::sarif::render(&inv),
        Format::Junit => crate::ci::junit::render(&inv),
        Format::Github => crate::ci::github::render(&inv),
        Format::Human | Format::Json => return,
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}

/// Writes the end of a program's output (the JSON `summary` record, or the
/// human closing lines) and returns the human closing lines.
fn finish(ctx: &Context, out: &mut dyn Write, s: &Summary, ran: bool, file: Option<&str>) -> String {
    let text = closing_lines(s, ran);
    if ctx.json() {
        let mut v = summary_record(s, ran);
        if let Some(f) = file {
            v["file"] = json!(f);
        }
        let _ = writeln!(out, "{v}");
    } else if ctx.format == Format::Human {
        let _ = write!(out, "{text}");
    }
    let _ = out.flush();
    text
}

/// The human output's closing lines: problems not shown, not run, the
/// summary, a limit that stopped the run.
fn closing_lines(s: &Summary, ran: bool) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    if s.unreported > 0 {
        let _ = writeln!(
            out,
            "... and {} more problem(s) not shown (the first {} are; see --max-problems)",
            s.unreported,
            s.problems + s.warnings - s.unreported
        );
    }
    if !ran {
        let _ = writeln!(out, "not run: the program has {} error(s)", s.problems);
    }
    let _ = writeln!(
        out,
        "summary: {} commands, {} motions, {} problems, {} warnings, cycle time {:.2} s, path length {:.1} mm{}{}",
        s.commands,
        s.motions,
        s.problems,
        s.warnings,
        s.cycle_time,
        s.path_length,
        if s.stopped { ", ended by STOP" } else { "" },
        if s.aborted { ", ABORTED in step mode" } else { "" },
    );
    let peaks: Vec<String> =
        s.peak_load_pct.iter().enumerate().filter_map(|(i, p)| p.map(|p| format!("J{} {p:.0}%", i + 1))).collect();
    if ran && !peaks.is_empty() {
        let _ = writeln!(out, "peak load (of rated torque/force): {}", peaks.join(", "));
    }
    if let Some(hit) = &s.limit {
        let (what, flag) = match hit.limit {
            "time" => ("simulated time", "--max-time"),
            _ => ("executed commands", "--max-commands"),
        };
        let _ = writeln!(
            out,
            "stopped: the dry run reached its limit of {what} at line {}:{} ({flag} raises it)",
            hit.line, hit.col
        );
    }
    out
}

/// The `summary` record: the interpreter's totals with their units named,
/// `ok` when the run was clean.
fn summary_record(s: &Summary, ran: bool) -> serde_json::Value {
    let mut v = serde_json::to_value(s).expect("json");
    if let Some(o) = v.as_object_mut() {
        for (old, new) in [("cycle_time", "cycle_time_s"), ("path_length", "path_length_mm")] {
            if let Some(x) = o.remove(old) {
                o.insert(new.into(), x);
            }
        }
    }
    v["ran"] = json!(ran);
    v["ok"] = json!(s.problems == 0 && !s.aborted);
    crate::json::record("summary", v)
}

/// One `command` record: written straight from a borrowed struct, so the
/// line of every executed command (up to --max-commands) needs no tree.
/// The fields are in alphabetical order of their JSON names, as every
/// record's keys are (docs/JSON.md).
#[derive(serde::Serialize)]
struct CommandLine<'a> {
    col: usize,
    depth: usize,
    duration_s: f64,
    /// Motions only: where the arm ended, joint values (deg / mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    end_joints: Option<Vec<f64>>,
    /// Motions only: the active tool point's pose there, `x y z rx ry rz`
    /// (mm, deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    end_pose: Option<[f64; 6]>,
    /// Only when several programs share the output.
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<&'a str>,
    line: usize,
    ok: bool,
    outcome: &'a str,
    schema: u32,
    text: &'a str,
    time_s: f64,
    #[serde(rename = "type")]
    kind: &'static str,
}

/// A run-time problem of the dry run as a `problem` record: the error shape
/// (`code` is the problem's E-code, or its kind when it has none) and where
/// in the run it happened.
pub(crate) fn problem_record(p: &Problem, file: &str) -> serde_json::Value {
    let kind = json!(p.kind);
    let code = p.code.map_or(kind.clone(), |c| json!(c));
    let mut v = json!({
        "code": code,
        "severity": p.severity,
        "message": p.message,
        "file": file,
        "line": p.line,
        "col": p.col,
        "help": null,
        "kind": kind,
        "command": p.command,
        "time_s": p.time,
        "fraction": p.fraction,
    });
    if let Some(j) = p.joint {
        v["joint"] = json!(j);
    }
    if !p.modules.is_empty() {
        v["modules"] = json!(p.modules);
    }
    crate::json::record("problem", v)
}

/// Prints the run as it happens.
struct Printer<'w, W: Write + ?Sized> {
    format: Format,
    step: bool,
    out: &'w mut W,
    /// Problems of the running command, printed after its line.
    pending: Vec<Problem>,
    /// Every problem printed, kept for the CI formats only.
    problems: Vec<Problem>,
    /// The program's name, the `file` of problem records.
    file: &'w str,
    /// The `file` of command records too (several programs).
    tag: Option<&'w str>,
}

impl<W: Write + ?Sized> Sink for Printer<'_, W> {
    fn before(&mut self, cmd: &Command) -> bool {
        if !self.step {
            return true;
        }
        let _ = self.out.flush();
        eprint!("step  line {:>4}: {}   [Enter = run, q = abort] ", cmd.line, cmd.text);
        let _ = std::io::stderr().flush();
        let mut answer = String::new();
        match std::io::stdin().lock().read_line(&mut answer) {
            Ok(0) | Err(_) => false,
            Ok(_) => !answer.trim().eq_ignore_ascii_case("q"),
        }
    }

    fn problem(&mut self, p: &Problem) {
        self.pending.push(p.clone());
    }

    fn done(&mut self, cmd: &Command, o: &Outcome) {
        let pending = std::mem::take(&mut self.pending);
        // A failed command says so in words too, never "ok ..." beside ok: false.
        let result = if o.ok {
            o.result.clone()
        } else {
            let mut kinds: Vec<&str> = pending.iter().map(|p| p.kind.as_str()).collect();
            kinds.dedup();
            format!("FAILED ({})", kinds.join(", "))
        };
        match self.format {
            Format::Json => {
                let line = CommandLine {
                    schema: crate::json::SCHEMA,
                    kind: "command",
                    file: self.tag,
                    line: cmd.line,
                    col: cmd.col,
                    text: cmd.text,
                    depth: cmd.depth,
                    time_s: crate::json::round(cmd.time, 3),
                    duration_s: crate::json::round(o.duration, 3),
                    end_joints: o.end.as_ref().map(|e| e.joints.iter().map(|v| crate::json::round(*v, 4)).collect()),
                    end_pose: o.end.as_ref().map(|e| {
                        let (x, r) = (e.pose.xyz, e.pose.rpy);
                        [x[0], x[1], x[2], r[0], r[1], r[2]].map(|v| crate::json::round(v, 4))
                    }),
                    outcome: &result,
                    ok: o.ok,
                };
                if serde_json::to_writer(&mut *self.out, &line).is_ok() {
                    let _ = writeln!(self.out);
                }
            }
            Format::Human => {
                let indent = "  ".repeat(cmd.depth.min(20));
                let text = format!("{indent}{}", cmd.text);
                let _ =
                    writeln!(self.out, "{:>5}  {:<44} {:<28} t={:.2} s", cmd.line, text, result, cmd.time + o.duration);
            }
            // The CI formats report the problems only.
            Format::Sarif | Format::Junit | Format::Github => {}
        }
        for p in &pending {
            self.print_problem(p);
        }
        // Only the CI formats report the problems at the end; a listing
        // keeps none, so its memory does not grow with the run.
        if self.format.is_ci() {
            self.problems.extend(pending);
        }
    }
}

impl<W: Write + ?Sized> Printer<'_, W> {
    fn print_problem(&mut self, p: &Problem) {
        match self.format {
            Format::Json => {
                let _ = writeln!(self.out, "{}", problem_record(p, self.file));
            }
            Format::Human => {
                let kind = match p.code {
                    Some(code) => format!("{} {code}", p.kind),
                    None => p.kind.to_string(),
                };
                let _ = writeln!(
                    self.out,
                    "       {}[{kind}]: line {}:{} {}",
                    crate::ci::severity_name(p.severity),
                    p.line,
                    p.col,
                    crate::ci::problem_text(p)
                );
            }
            Format::Sarif | Format::Junit | Format::Github => {}
        }
    }
}
