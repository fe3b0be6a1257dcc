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
        for d in report.to_json() {
            let mut v = serde_json::to_value(&d).expect("json");
            v["type"] = json!("diagnostic");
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
        let mut sink = Printer { json: ctx.json(), step: a.step, out: &mut out, pending: Vec::new() };
        job.run(&mut sink)
    };
    summary.warnings += warnings;
    finish(ctx, &mut out, &summary, true);
    Ok(if summary.problems > 0 || summary.aborted { exit::INVALID } else { exit::OK })
}

fn finish(ctx: &Context, out: &mut impl Write, s: &Summary, ran: bool) {
    if ctx.json() {
        let mut v = serde_json::to_value(s).expect("json");
        v["type"] = json!("summary");
        v["ran"] = json!(ran);
        v["clean"] = json!(s.problems == 0 && !s.aborted);
        let _ = writeln!(out, "{v}");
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

/// One `{"type":"command",...}` JSON line.
#[derive(serde::Serialize)]
struct CommandLine<'a> {
    #[serde(rename = "type")]
    kind: &'static str,
    line: usize,
    col: usize,
    text: &'a str,
    depth: usize,
    time: f64,
    duration: f64,
    result: &'a str,
    ok: bool,
}

/// Prints the run as it happens.
struct Printer<'w, W: Write> {
    json: bool,
    step: bool,
    out: &'w mut W,
    /// Problems of the running command, printed after its line.
    pending: Vec<Problem>,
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
        if self.json {
            // Written straight from a borrowed struct: the line of every
            // executed command, up to --max-commands of them, without a tree.
            let line = CommandLine {
                kind: "command",
                line: cmd.line,
                col: cmd.col,
                text: cmd.text,
                depth: cmd.depth,
                time: round3(cmd.time),
                duration: round3(o.duration),
                result: &o.result,
                ok: o.ok,
            };
            if serde_json::to_writer(&mut *self.out, &line).is_ok() {
                let _ = writeln!(self.out);
            }
        } else {
            let result = if o.ok {
                o.result.clone()
            } else {
                let mut kinds: Vec<&str> = pending.iter().map(|p| p.kind).collect();
                kinds.dedup();
                format!("FAILED ({})", kinds.join(", "))
            };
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
            let mut v = serde_json::to_value(p).expect("json");
            v["type"] = json!("problem");
            v["time"] = json!(round3(p.time));
            v["fraction"] = json!(round3(p.fraction));
            let _ = writeln!(self.out, "{v}");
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

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}
