//! `modarm check`: the dry run. Parses and checks the program, then runs it
//! on the kinematic model, printing every command as it executes (human
//! lines, or JSON lines with `--format json`) and a summary.

use std::io::{BufRead, Write};

use serde_json::json;

use crate::diag::Severity;
use crate::exit;
use crate::program::interp::{Command, Outcome, Problem, Sink, Summary};

use super::args::CheckArgs;
use super::{Context, Failure};

pub fn run(ctx: &Context, a: &CheckArgs) -> Result<u8, Failure> {
    let cell = ctx.cell(&a.scheme)?;
    let job = ctx.job(&cell, &a.program, a.positions.as_deref(), a.inputs.as_deref(), a.limits.limits())?;
    let diags = &job.diagnostics;

    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let warnings = diags.iter().filter(|d| d.severity == Severity::Warning).count() as u64;
    let errors = diags.len() as u64 - warnings;
    let report = job.report();
    if ctx.json() {
        for v in crate::json::diagnostics(&report) {
            let _ = writeln!(out, "{v}");
        }
    } else if !report.items.is_empty() {
        eprint!("{}", report.render(ctx.color));
    }
    if errors > 0 {
        let summary = Summary { problems: errors, warnings, ..Summary::default() };
        finish(ctx, &mut out, &summary, false);
        return Ok(exit::INVALID);
    }

    let mut summary = {
        let mut sink =
            Printer { json: ctx.json(), step: a.step, out: &mut out, pending: Vec::new(), file: &job.source.name };
        job.run(&mut sink)
    };
    summary.warnings += warnings;
    finish(ctx, &mut out, &summary, true);
    Ok(if summary.problems > 0 || summary.aborted { exit::INVALID } else { exit::OK })
}

fn finish(ctx: &Context, out: &mut impl Write, s: &Summary, ran: bool) {
    if ctx.json() {
        let _ = writeln!(out, "{}", summary_record(s, ran));
    } else {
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
    }
    let _ = out.flush();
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
#[derive(serde::Serialize)]
struct CommandLine<'a> {
    schema: u32,
    #[serde(rename = "type")]
    kind: &'static str,
    line: usize,
    col: usize,
    text: &'a str,
    depth: usize,
    time_s: f64,
    duration_s: f64,
    outcome: &'a str,
    ok: bool,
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
struct Printer<'w, W: Write> {
    json: bool,
    step: bool,
    out: &'w mut W,
    /// Problems of the running command, printed after its line.
    pending: Vec<Problem>,
    /// The program's name, the `file` of problem records.
    file: &'w str,
}

impl<W: Write> Sink for Printer<'_, W> {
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
        if self.json {
            let line = CommandLine {
                schema: crate::json::SCHEMA,
                kind: "command",
                line: cmd.line,
                col: cmd.col,
                text: cmd.text,
                depth: cmd.depth,
                time_s: crate::json::round(cmd.time, 3),
                duration_s: crate::json::round(o.duration, 3),
                outcome: &result,
                ok: o.ok,
            };
            if serde_json::to_writer(&mut *self.out, &line).is_ok() {
                let _ = writeln!(self.out);
            }
        } else {
            let indent = "  ".repeat(cmd.depth.min(20));
            let text = format!("{indent}{}", cmd.text);
            let _ = writeln!(self.out, "{:>5}  {:<44} {:<28} t={:.2} s", cmd.line, text, result, cmd.time + o.duration);
        }
        for p in &pending {
            self.print_problem(p);
        }
    }
}

impl<W: Write> Printer<'_, W> {
    fn print_problem(&mut self, p: &Problem) {
        if self.json {
            let _ = writeln!(self.out, "{}", problem_record(p, self.file));
        } else {
            let sev = match p.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            };
            let kind = match p.code {
                Some(code) => format!("{} {code}", p.kind),
                None => p.kind.to_string(),
            };
            let _ = writeln!(
                self.out,
                "       {sev}[{kind}]: line {}:{} `{}`: {} (t={:.2} s, {:.0}% of the move)",
                p.line,
                p.col,
                p.command,
                p.message,
                p.time,
                p.fraction * 100.0
            );
        }
    }
}
