//! The interpreter: runs a checked program on the kinematic model (no
//! motors). Control flow is executed; every motion becomes a timed,
//! synchronised joint trajectory checked for joint limits, reach, straight
//! line following and collisions. Everything is streamed to a [`Sink`]:
//! nothing grows with the length of the run.

use nalgebra::{Rotation3, Translation3, Vector3};
use serde::Serialize;

use crate::diag::Severity;
use crate::kinematics::{Chain, Iso, Pose};
use crate::sim::centre::steps;
use crate::sim::plan::Planner;
use crate::sim::profile::Profile;

use super::ast::*;
use super::checks::Symbols;
use super::inputs::Inputs;
use super::limits::Limits;
use super::numbers::{self, evaluate, Quantity};
use super::positions::Positions;
use crate::codes::{Code, ProblemKind};

/// A command about to run or just run.
#[derive(Debug, Clone, Copy)]
pub struct Command<'s> {
    pub line: usize,
    pub col: usize,
    /// The command's text as written.
    pub text: &'s str,
    /// Subroutine / block nesting, for indentation.
    pub depth: usize,
    /// Seconds into the run when it starts.
    pub time: f64,
}

/// How a command ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// What happened, e.g. "ok", "OUT 3 ON", "IN 2 is OFF: ELSE".
    pub result: String,
    pub duration: f64,
    /// False when the command reported a problem.
    pub ok: bool,
}

/// One problem (or warning) met while running.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Problem {
    pub severity: Severity,
    /// What went wrong (its severity is the kind's).
    pub kind: ProblemKind,
    /// The stable code, for the kinds that have one (bad-value: E0524 out
    /// of range, E0525 no value; limit: E0526).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub code: Option<Code>,
    pub line: usize,
    pub col: usize,
    pub command: String,
    pub message: String,
    /// Joint involved (1-based), if one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint: Option<usize>,
    /// Module numbers involved (base = 0).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub modules: Vec<usize>,
    /// Seconds into the run.
    pub time: f64,
    /// Fraction (0..1) of the move at which it happened.
    pub fraction: f64,
}

/// Where the run's events go.
pub trait Sink {
    /// Called before each command; return false to abort the run.
    fn before(&mut self, _cmd: &Command) -> bool {
        true
    }
    fn done(&mut self, cmd: &Command, outcome: &Outcome);
    fn problem(&mut self, p: &Problem);
    /// A trajectory sample: time and joint values (internal units).
    fn sample(&mut self, _t: f64, _q: &[f64]) {}
    /// A digital I/O step, in program order between the samples of the
    /// motions around it (`modarm run` executes them on the drives).
    fn io(&mut self, _cmd: &Command, _event: &IoEvent) {}
}

/// A digital I/O step as the dry run met it. Numbers are the program's
/// I/O numbers; None when the expression is not a whole number >= 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IoEvent {
    /// `OUT n ON|OFF`.
    Out { n: Option<u32>, on: bool },
    /// `WAIT IN n ON|OFF [TIMEOUT s]`.
    WaitIn { n: Option<u32>, on: bool, timeout: Option<f64> },
    /// `GRIP CLOSE` (true) or `GRIP OPEN`.
    Grip { close: bool },
    /// `IF IN n ...`: the state the dry run assumed for input n.
    IfIn { n: Option<u32>, state: bool },
}

fn io_number(n: f64) -> Option<u32> {
    (n.fract() == 0.0 && (1.0..=f64::from(u32::MAX)).contains(&n)).then_some(n as u32)
}

/// Totals of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    pub commands: u64,
    pub motions: u64,
    pub problems: u64,
    pub warnings: u64,
    /// Estimated cycle time, s.
    pub cycle_time: f64,
    /// Tool path length, mm.
    pub path_length: f64,
    /// True when the user aborted in step mode.
    pub aborted: bool,
    /// True when a STOP ended the run.
    pub stopped: bool,
    /// The limit that ended the run, if one did.
    pub limit: Option<LimitHit>,
    /// Problems (and warnings) counted but not reported, past the
    /// problem limit.
    pub unreported: u64,
}

/// Where and why a limit of the dry run stopped it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitHit {
    /// "commands" (executed commands) or "time" (simulated time).
    pub limit: &'static str,
    /// The command at which it was hit.
    pub line: usize,
    pub col: usize,
}

/// Line starts, for O(log n) line:col lookups.
struct Lines {
    starts: Vec<usize>,
}

impl Lines {
    fn new(text: &str) -> Lines {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Lines { starts }
    }

    fn line_col(&self, text: &str, offset: usize) -> (usize, usize) {
        let line = self.starts.partition_point(|s| *s <= offset).max(1);
        let start = self.starts[line - 1];
        let col = text.get(start..offset).map_or(1, |s| s.chars().count() + 1);
        (line, col)
    }
}

enum Flow {
    Next,
    Stop,
    Abort,
    /// A limit of the dry run was hit (reported).
    Limit,
}

/// Where a motion goes, resolved.
enum Goal {
    Joints(Vec<f64>),
    Pose(Iso),
}

/// A run in progress.
pub struct Machine<'a> {
    chain: &'a Chain,
    text: &'a str,
    lines: Lines,
    syms: Symbols<'a>,
    positions: Option<&'a Positions>,
    same_scheme: bool,
    planner: Planner<'a>,
    inputs: &'a Inputs,
    limits: Limits,
    /// Problems passed to the sink so far.
    reported: u64,
    q: Vec<f64>,
    t: f64,
    speed: f64,
    vars: Vec<(String, f64)>,
    depth: usize,
    summary: Summary,
    buf: Vec<f64>,
    /// Whether the current command reported a problem.
    failed: bool,
}

/// What a run needs besides the program.
pub struct RunSetup<'a> {
    pub chain: &'a Chain,
    /// The program text (spans point into it).
    pub text: &'a str,
    pub positions: Option<&'a Positions>,
    /// False when the positions were taught on another scheme: taught
    /// joint values are then not trusted, their world poses are used.
    pub same_scheme: bool,
    pub planner: Planner<'a>,
    pub inputs: &'a Inputs,
    /// Bounds of the run (brought into their hard ranges).
    pub limits: Limits,
}

impl<'a> Machine<'a> {
    pub fn new(program: &'a Program, setup: RunSetup<'a>) -> Machine<'a> {
        let mut ignore = Vec::new();
        let syms = Symbols::collect(program, &mut ignore);
        Machine {
            chain: setup.chain,
            text: setup.text,
            lines: Lines::new(setup.text),
            syms,
            positions: setup.positions,
            same_scheme: setup.same_scheme,
            planner: setup.planner,
            inputs: setup.inputs,
            limits: setup.limits.clamped(),
            reported: 0,
            q: setup.chain.home(),
            t: 0.0,
            speed: 1.0,
            vars: Vec::new(),
            depth: 0,
            summary: Summary::default(),
            buf: Vec::new(),
            failed: false,
        }
    }

    /// Runs `program` from the home pose to its end (or STOP, or abort).
    pub fn run(mut self, program: &'a Program, sink: &mut dyn Sink) -> Summary {
        sink.sample(0.0, &self.q);
        match self.body(&program.body, sink) {
            Flow::Next => {}
            Flow::Stop => self.summary.stopped = true,
            Flow::Abort => self.summary.aborted = true,
            Flow::Limit => {}
        }
        self.summary.cycle_time = self.t;
        self.summary
    }

    fn body(&mut self, body: &'a [Stmt], sink: &mut dyn Sink) -> Flow {
        for st in body {
            match self.stmt(st, sink) {
                Flow::Next => {}
                other => return other,
            }
        }
        Flow::Next
    }

    fn command(&self, st: &Stmt) -> Command<'a> {
        let (line, col) = self.lines.line_col(self.text, st.span.start);
        Command { line, col, text: self.text.get(st.span.clone()).unwrap_or(""), depth: self.depth, time: self.t }
    }

    fn problem(&mut self, sink: &mut dyn Sink, cmd: &Command, kind: ProblemKind, message: String, extra: Extra) {
        let severity = kind.severity();
        match severity {
            Severity::Error => {
                self.summary.problems += 1;
                self.failed = true;
            }
            Severity::Warning => self.summary.warnings += 1,
        }
        // Past the limit problems are only counted (the summary says where
        // a run-ending limit was hit).
        if self.reported >= self.limits.problems {
            self.summary.unreported += 1;
            return;
        }
        self.reported += 1;
        let (line, col) = match extra.at {
            Some(offset) => self.lines.line_col(self.text, offset),
            None => (cmd.line, cmd.col),
        };
        sink.problem(&Problem {
            severity,
            kind,
            code: extra.code,
            line,
            col,
            command: cmd.text.to_string(),
            message,
            joint: extra.joint.map(|j| j + 1),
            modules: extra.modules,
            time: extra.time.unwrap_or(self.t),
            fraction: extra.fraction,
        });
    }

    fn stmt(&mut self, st: &'a Stmt, sink: &mut dyn Sink) -> Flow {
        if matches!(st.kind, StmtKind::Point { .. } | StmtKind::Coord { .. }) {
            return Flow::Next;
        }
        let cmd = self.command(st);
        if self.summary.commands >= self.limits.commands {
            let msg = format!(
                "the dry run stops here: it has executed {} commands, its limit (--max-commands)",
                self.limits.commands
            );
            self.limit(sink, &cmd, "commands", msg);
            return Flow::Limit;
        }
        if !sink.before(&cmd) {
            return Flow::Abort;
        }
        self.summary.commands += 1;
        self.failed = false;
        let start = self.t;
        let mut flow = Flow::Next;
        let result: String = match &st.kind {
            StmtKind::Point { .. } | StmtKind::Coord { .. } => String::new(),
            StmtKind::MoveJ { target, speed } => {
                let speed = self.speed_of(speed);
                match self.goal(target, &cmd, sink) {
                    Some(Goal::Joints(q)) => self.joint_move(q, speed, &cmd, sink),
                    Some(Goal::Pose(p)) => match self.solve(&p, &cmd, sink) {
                        Some(q) => self.joint_move(q, speed, &cmd, sink),
                        None => "not moved".into(),
                    },
                    None => "not moved".into(),
                }
            }
            StmtKind::MoveL { target, speed } => {
                let speed = self.speed_of(speed);
                match self.goal(target, &cmd, sink) {
                    Some(Goal::Joints(q)) => {
                        let p = self.chain.fk_tool(&q);
                        self.line_move(&p, speed, &cmd, sink)
                    }
                    Some(Goal::Pose(p)) => self.line_move(&p, speed, &cmd, sink),
                    None => "not moved".into(),
                }
            }
            StmtKind::Appro { straight, target, distance, speed } => {
                let speed = self.speed_of(speed);
                let d = self.value(distance, &numbers::DISTANCE, &cmd, sink);
                let pose = match self.goal(target, &cmd, sink) {
                    Some(Goal::Joints(q)) => Some(self.chain.fk_tool(&q)),
                    Some(Goal::Pose(p)) => Some(p),
                    None => None,
                };
                match (pose, d) {
                    (Some(p), Some(d)) => {
                        let back = p * Translation3::new(0.0, 0.0, -d);
                        self.cartesian(&back, *straight, speed, &cmd, sink)
                    }
                    _ => "not moved".into(),
                }
            }
            StmtKind::Depart { straight, distance, speed } => {
                let speed = self.speed_of(speed);
                match self.value(distance, &numbers::DISTANCE, &cmd, sink) {
                    Some(d) => {
                        let back = self.chain.fk_tool(&self.q) * Translation3::new(0.0, 0.0, -d);
                        self.cartesian(&back, *straight, speed, &cmd, sink)
                    }
                    None => "not moved".into(),
                }
            }
            StmtKind::MoveJoint { steps, speed } => {
                let speed = self.speed_of(speed);
                let mut q = self.q.clone();
                let mut valid = true;
                for s in steps {
                    match self.value(&s.delta, &numbers::JOINT_STEP, &cmd, sink) {
                        Some(d) => {
                            if let Some(j) = self.chain.joints.get(s.joint - 1) {
                                q[s.joint - 1] += j.from_user(d);
                            }
                        }
                        None => valid = false,
                    }
                }
                if valid {
                    self.joint_move(q, speed, &cmd, sink)
                } else {
                    "not moved".into()
                }
            }
            StmtKind::MoveRel { frame, steps, speed } => {
                let speed = self.speed_of(speed);
                let mut v = [0.0; 6];
                let mut valid = true;
                for s in steps {
                    let q = if s.axis < 3 { &numbers::SHIFT } else { &numbers::TURN };
                    match self.value(&s.delta, q, &cmd, sink) {
                        Some(d) => v[s.axis] = d,
                        None => valid = false,
                    }
                }
                if !valid {
                    sink.done(&cmd, &Outcome { result: "not moved".into(), duration: 0.0, ok: false });
                    return Flow::Next;
                }
                let rot = Rotation3::from_euler_angles(v[3].to_radians(), v[4].to_radians(), v[5].to_radians());
                let cur = self.chain.fk_tool(&self.q);
                let goal = match frame {
                    Frame::Tool => cur * Iso::from_parts(Translation3::new(v[0], v[1], v[2]), rot),
                    Frame::World => Iso::from_parts(
                        Translation3::from(cur.translation.vector + Vector3::new(v[0], v[1], v[2])),
                        rot * cur.rotation,
                    ),
                };
                self.line_move(&goal, speed, &cmd, sink)
            }
            StmtKind::Home { speed } => {
                let speed = self.speed_of(speed);
                self.joint_move(self.chain.home(), speed, &cmd, sink)
            }
            StmtKind::Speed(s) => {
                self.speed = s.fraction;
                format!("speed {}", speed_text(s.fraction))
            }
            StmtKind::Delay(e) => match self.value(e, &numbers::DELAY, &cmd, sink) {
                Some(s) => {
                    self.t += s;
                    format!("waited {s} s")
                }
                None => "not waited".into(),
            },
            StmtKind::Out { output, on } => match self.value(output, &numbers::SIGNAL, &cmd, sink) {
                Some(n) => {
                    sink.io(&cmd, &IoEvent::Out { n: io_number(n), on: *on });
                    format!("OUT {n} {}", on_off(*on))
                }
                None => "not set".into(),
            },
            StmtKind::WaitIn { input, on, timeout } => {
                let n = self.value(input, &numbers::SIGNAL, &cmd, sink);
                let to = match timeout {
                    Some(e) => self.value(e, &numbers::TIMEOUT, &cmd, sink).map(Some),
                    None => Some(None),
                };
                let (Some(n), Some(timeout)) = (n, to) else {
                    sink.done(&cmd, &Outcome { result: "not waited".into(), duration: 0.0, ok: false });
                    return Flow::Next;
                };
                let n = n as u32;
                sink.io(&cmd, &IoEvent::WaitIn { n: (n > 0).then_some(n), on: *on, timeout });
                match (self.inputs.wait(n, *on, self.t), timeout) {
                    (Some(w), Some(to)) if w > to => {
                        self.t += to;
                        self.problem(
                            sink,
                            &cmd,
                            ProblemKind::WaitTimeout,
                            format!("IN {n} did not turn {} within {to} s", on_off(*on)),
                            Extra::default(),
                        );
                        "timed out".into()
                    }
                    (Some(w), _) => {
                        self.t += w;
                        let how = if self.inputs.scripted(n) { "scripted" } else { "simulated" };
                        format!("IN {n} {} ({how})", on_off(*on))
                    }
                    (None, Some(to)) => {
                        self.t += to;
                        self.problem(
                            sink,
                            &cmd,
                            ProblemKind::WaitTimeout,
                            format!("IN {n} never turns {} in the input script", on_off(*on)),
                            Extra::default(),
                        );
                        "timed out".into()
                    }
                    (None, None) => {
                        self.problem(
                            sink,
                            &cmd,
                            ProblemKind::WaitForever,
                            format!(
                                "IN {n} never turns {} in the input script: the program would hang here",
                                on_off(*on)
                            ),
                            Extra::default(),
                        );
                        "would wait forever".into()
                    }
                }
            }
            StmtKind::Grip { close } => {
                sink.io(&cmd, &IoEvent::Grip { close: *close });
                if *close { "GRIP CLOSE" } else { "GRIP OPEN" }.into()
            }
            StmtKind::Print(s) => format!("PRINT {s}"),
            StmtKind::Pause(s) => format!("PAUSE {s} (dry run continues)"),
            StmtKind::Stop => {
                flow = Flow::Stop;
                "stop".into()
            }
            StmtKind::If { input, on, then, otherwise } => {
                // An input number without a value reads OFF (and is reported).
                let n = self.value(input, &numbers::SIGNAL, &cmd, sink);
                let state = n.is_some_and(|n| self.inputs.state(n as u32, self.t));
                let taken = state == *on;
                if let Some(n) = n {
                    sink.io(&cmd, &IoEvent::IfIn { n: io_number(n), state });
                }
                let shown = n.map_or("?".to_string(), |n| n.to_string());
                sink.done(
                    &cmd,
                    &Outcome {
                        result: format!("IN {shown} is {}: {}", on_off(state), if taken { "THEN" } else { "ELSE" }),
                        duration: 0.0,
                        ok: !self.failed,
                    },
                );
                self.depth += 1;
                let f = self.body(if taken { then } else { otherwise }, sink);
                self.depth -= 1;
                return f;
            }
            StmtKind::Loop { count, body } => {
                let Some(n) = self.value(count, &numbers::LOOP_COUNT, &cmd, sink) else {
                    sink.done(&cmd, &Outcome { result: "not run".into(), duration: 0.0, ok: false });
                    return Flow::Next;
                };
                let n = n as u64;
                sink.done(&cmd, &Outcome { result: format!("{n} times"), duration: 0.0, ok: true });
                // An empty body does nothing however often it runs.
                let n = if body.is_empty() { 0 } else { n };
                self.depth += 1;
                for _ in 0..n {
                    match self.body(body, sink) {
                        Flow::Next => {}
                        other => {
                            self.depth -= 1;
                            return other;
                        }
                    }
                }
                self.depth -= 1;
                return Flow::Next;
            }
            StmtKind::For { var, from, to, body } => {
                let a = self.value(from, &numbers::FOR_BOUND, &cmd, sink);
                let b = self.value(to, &numbers::FOR_BOUND, &cmd, sink);
                let (Some(a), Some(b)) = (a, b) else {
                    sink.done(&cmd, &Outcome { result: "not run".into(), duration: 0.0, ok: false });
                    return Flow::Next;
                };
                let (a, b) = (a as i64, b as i64);
                sink.done(&cmd, &Outcome { result: format!("{} = {a} to {b}", var.text), duration: 0.0, ok: true });
                // An empty body does nothing however often it runs.
                let b = if body.is_empty() { a - 1 } else { b };
                self.depth += 1;
                self.vars.push((var.key.clone(), 0.0));
                let mut f = Flow::Next;
                for i in a..=b {
                    self.vars.last_mut().expect("pushed").1 = i as f64;
                    f = self.body(body, sink);
                    if !matches!(f, Flow::Next) {
                        break;
                    }
                }
                self.vars.pop();
                self.depth -= 1;
                return f;
            }
            StmtKind::Call(name) => {
                let Some(sub) = self.syms.subs.get(&name.key).copied() else {
                    self.problem(
                        sink,
                        &cmd,
                        ProblemKind::UnknownSub,
                        format!("no SUB named `{}`", name.text),
                        Extra::default(),
                    );
                    sink.done(&cmd, &Outcome { result: "not called".into(), duration: 0.0, ok: false });
                    return Flow::Next;
                };
                if self.depth > 200 {
                    self.problem(
                        sink,
                        &cmd,
                        ProblemKind::Recursion,
                        "subroutine calls nested too deeply".into(),
                        Extra::default(),
                    );
                    return Flow::Stop;
                }
                sink.done(&cmd, &Outcome { result: format!("call {}", sub.name.text), duration: 0.0, ok: true });
                self.depth += 1;
                let f = self.body(&sub.body, sink);
                self.depth -= 1;
                return f;
            }
        };
        if self.t > self.limits.time && self.summary.limit.is_none() {
            let msg = format!(
                "the dry run stops here: its simulated time {:.2} s is over its limit of {} s (--max-time)",
                self.t, self.limits.time
            );
            self.problem(sink, &cmd, ProblemKind::Limit, msg, Extra { code: Some(Code::E0526), ..Extra::default() });
            self.summary.limit = Some(LimitHit { limit: "time", line: cmd.line, col: cmd.col });
            flow = Flow::Limit;
        }
        sink.done(&cmd, &Outcome { result, duration: self.t - start, ok: !self.failed });
        flow
    }

    /// Reports that limit `which` stops the run at `cmd` (not executed).
    fn limit(&mut self, sink: &mut dyn Sink, cmd: &Command, which: &'static str, message: String) {
        self.failed = true;
        self.problem(sink, cmd, ProblemKind::Limit, message, Extra { code: Some(Code::E0526), ..Extra::default() });
        self.summary.limit = Some(LimitHit { limit: which, line: cmd.line, col: cmd.col });
        sink.done(cmd, &Outcome { result: "not run (limit)".into(), duration: 0.0, ok: false });
    }

    fn speed_of(&self, s: &Option<Speed>) -> f64 {
        s.as_ref().map_or(self.speed, |s| s.fraction)
    }

    /// The value of `e` if it is one of `q`'s; else a bad-value problem at
    /// the expression (out of range: E0524; division by zero or overflow:
    /// E0525) and None.
    fn value(&mut self, e: &Expr, q: &Quantity, cmd: &Command, sink: &mut dyn Sink) -> Option<f64> {
        let vars = &self.vars;
        let lookup = |n: &Name| vars.iter().rev().find(|v| v.0 == n.key).map(|v| v.1);
        let (message, code, at) = match evaluate(e, &lookup) {
            Ok(Some(v)) => match q.fault(v) {
                None => return Some(v),
                Some(fault) => (format!("{fault}: {}", q.valid()), Code::E0524, e.span.start),
            },
            // Unknown names are refused by the checks before any run.
            Ok(None) => (format!("{} has no value here", q.what), Code::E0525, e.span.start),
            Err(err) => (format!("{}: {}", err.message(), q.valid()), Code::E0525, err.span().start),
        };
        self.problem(
            sink,
            cmd,
            ProblemKind::BadValue,
            message,
            Extra { code: Some(code), at: Some(at), ..Extra::default() },
        );
        None
    }

    fn goal(&mut self, target: &Target, cmd: &Command, sink: &mut dyn Sink) -> Option<Goal> {
        match target {
            Target::Joints { values, .. } => {
                let user: Vec<f64> =
                    values.iter().map(|e| self.value(e, &numbers::JOINT_VALUE, cmd, sink)).collect::<Option<_>>()?;
                if user.len() != self.chain.dof() {
                    self.problem(
                        sink,
                        cmd,
                        ProblemKind::BadValue,
                        format!("J() needs {} values", self.chain.dof()),
                        Extra::default(),
                    );
                    return None;
                }
                Some(Goal::Joints(self.chain.from_user(&user)))
            }
            Target::World { values, .. } => {
                let v: Vec<f64> = values
                    .iter()
                    .enumerate()
                    .map(|(i, e)| self.value(e, if i < 3 { &numbers::POSITION } else { &numbers::ANGLE }, cmd, sink))
                    .collect::<Option<_>>()?;
                if v.len() != 6 {
                    self.problem(sink, cmd, ProblemKind::BadValue, "W() needs 6 values".into(), Extra::default());
                    return None;
                }
                Some(Goal::Pose(Pose { xyz: [v[0], v[1], v[2]], rpy: [v[3], v[4], v[5]] }.to_iso()))
            }
            Target::Named { name, index, .. } => {
                if let Some((_, value)) = self.syms.points.get(&name.key).copied() {
                    return self.goal(value, cmd, sink);
                }
                let (decl, size) = self.syms.arrays.get(&name.key).copied()?;
                let vars = &self.vars;
                let lookup = |n: &Name| vars.iter().rev().find(|v| v.0 == n.key).map(|v| v.1);
                let i = match index.as_ref().map(|e| evaluate(e, &lookup)) {
                    Some(Ok(Some(i))) => i,
                    Some(Err(err)) => {
                        let msg =
                            format!("{}: an index of {} is a whole number in 1..={size}", err.message(), decl.text);
                        let ex = Extra { code: Some(Code::E0525), at: Some(err.span().start), ..Extra::default() };
                        self.problem(sink, cmd, ProblemKind::BadValue, msg, ex);
                        return None;
                    }
                    // No index, or unknown names: refused by the checks.
                    _ => f64::NAN,
                };
                if !(i.fract() == 0.0 && i >= 1.0 && i <= size as f64) {
                    self.problem(
                        sink,
                        cmd,
                        ProblemKind::IndexOutOfRange,
                        format!("index {i} is outside {}[1..{size}]", decl.text),
                        Extra::default(),
                    );
                    return None;
                }
                let i = i as usize;
                let Some(taught) = self.positions.and_then(|p| p.get(&name.key, i)) else {
                    self.problem(
                        sink,
                        cmd,
                        ProblemKind::NotTaught,
                        format!("{}[{i}] has not been taught yet", decl.text),
                        Extra::default(),
                    );
                    return None;
                };
                if self.same_scheme && taught.joints.len() == self.chain.dof() {
                    Some(Goal::Joints(self.chain.from_user(&taught.joints)))
                } else {
                    let w = taught.world;
                    Some(Goal::Pose(Pose { xyz: [w[0], w[1], w[2]], rpy: [w[3], w[4], w[5]] }.to_iso()))
                }
            }
        }
    }

    fn solve(&mut self, pose: &Iso, cmd: &Command, sink: &mut dyn Sink) -> Option<Vec<f64>> {
        let Some(cart) = self.planner.cartesian.as_mut() else {
            self.unsupported(cmd, sink);
            return None;
        };
        match cart.solve(pose, &self.q) {
            Ok(q) => Some(q),
            Err(m) => {
                let msg = format!(
                    "target {} is unreachable: closest {:.1} mm / {:.1} deg away{}",
                    Pose::from_iso(pose),
                    m.position_mm,
                    m.angle_deg,
                    if m.message.is_empty() { String::new() } else { format!(" ({})", m.message) }
                );
                self.problem(sink, cmd, ProblemKind::Unreachable, msg, Extra::default());
                None
            }
        }
    }

    fn unsupported(&mut self, cmd: &Command, sink: &mut dyn Sink) {
        self.problem(
            sink,
            cmd,
            ProblemKind::Unsupported,
            "world-pose targets and straight lines need the Cartesian solver, which this build lacks".into(),
            Extra::default(),
        );
    }

    fn cartesian(&mut self, pose: &Iso, straight: bool, speed: f64, cmd: &Command, sink: &mut dyn Sink) -> String {
        if straight {
            return self.line_move(pose, speed, cmd, sink);
        }
        match self.solve(pose, cmd, sink) {
            Some(q) => self.joint_move(q, speed, cmd, sink),
            None => "not moved".into(),
        }
    }

    /// Joint-interpolated move to `goal`: limits, timing, sweep.
    fn joint_move(&mut self, goal: Vec<f64>, speed: f64, cmd: &Command, sink: &mut dyn Sink) -> String {
        self.summary.motions += 1;
        let chain = self.chain;
        let from = std::mem::take(&mut self.q);
        // A target outside the limits: the drives would stop at the limit.
        for (i, j) in chain.joints.iter().enumerate() {
            let g = goal[i];
            if !(g >= j.min - 1e-9 && g <= j.max + 1e-9) {
                let lim = if g > j.max { j.max } else { j.min };
                let fraction =
                    if (g - from[i]).abs() > 0.0 { ((lim - from[i]) / (g - from[i])).clamp(0.0, 1.0) } else { 0.0 };
                let msg = format!(
                    "J{} (module {}) would go to {:.2} {}, outside its limits {:.1}..{:.1} {}",
                    i + 1,
                    j.module,
                    j.to_user(g),
                    j.unit(),
                    j.to_user(j.min),
                    j.to_user(j.max),
                    j.unit()
                );
                self.problem(
                    sink,
                    cmd,
                    ProblemKind::JointLimit,
                    msg,
                    Extra { joint: Some(i), modules: vec![j.module], fraction, ..Extra::default() },
                );
                self.q = from;
                return "not moved".into();
            }
        }
        let mut dist = [0.0; 16];
        let mut vmax = [0.0; 16];
        let mut amax = [0.0; 16];
        for (i, j) in chain.joints.iter().enumerate().take(16) {
            dist[i] = goal[i] - from[i];
            vmax[i] = j.max_speed * speed;
            amax[i] = j.max_accel;
        }
        let n = chain.dof().min(16);
        let profile = Profile::sync(&dist[..n], &vmax[..n], &amax[..n]);
        if let Some(col) = self.planner.collision.as_mut() {
            if let Some(c) = col.sweep(&from, &goal) {
                let time = self.t + profile.time_at(c.fraction);
                let msg = format!(
                    "collision of {} ({} {:.1} mm, limit {:.1} mm)",
                    c.describe(),
                    c.check,
                    c.distance,
                    c.limit,
                );
                self.problem(
                    sink,
                    cmd,
                    ProblemKind::Collision,
                    msg,
                    Extra { modules: c.modules(), fraction: c.fraction, time: Some(time), ..Extra::default() },
                );
            }
        }
        // Tool path length and trajectory samples.
        let steps = steps(chain, &from, &goal).min(1000);
        let mut q = from.clone();
        let mut prev = chain.fk_tool(&from).translation.vector;
        for k in 1..=steps {
            let s = k as f64 / steps as f64;
            for i in 0..q.len() {
                q[i] = from[i] + (goal[i] - from[i]) * s;
            }
            let p = chain.fk_tool(&q).translation.vector;
            self.summary.path_length += (p - prev).norm();
            prev = p;
            sink.sample(self.t + profile.time_at(s), &q);
        }
        self.t += profile.duration;
        if let Some(sigma) = self.planner.cartesian.as_mut().and_then(|c| c.singularity(&goal)) {
            let msg = format!(
                "the move ends close to a singularity (smallest singular value {sigma:.1e}): \
                 straight moves from here may not be followable"
            );
            self.problem(sink, cmd, ProblemKind::Singular, msg, Extra { fraction: 1.0, ..Extra::default() });
        }
        self.q = goal;
        format!("ok {:.2} s", profile.duration)
    }

    /// Straight line in world coordinates to `goal`.
    fn line_move(&mut self, goal: &Iso, speed: f64, cmd: &Command, sink: &mut dyn Sink) -> String {
        self.summary.motions += 1;
        let chain = self.chain;
        let dof = chain.dof();
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let Some(cart) = self.planner.cartesian.as_mut() else {
            self.buf = buf;
            self.unsupported(cmd, sink);
            return "not moved".into();
        };
        let followed = cart.line(&self.q, goal, &mut buf);
        let samples = buf.len() / dof.max(1);
        let start_t = self.t;
        let mut prev_q = self.q.clone();
        let mut prev_p = chain.fk_tool(&prev_q).translation.vector;
        let mut peak_ramp: f64 = 0.0;
        let mut hit = false;
        let mut stopped_at = None;
        for k in 0..samples {
            let q = &buf[k * dof..(k + 1) * dof];
            let fraction = (k + 1) as f64 / samples as f64;
            let mut seg_t: f64 = 0.0;
            for (i, j) in chain.joints.iter().enumerate() {
                let v = j.max_speed * speed;
                if v > 0.0 {
                    seg_t = seg_t.max((q[i] - prev_q[i]).abs() / v);
                }
                if j.max_accel > 0.0 {
                    peak_ramp = peak_ramp.max(v / j.max_accel);
                }
            }
            if let Some((i, v)) = chain.out_of_limits(q) {
                let j = &chain.joints[i];
                let msg = format!(
                    "J{} (module {}) reaches {:.2} {} mid-line, outside its limits {:.1}..{:.1} {}",
                    i + 1,
                    j.module,
                    j.to_user(v),
                    j.unit(),
                    j.to_user(j.min),
                    j.to_user(j.max),
                    j.unit()
                );
                let ex = Extra {
                    joint: Some(i),
                    modules: vec![j.module],
                    fraction,
                    time: Some(self.t + seg_t),
                    ..Extra::default()
                };
                self.problem(sink, cmd, ProblemKind::JointLimit, msg, ex);
                stopped_at = Some(fraction);
                break;
            }
            if !hit {
                if let Some(col) = self.planner.collision.as_mut() {
                    if let Some(c) = col.sweep(&prev_q, q) {
                        hit = true;
                        let f = (k as f64 + c.fraction) / samples as f64;
                        let msg = format!(
                            "collision of {} ({} {:.1} mm, limit {:.1} mm) on the line",
                            c.describe(),
                            c.check,
                            c.distance,
                            c.limit,
                        );
                        let ex = Extra {
                            modules: c.modules(),
                            fraction: f,
                            time: Some(self.t + seg_t * c.fraction),
                            ..Extra::default()
                        };
                        self.problem(sink, cmd, ProblemKind::Collision, msg, ex);
                    }
                }
            }
            self.t += seg_t;
            let p = chain.fk_tool(q).translation.vector;
            self.summary.path_length += (p - prev_p).norm();
            prev_p = p;
            prev_q.copy_from_slice(q);
            sink.sample(self.t, q);
        }
        if let (Err(fail), None) = (&followed, stopped_at) {
            let ex = Extra {
                joint: fail.joint,
                modules: fail.joint.map(|j| vec![chain.joints[j].module]).unwrap_or_default(),
                fraction: fail.fraction,
                ..Extra::default()
            };
            let msg = match fail.joint {
                Some(j) if fail.kind == ProblemKind::JointLimit => format!(
                    "J{} (module {}) reaches its limit at {:.0}% of the straight line: {}",
                    j + 1,
                    chain.joints[j].module,
                    fail.fraction * 100.0,
                    fail.message
                ),
                _ => {
                    format!("the straight line cannot be followed past {:.0}%: {}", fail.fraction * 100.0, fail.message)
                }
            };
            self.problem(sink, cmd, fail.kind, msg, ex);
        }
        if samples > 0 {
            self.t += peak_ramp;
        }
        self.q = prev_q;
        self.buf = buf;
        let d = self.t - start_t;
        match (stopped_at, &followed) {
            (None, Ok(())) => format!("ok {d:.2} s"),
            _ => format!("stopped after {d:.2} s"),
        }
    }
}

/// Optional details of a problem.
#[derive(Debug, Default)]
struct Extra {
    joint: Option<usize>,
    modules: Vec<usize>,
    fraction: f64,
    time: Option<f64>,
    code: Option<Code>,
    /// Where in the text (byte offset), when not at the command's start.
    at: Option<usize>,
}

fn on_off(on: bool) -> &'static str {
    if on {
        "ON"
    } else {
        "OFF"
    }
}

/// "1/4", "1/2", "3/4" or "1".
pub fn speed_text(f: f64) -> &'static str {
    if f <= 0.25 {
        "1/4"
    } else if f <= 0.5 {
        "1/2"
    } else if f <= 0.75 {
        "3/4"
    } else {
        "1"
    }
}
