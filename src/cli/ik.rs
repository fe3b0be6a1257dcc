//! `modarm ik`: joint values for a tool pose (one, a batch, or a benchmark
//! of the solver on random reachable targets).

use std::io::{BufRead, Write};
use std::time::Duration;

use serde_json::json;

use crate::kinematics::ik::{Axes, BudgetClock, IkOptions, IkReport, Mask, Solver};
use crate::kinematics::ik_stats::{self, IkStats};
use crate::kinematics::pose::{fmt_num, PoseJson};
use crate::kinematics::{Chain, Pose};

use super::args::{IkArgs, MaskAxes};
use super::ordered::{self, Emitted};
use super::{Context, Failure};

/// Most targets `--bench` draws.
const MAX_BENCH: usize = 1_000_000;

pub fn run(ctx: &Context, a: &IkArgs) -> Result<u8, Failure> {
    let (_catalog, scheme, chain) = ctx.scheme(&a.scheme)?;
    let axes = match a.mask_axes {
        MaskAxes::World => Axes::World,
        MaskAxes::Tool => Axes::Tool,
    };
    let mask = if a.position_only {
        Mask { axes, ..Mask::POSITION }
    } else if let Some(m) = &a.mask {
        Mask::parse(m, axes).map_err(|e| Failure::Usage(format!("--mask: {e}")))?
    } else {
        Mask { axes, ..Mask::FULL }
    };
    // The benchmark protocol is a 5 ms CPU budget; a plain solve is bounded
    // by iterations alone unless a time is asked for.
    let ms = a.budget_ms.or(a.bench.map(|_| 5.0));
    if let Some(ms) = ms {
        if !(ms.is_finite() && ms > 0.0 && ms <= 3_600_000.0) {
            return Err(Failure::Usage(format!(
                "--budget-ms {}: give a time in ms between 0 and 3600000",
                crate::diag::Num(ms)
            )));
        }
    }
    let budget = ms.map_or(Duration::MAX, |ms| Duration::from_secs_f64(ms / 1000.0));
    let max_iterations = if a.bench.is_some() { usize::MAX } else { a.max_iterations };
    let opts = IkOptions { mask, budget, max_iterations, ..IkOptions::default() };
    if chain.dof() == 0 {
        return Err(Failure::Wrong(format!("{}: the scheme has no actuated joints to solve for", a.scheme.display())));
    }

    if let Some(n) = a.bench {
        return bench(ctx, &scheme.name, &chain, n, &opts, ms.unwrap_or(5.0));
    }
    let seed = seed(&chain, a.seed.as_deref())?;
    if let Some(path) = &a.batch {
        return batch(ctx, &chain, &opts, &seed, path);
    }
    let mut solver = Solver::new(&chain, opts).map_err(|e| Failure::Wrong(e.to_string()))?;
    let text = a.pose.as_deref().unwrap_or_default();
    let target = Pose::parse(text).map_err(|e| Failure::Usage(format!("--pose: {e}")))?.to_iso();
    let sol = solver.solve(&target, &seed).map_err(|e| Failure::Wrong(e.to_string()))?;
    let r = &sol.report;
    if ctx.json() {
        let mut doc = answer_json(&chain, &sol.q, r);
        doc["tool"] = json!(PoseJson::from_iso(&chain.fk_tool(&sol.q)));
        crate::json::round_numbers(&mut doc);
        println!("{doc}");
    } else {
        if !r.reached {
            println!(
                "unreachable: closest {} mm / {} deg away",
                fmt_short(r.position_error),
                fmt_short(r.orientation_error.to_degrees())
            );
        }
        println!("joints      {}  ({})", user_joints(&chain, &sol.q), units(&chain));
        println!("error       {} mm  {} deg", fmt_err(r.position_error), fmt_err(r.orientation_error.to_degrees()));
        println!("iterations  {}  (restarts {})", r.iterations, r.restarts);
    }
    Ok(if r.reached { crate::exit::OK } else { crate::exit::INVALID })
}

/// The seed from `--seed` (deg / mm), or the home pose.
fn seed(chain: &Chain, text: Option<&str>) -> Result<Vec<f64>, Failure> {
    super::context::joint_values(chain, text, "--seed")
}

/// One line of a batch, read and parsed on the reading thread.
enum BatchLine {
    Pose { number: usize, pose: Pose },
    Bad { number: usize, col: usize, message: String },
}

/// How many chunks of lines may be in flight (read, not yet printed).
const BATCH_WINDOW: usize = 64;

/// Lines handed to a worker at once: one hand-over (and one wake-up of
/// the printing thread) per line cost a fifth more CPU on two cores.
const BATCH_CHUNK: usize = 16;

/// Solves every line of `path` on every core (`RAYON_NUM_THREADS` workers,
/// one solver each) and prints the answers in line order as each one's
/// turn comes: the same bytes as one thread, since a solve is bounded by
/// iterations and seeded per call.
fn batch(ctx: &Context, chain: &Chain, opts: &IkOptions, seed: &[f64], path: &std::path::Path) -> Result<u8, Failure> {
    let name = path.display().to_string();
    let mut reader: Box<dyn BufRead> = if name == "-" {
        Box::new(std::io::BufReader::new(std::io::stdin()))
    } else {
        let f = std::fs::File::open(path).map_err(|e| Failure::unreadable(&name, e))?;
        Box::new(std::io::BufReader::new(f))
    };
    Solver::new(chain, opts.clone()).map_err(|e| Failure::Wrong(e.to_string()))?;
    let mut read_error = None;
    let mut number = 0;
    let mut bytes = Vec::new();
    let mut next = || loop {
        bytes.clear();
        number += 1;
        match reader.read_until(b'\n', &mut bytes) {
            Ok(0) => return None,
            Ok(_) => {}
            Err(e) => {
                read_error = Some(Failure::unreadable(&name, e));
                return None;
            }
        }
        // A line that is not UTF-8 is a bad line at its place, like any
        // other; the stream goes on.
        let (parsed, col) = match std::str::from_utf8(&bytes) {
            Ok(line) => {
                let text = line.trim();
                if text.is_empty() || text.starts_with('#') {
                    continue;
                }
                (Pose::parse(text), 1)
            }
            Err(e) => {
                let at = e.valid_up_to();
                let col = String::from_utf8_lossy(&bytes[..at]).chars().count() + 1;
                (Err(format!("not UTF-8 text: byte 0x{:02X} at column {col}", bytes[at])), col)
            }
        };
        return Some(match parsed {
            Ok(pose) => BatchLine::Pose { number, pose },
            Err(message) => BatchLine::Bad { number, col, message },
        });
    };
    let json = ctx.json();
    let file = if name == "-" { "<stdin>" } else { name.as_str() };
    let solve = |state: &mut (Solver, Vec<f64>), line: BatchLine| -> Result<(String, bool), String> {
        let (solver, q) = state;
        Ok(match line {
            BatchLine::Bad { number, col, message } => {
                let text = if json {
                    let e = crate::json::Error {
                        file: Some(file),
                        line: Some(number),
                        col: Some(col),
                        help: Some("give `x y z rx ry rz` (mm, deg) on each line; `#` starts a comment"),
                        ..crate::json::Error::new(crate::codes::Code::E0603, &message)
                    };
                    e.record().to_string()
                } else {
                    format!("error {name}:{number}: {message}")
                };
                (text, false)
            }
            BatchLine::Pose { number, pose } => {
                let r = solver.solve_into(&pose.to_iso(), seed, q).map_err(|e| e.to_string())?;
                let text = if json {
                    let mut doc = answer_json(chain, q, &r);
                    doc["line"] = json!(number);
                    doc.to_string()
                } else {
                    format!(
                        "{} {} {} {} {}",
                        if r.reached { "ok" } else { "unreachable" },
                        user_joints(chain, q),
                        fmt_err(r.position_error),
                        fmt_err(r.orientation_error.to_degrees()),
                        r.iterations
                    )
                };
                (text, r.reached)
            }
        })
    };
    let init = || (Solver::new(chain, opts.clone()).expect("checked above"), vec![0.0; chain.dof()]);
    let mut out = std::io::BufWriter::new(std::io::stdout());
    let mut code = crate::exit::OK;
    let mut failed = None;
    let mut emit = |r: Result<(String, bool), String>| match r {
        Ok((text, ok)) => {
            if !ok {
                code = crate::exit::INVALID;
            }
            // Broken pipe: the reader has gone; stop quietly.
            match writeln!(out, "{text}") {
                Ok(()) => Emitted::More,
                Err(_) => Emitted::Stop,
            }
        }
        Err(e) => {
            failed = Some(e);
            Emitted::Stop
        }
    };
    let chunks = || {
        let chunk: Vec<BatchLine> = std::iter::from_fn(&mut next).take(BATCH_CHUNK).collect();
        (!chunk.is_empty()).then_some(chunk)
    };
    // A chunk's answers stop at the first that failed, as its emitting does.
    let solve_all = |state: &mut (Solver, Vec<f64>), chunk: Vec<BatchLine>| {
        let mut answers = Vec::with_capacity(chunk.len());
        for line in chunk {
            let r = solve(state, line);
            let failed = r.is_err();
            answers.push(r);
            if failed {
                break;
            }
        }
        answers
    };
    let emit_all = |answers: Vec<Result<(String, bool), String>>| {
        for r in answers {
            if let Emitted::Stop = emit(r) {
                return Emitted::Stop;
            }
        }
        Emitted::More
    };
    ordered::run(ordered::threads(None), BATCH_WINDOW, chunks, init, solve_all, emit_all);
    let _ = out.flush();
    if let Some(e) = failed {
        return Err(Failure::Wrong(e));
    }
    if let Some(e) = read_error {
        return Err(e);
    }
    Ok(code)
}

fn bench(ctx: &Context, name: &str, chain: &Chain, n: usize, opts: &IkOptions, ms: f64) -> Result<u8, Failure> {
    // The targets are drawn up front: a million is minutes of solving already.
    if !(1..=MAX_BENCH).contains(&n) {
        return Err(Failure::Usage(format!("--bench {n}: give 1..{MAX_BENCH} targets")));
    }
    let targets = ik_stats::random_targets(chain, n, ik_stats::TARGET_SEED);
    // The budget runs on the thread's CPU time so a loaded machine does not
    // turn preemption into misses.
    let opts = IkOptions { clock: BudgetClock::Thread, ..opts.clone() };
    let s = ik_stats::run(chain, &targets, &opts, |_| {}).map_err(|e| Failure::Wrong(e.to_string()))?;
    let what = mask_name(&opts.mask);
    if ctx.json() {
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        let doc = json!({
            "ok": true,
            "scheme": name,
            "dof": chain.dof(),
            "targets": s.targets,
            "solved": s.solved,
            "rate": s.rate(),
            "mask": what,
            "budget_ms": ms,
            "mean_us": us(s.mean),
            "median_us": us(s.median),
            "p99_us": us(s.p99),
            "max_us": us(s.max),
            "wall_mean_us": us(s.wall_mean),
            "wall_median_us": us(s.wall_median),
            "wall_p99_us": us(s.wall_p99),
            "wall_max_us": us(s.wall_max),
            "clock": "thread cpu time (budget and the plain figures); wall_* on the wall clock",
            "mean_iterations": s.mean_iterations,
        });
        println!("{}", crate::json::record("ik_bench", doc));
    } else {
        print_stats(name, chain, &s, &what, ms);
    }
    Ok(crate::exit::OK)
}

fn print_stats(name: &str, chain: &Chain, s: &IkStats, what: &str, ms: f64) {
    println!(
        "{name} ({} joints): {} targets, {what}, seed mid-range, budget {} ms (thread CPU time)",
        chain.dof(),
        s.targets,
        fmt_short(ms)
    );
    println!("solved      {} / {} ({:.2} %)", s.solved, s.targets, 100.0 * s.rate());
    println!(
        "cpu time    mean {}, median {}, p99 {}, max {}",
        fmt_time(s.mean),
        fmt_time(s.median),
        fmt_time(s.p99),
        fmt_time(s.max)
    );
    println!(
        "wall time   mean {}, median {}, p99 {}, max {}",
        fmt_time(s.wall_mean),
        fmt_time(s.wall_median),
        fmt_time(s.wall_p99),
        fmt_time(s.wall_max)
    );
    println!("iterations  mean {:.1}", s.mean_iterations);
}

fn mask_name(m: &Mask) -> String {
    if m.components == [true; 6] {
        "full pose".into()
    } else if m.components == Mask::POSITION.components {
        "position only".into()
    } else {
        let f: Vec<&str> = m.components.iter().map(|c| if *c { "1" } else { "0" }).collect();
        format!("mask {} ({})", f.join(" "), if m.axes == Axes::Tool { "tool axes" } else { "world axes" })
    }
}

/// An `ik` record; `ok` and `reached` agree (reached within tolerance).
fn answer_json(chain: &Chain, q: &[f64], r: &IkReport) -> serde_json::Value {
    crate::json::record(
        "ik",
        json!({
            "ok": r.reached,
            "reached": r.reached,
            "joints": chain.to_user(q),
            "error_mm": r.position_error,
            "error_deg": r.orientation_error.to_degrees(),
            "iterations": r.iterations,
            "restarts": r.restarts,
        }),
    )
}

fn user_joints(chain: &Chain, q: &[f64]) -> String {
    chain.to_user(q).iter().map(|v| fmt_num(*v)).collect::<Vec<_>>().join(" ")
}

fn units(chain: &Chain) -> String {
    chain.joints.iter().enumerate().map(|(i, j)| format!("J{} {}", i + 1, j.unit())).collect::<Vec<_>>().join(", ")
}

/// Errors are tiny when reached: show them in scientific notation.
fn fmt_err(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x < 1e-3 {
        format!("{x:.1e}")
    } else {
        fmt_num(x)
    }
}

fn fmt_short(x: f64) -> String {
    let s = format!("{x:.1}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

fn fmt_time(d: Duration) -> String {
    let us = d.as_secs_f64() * 1e6;
    if us < 1000.0 {
        format!("{us:.1} us")
    } else {
        format!("{:.2} ms", us / 1000.0)
    }
}
