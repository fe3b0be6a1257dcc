//! The interpreter: runs a checked program on the kinematic model (no
//! motors). Control flow is executed; every motion becomes a timed,
//! synchronised joint trajectory checked for joint limits, reach, straight
//! line following and collisions. Everything is streamed to a [`Sink`]:
//! nothing grows with the length of the run.

use serde::Serialize;

use crate::codes::{Code, ProblemKind};
use crate::diag::{Severity, Source};
use crate::kinematics::Chain;
use crate::sim::load::Loads;
use crate::sim::plan::Planner;

use super::ast::*;
use super::checks::Symbols;
use super::inputs::Inputs;
use super::limits::Limits;
use super::positions::Positions;

// The statements by kind; this file holds the run, its events and the
// dispatch of each statement.
mod blend;
mod flow;
mod io;
mod motion;
mod value;

pub use value::{goal_joints, Value};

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
    /// Where a motion command left the arm (None for the others).
    pub end: Option<End>,
}

/// Where the arm is after a motion: joint values (deg / mm) and the
/// active tool point's pose.
#[derive(Debug, Clone, PartialEq)]
pub struct End {
    pub joints: Vec<f64>,
    pub pose: crate::kinematics::Pose,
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
    /// The motion whose samples were just given does not stop at its
    /// end: the next one continues it (a blend). Before its `done`.
    fn flows(&mut self) {}
    /// A digital I/O step, in program order between the samples of the
    /// motions around it (`modarm run` executes them on the drives).
    fn io(&mut self, _cmd: &Command, _event: &IoEvent) {}
    /// The COORD elements a command read, resolved (`PICK[i]` -> `PICK[2]`),
    /// before its `done`.
    fn resolved(&mut self, _cmd: &Command, _elements: &[String]) {}
    /// Whether the sink wants [`Sink::load`] (the loads are then kept).
    fn wants_loads(&self) -> bool {
        false
    }
    /// Every joint's load at run time `t` (s) as a fraction of its rated
    /// torque (force); NaN for a joint without a rating.
    fn load(&mut self, _t: f64, _used: &[f64]) {}
    /// `HERE`, the `n`th one the run executes (0-based), with the arm at
    /// `planned` (internal units): the joints measured instead, if the sink
    /// has them (`modarm run` reads the drives). The run continues from
    /// the joints returned.
    fn measured(&mut self, _cmd: &Command, _n: usize, _planned: &[f64]) -> Option<Vec<f64>> {
        None
    }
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
    /// Each joint's peak load over the run, percent of its rated torque
    /// (force); None for a joint the catalogue gives no rating.
    pub peak_load_pct: Vec<Option<f64>>,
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

enum Flow {
    Next,
    Stop,
    Abort,
    /// A limit of the dry run was hit (reported).
    Limit,
}

/// A run in progress.
pub struct Machine<'a> {
    chain: &'a Chain,
    text: &'a str,
    /// The text again, for line:col: the job's own when shared
    /// ([`Machine::sharing`]), else a copy made on first use.
    source: std::cell::OnceCell<Source>,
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
    /// FOR variables in scope, innermost last.
    vars: Vec<(String, f64)>,
    /// SET / HERE variables (global to the program).
    globals: std::collections::HashMap<String, Value>,
    /// The active tool: a transform from the scheme's tool point (TOOL).
    tool: crate::kinematics::Iso,
    depth: usize,
    summary: Summary,
    buf: Vec<f64>,
    /// Whether the current command reported a problem.
    failed: bool,
    /// Joint loads along the motions, the payload carried.
    loads: Loads<'a>,
    /// COORD elements the current command read, resolved (`PICK[2]`).
    elements: Vec<String>,
    /// The blend radius of the following motions, mm (BLEND; 0: exact
    /// stops).
    blend: f64,
    /// The open blended sequence, its events held back.
    held: Option<blend::Held>,
    /// Whether the command running is held (its motion goes to `part`).
    holding: bool,
    part: Option<blend::Part>,
    /// HERE commands executed so far.
    heres: usize,
    /// The last tool FK (of the chain's tool point) and the joint values
    /// it is of: a motion starts where the last one's end pose was taken
    /// ([`Machine::tool_pose`]).
    last_fk: std::cell::RefCell<(crate::kinematics::JointBits, Option<crate::kinematics::Iso>)>,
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
            source: std::cell::OnceCell::new(),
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
            globals: std::collections::HashMap::new(),
            tool: crate::kinematics::Iso::identity(),
            depth: 0,
            summary: Summary::default(),
            buf: Vec::new(),
            failed: false,
            loads: Loads::new(setup.chain),
            elements: Vec::new(),
            blend: 0.0,
            held: None,
            holding: false,
            part: None,
            heres: 0,
            last_fk: Default::default(),
        }
    }

    /// Reads line:col from `source` (whose text is the setup's) rather
    /// than from a copy of the text with its own line index.
    pub fn sharing(self, source: &Source) -> Machine<'a> {
        if &*source.text == self.text {
            let _ = self.source.set(source.clone());
        }
        self
    }

    fn source(&self) -> &Source {
        self.source.get_or_init(|| Source::new(String::new(), self.text))
    }

    /// The run starts at joints `q` (internal units) instead of the home
    /// pose: `modarm run` of a program that reads HERE starts where the
    /// drives are.
    pub fn starting_at(mut self, q: &[f64]) -> Machine<'a> {
        if q.len() == self.chain.dof() {
            self.q = q.to_vec();
        }
        self
    }

    /// Runs `program` from the home pose to its end (or STOP, or abort).
    pub fn run(mut self, program: &'a Program, sink: &mut dyn Sink) -> Summary {
        if sink.wants_loads() {
            self.loads.record();
        }
        sink.sample(0.0, &self.q);
        match self.body(&program.body, sink) {
            Flow::Next => {}
            Flow::Stop => self.summary.stopped = true,
            Flow::Abort => self.summary.aborted = true,
            Flow::Limit => {}
        }
        self.summary.cycle_time = self.t;
        let rated = self.chain.joints.iter().map(|j| j.rated_effort.is_some());
        self.summary.peak_load_pct =
            self.loads.peaks().iter().zip(rated).map(|(p, r)| r.then_some(p * 100.0)).collect();
        self.summary
    }

    /// A block's statements; a blended sequence ends with the block.
    fn body(&mut self, body: &'a [Stmt], sink: &mut dyn Sink) -> Flow {
        for st in body {
            match self.step(st, sink) {
                Flow::Next => {}
                other => {
                    self.flush(sink);
                    return other;
                }
            }
        }
        self.flush(sink)
    }

    /// One statement of a block: held while a blended sequence is open
    /// (or opens with it), the sequence given out where it ends.
    fn step(&mut self, st: &'a Stmt, sink: &mut dyn Sink) -> Flow {
        if self.held.is_some() && !blend::continues(&st.kind) {
            let flow = self.flush(sink);
            if !matches!(flow, Flow::Next) {
                return flow;
            }
        }
        if self.held.is_none() && self.blend > 0.0 && is_motion(&st.kind) {
            self.held = Some(blend::Held::new(self.t));
        }
        let Some(mut held) = self.held.take() else { return self.stmt(st, sink) };
        self.holding = true;
        let flow = self.stmt(st, &mut held);
        self.holding = false;
        if let Some(part) = self.part.take() {
            held.add(part);
        }
        let ends = held.ends();
        self.held = Some(held);
        if ends || !matches!(flow, Flow::Next) {
            let f = self.flush(sink);
            if !matches!(f, Flow::Next) {
                return f;
            }
        }
        flow
    }

    fn command(&self, st: &Stmt) -> Command<'a> {
        let (line, col) = self.source().line_col(st.span.start as usize);
        Command {
            line,
            col,
            text: self.text.get(super::token::range(&st.span)).unwrap_or(""),
            depth: self.depth,
            time: self.t,
        }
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
            Some(offset) => self.source().line_col(offset),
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
        if let Err(flow) = self.enter(&cmd, sink) {
            return flow;
        }
        let start = self.t;
        let result = match &st.kind {
            StmtKind::Point { .. } | StmtKind::Coord { .. } => String::new(),
            StmtKind::MoveJ { target, speed } => self.move_j(target, speed, &cmd, sink),
            StmtKind::MoveL { target, speed } => self.move_l(target, speed, &cmd, sink),
            StmtKind::MoveC { via, target, speed } => self.move_c((via.as_ref(), target.as_ref()), speed, &cmd, sink),
            StmtKind::Blend(e) => self.set_blend(e, &cmd, sink),
            StmtKind::Break => "exact stop".into(),
            StmtKind::Appro { straight, target, distance, speed } => {
                self.appro(*straight, target, distance, speed, &cmd, sink)
            }
            StmtKind::Depart { straight, distance, speed } => self.depart(*straight, distance, speed, &cmd, sink),
            StmtKind::MoveJoint { steps, speed } => self.move_joint(steps, speed, &cmd, sink),
            StmtKind::MoveRel { frame, steps, speed } => self.move_rel(*frame, steps, speed, &cmd, sink),
            StmtKind::Home { speed } => self.home(speed, &cmd, sink),
            StmtKind::Speed(s) => {
                self.speed = s.fraction;
                format!("speed {}", speed_text(s.fraction))
            }
            StmtKind::Delay(e) => self.delay(e, &cmd, sink),
            StmtKind::Payload(e) => self.payload(e, &cmd, sink),
            StmtKind::Out { output, on } => self.out(output, *on, &cmd, sink),
            StmtKind::WaitIn { input, on, timeout } => self.wait_in(input, *on, timeout.as_deref(), &cmd, sink),
            StmtKind::Grip { close } => self.grip(*close, &cmd, sink),
            StmtKind::Print(s) => format!("PRINT {s}"),
            StmtKind::Pause(s) => format!("PAUSE {s} (dry run continues)"),
            StmtKind::Stop => "stop".into(),
            // Blocks report their own line before their body runs.
            StmtKind::If { input, on, then, otherwise } => return self.if_in(input, *on, then, otherwise, &cmd, sink),
            StmtKind::Loop { count, body } => return self.repeat(count, body, &cmd, sink),
            StmtKind::For { var, from, to, body } => return self.for_loop(var, from, to, body, &cmd, sink),
            StmtKind::IfCond { cond, then, otherwise } => return self.if_cond(cond, then, otherwise, &cmd, sink),
            StmtKind::While { cond, body } => return self.while_loop(cond, body, st, &cmd, sink),
            StmtKind::Call(name) => return self.call(name, &cmd, sink),
            StmtKind::Set { name, value } => self.set(name, value, &cmd, sink),
            StmtKind::Here(name) => self.here(name, &cmd, sink),
            StmtKind::Tool(t) => self.tool(t.as_ref(), &cmd, sink),
        };
        let motion = is_motion(&st.kind);
        let mut flow = if matches!(st.kind, StmtKind::Stop) { Flow::Stop } else { Flow::Next };
        if self.t > self.limits.time && self.summary.limit.is_none() {
            let msg = format!(
                "the dry run stops here: its simulated time {:.2} s is over its limit of {} s (--max-time)",
                self.t, self.limits.time
            );
            self.problem(sink, &cmd, ProblemKind::Limit, msg, Extra { code: Some(Code::E0526), ..Extra::default() });
            self.summary.limit = Some(LimitHit { limit: "time", line: cmd.line, col: cmd.col });
            flow = Flow::Limit;
        }
        let end = motion.then(|| self.end());
        if !self.elements.is_empty() {
            sink.resolved(&cmd, &self.elements);
        }
        sink.done(&cmd, &Outcome { result, duration: self.t - start, ok: !self.failed, end });
        flow
    }

    /// Starts executing `cmd`: Err(flow) when the command limit stops the
    /// run before it (reported) or the sink aborts it.
    fn enter(&mut self, cmd: &Command, sink: &mut dyn Sink) -> Result<(), Flow> {
        if self.summary.commands >= self.limits.commands {
            let msg = format!(
                "the dry run stops here: it has executed {} commands, its limit (--max-commands)",
                self.limits.commands
            );
            self.limit(sink, cmd, "commands", msg);
            return Err(Flow::Limit);
        }
        if !sink.before(cmd) {
            return Err(Flow::Abort);
        }
        self.summary.commands += 1;
        self.failed = false;
        self.elements.clear();
        Ok(())
    }

    /// Where the arm is now.
    fn end(&self) -> End {
        End { joints: self.chain.to_user(&self.q), pose: crate::kinematics::Pose::from_iso(&self.tool_pose(&self.q)) }
    }

    /// Reports that limit `which` stops the run at `cmd` (not executed).
    fn limit(&mut self, sink: &mut dyn Sink, cmd: &Command, which: &'static str, message: String) {
        self.failed = true;
        self.problem(sink, cmd, ProblemKind::Limit, message, Extra { code: Some(Code::E0526), ..Extra::default() });
        self.summary.limit = Some(LimitHit { limit: which, line: cmd.line, col: cmd.col });
        sink.done(cmd, &Outcome { result: "not run (limit)".into(), duration: 0.0, ok: false, end: None });
    }

    fn speed_of(&self, s: &Option<Speed>) -> f64 {
        s.as_ref().map_or(self.speed, |s| s.fraction)
    }
}

/// Whether a statement is a motion.
fn is_motion(kind: &StmtKind) -> bool {
    matches!(
        kind,
        StmtKind::MoveJ { .. }
            | StmtKind::MoveL { .. }
            | StmtKind::MoveC { .. }
            | StmtKind::Appro { .. }
            | StmtKind::Depart { .. }
            | StmtKind::MoveJoint { .. }
            | StmtKind::MoveRel { .. }
            | StmtKind::Home { .. }
    )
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
