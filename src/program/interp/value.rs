//! Values of the dry run: numbers and poses of expressions (the pose
//! algebra of [`algebra`]), the variables SET and HERE assign, and the
//! active tool of TOOL. A joint value used as a pose is its FK pose at
//! the active tool point.
//!
//! [`algebra`]: super::super::algebra

use crate::codes::{Code, ProblemKind};
use crate::kinematics::{Iso, Pose};

use super::super::algebra;
use super::super::ast::*;
use super::super::numbers::{self, EvalError, Quantity};
use super::super::positions::Positions;
use super::{Command, Extra, Machine, Sink};

/// A value of the run.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Num(f64),
    /// A tool pose (mm, of the active tool point where it is a target).
    Pose(Iso),
    /// Joint values (internal units): a pose through FK, and a joint
    /// target that needs no IK.
    Joints(Vec<f64>),
}

/// Why an expression has no value here: reported as a problem.
#[derive(Debug, Clone)]
pub(super) struct Fault {
    kind: ProblemKind,
    code: Option<Code>,
    message: String,
    /// Where (byte offset); None: at the command.
    at: Option<usize>,
    /// A number without a value: the message is completed with what the
    /// value it feeds may be.
    numeric: bool,
}

impl Fault {
    fn eval(err: EvalError) -> Fault {
        Fault {
            kind: ProblemKind::BadValue,
            code: Some(Code::E0525),
            message: err.message().to_string(),
            at: Some(err.span().start as usize),
            numeric: true,
        }
    }

    fn new(kind: ProblemKind, code: Option<Code>, message: String, at: Option<usize>) -> Fault {
        Fault { kind, code, message, at, numeric: false }
    }
}

type Faults = Vec<Fault>;

impl<'a> Machine<'a> {
    /// The value of `e`, or None with every fault of it in `faults`.
    pub(super) fn eval(&mut self, e: &'a Expr, faults: &mut Faults) -> Option<Value> {
        match &e.kind {
            ExprKind::Num(n) => Some(Value::Num(*n)),
            ExprKind::Var(n) => self.lookup(n, faults),
            ExprKind::Neg(a) => {
                let v = self.number(a, faults)?;
                Some(Value::Num(-v))
            }
            ExprKind::Bin(BinOp::Compound, ab) => {
                let a = self.pose(&ab[0], faults)?;
                let b = self.pose(&ab[1], faults)?;
                Some(Value::Pose(algebra::compound(&a, &b)))
            }
            ExprKind::Bin(op, ab) => {
                let x = self.number(&ab[0], faults);
                let y = self.number(&ab[1], faults)?;
                if *op == BinOp::Div && y == 0.0 {
                    faults.push(Fault::eval(EvalError::DivisionByZero(e.span.clone())));
                    return None;
                }
                match numbers::binary(*op, x?, y, &e.span) {
                    Ok(v) => Some(Value::Num(v)),
                    Err(err) => {
                        faults.push(Fault::eval(err));
                        None
                    }
                }
            }
            ExprKind::Joints(values) => {
                let user: Vec<f64> = self.quantities(values, |_| &numbers::JOINT_VALUE, faults)?;
                if user.len() != self.chain.dof() {
                    faults.push(Fault::new(
                        ProblemKind::BadValue,
                        None,
                        format!("J() needs {} values", self.chain.dof()),
                        None,
                    ));
                    return None;
                }
                Some(Value::Joints(self.chain.from_user(&user)))
            }
            ExprKind::World(values) => {
                let v =
                    self.quantities(values, |i| if i < 3 { &numbers::POSITION } else { &numbers::ANGLE }, faults)?;
                let Ok(v) = <[f64; 6]>::try_from(v) else {
                    faults.push(Fault::new(ProblemKind::BadValue, None, "W() needs 6 values".into(), None));
                    return None;
                };
                Some(Value::Pose(algebra::trans(v)))
            }
            ExprKind::Element(element) => self.element(&element.0, &element.1, faults),
            ExprKind::Call { func, args } => self.call_fn(*func, args, e, faults),
        }
    }

    fn call_fn(&mut self, func: Func, args: &'a [Expr], e: &'a Expr, faults: &mut Faults) -> Option<Value> {
        match func {
            Func::Trans => {
                let q = |i| if i < 3 { &numbers::TRANS_POSITION } else { &numbers::TRANS_ANGLE };
                let v = self.quantities(args, q, faults)?;
                Some(Value::Pose(algebra::trans(<[f64; 6]>::try_from(v).ok()?)))
            }
            Func::Inverse => Some(Value::Pose(algebra::inverse(&self.pose(&args[0], faults)?))),
            Func::Shift => {
                let p = self.pose(&args[0], faults)?;
                let d = self.quantities(&args[1..], |_| &numbers::SHIFT_BY, faults)?;
                Some(Value::Pose(algebra::shift(&p, <[f64; 3]>::try_from(d).ok()?)))
            }
            Func::Frame => {
                let o = self.pose(&args[0], faults)?;
                let x = self.pose(&args[1], faults)?;
                let y = self.pose(&args[2], faults)?;
                match algebra::frame(&o, &x, &y) {
                    Ok(f) => Some(Value::Pose(f)),
                    Err(why) => {
                        let (px, py) = (Pose::from_iso(&x), Pose::from_iso(&y));
                        let o = Pose::from_iso(&o);
                        let at = |p: Pose| format!("({:.1}, {:.1}, {:.1})", p.xyz[0], p.xyz[1], p.xyz[2]);
                        let message = format!("{}: origin {}, x {}, xy {}", why.message(), at(o), at(px), at(py));
                        faults.push(Fault::new(ProblemKind::BadFrame, None, message, Some(e.span.start as usize)));
                        None
                    }
                }
            }
            Func::Distance => {
                let a = self.pose(&args[0], faults)?;
                let b = self.pose(&args[1], faults)?;
                Some(Value::Num(algebra::distance(&a, &b)))
            }
            _ => {
                let mut v = Vec::with_capacity(args.len());
                for a in args {
                    v.push(self.number(a, faults)?);
                }
                match numbers::function(func, &v, &e.span) {
                    Ok(r) => Some(Value::Num(r)),
                    Err(err) => {
                        faults.push(Fault::eval(err));
                        None
                    }
                }
            }
        }
    }

    /// Each of `values` as the quantity `q(i)`; None when any has none
    /// (all their faults reported).
    fn quantities(
        &mut self,
        values: &'a [Expr],
        q: impl Fn(usize) -> &'static Quantity,
        faults: &mut Faults,
    ) -> Option<Vec<f64>> {
        let mut out = Vec::with_capacity(values.len());
        let mut ok = true;
        for (i, e) in values.iter().enumerate() {
            match self.quantity(e, q(i), faults) {
                Some(v) => out.push(v),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// `e` as a value of `q` (in its range).
    fn quantity(&mut self, e: &'a Expr, q: &Quantity, faults: &mut Faults) -> Option<f64> {
        let first = faults.len();
        let v = self.number(e, faults);
        for f in &mut faults[first..] {
            if f.numeric {
                f.message = format!("{}: {}", f.message, q.valid());
                f.numeric = false;
            }
        }
        let v = v?;
        match q.fault(v) {
            None => Some(v),
            Some(fault) => {
                let message = format!("{fault}: {}", q.valid());
                faults.push(Fault::new(ProblemKind::BadValue, Some(q.code), message, Some(e.span.start as usize)));
                None
            }
        }
    }

    /// `e` as a number.
    fn number(&mut self, e: &'a Expr, faults: &mut Faults) -> Option<f64> {
        match self.eval(e, faults)? {
            Value::Num(v) => Some(v),
            _ => {
                faults.push(mismatch(e, "a number", "a pose"));
                None
            }
        }
    }

    /// `e` as a pose (joint values through FK, at the active tool point).
    pub(super) fn pose(&mut self, e: &'a Expr, faults: &mut Faults) -> Option<Iso> {
        match self.eval(e, faults)? {
            Value::Pose(p) => Some(p),
            Value::Joints(q) => Some(self.tool_pose(&q)),
            Value::Num(_) => {
                faults.push(mismatch(e, "a pose", "a number"));
                None
            }
        }
    }

    /// The active tool point's pose at joint values `q`.
    pub(super) fn tool_pose(&self, q: &[f64]) -> Iso {
        let mut last = self.last_fk.borrow_mut();
        let (key, fk) = &mut *last;
        let fk = match fk {
            Some(fk) if key.is(q) => *fk,
            _ => {
                key.set(q);
                *fk.insert(self.chain.fk_tool(q))
            }
        };
        fk * self.tool
    }

    /// A name: a FOR variable, a SET / HERE variable, a POINT.
    fn lookup(&mut self, n: &'a Name, faults: &mut Faults) -> Option<Value> {
        if let Some(v) = self.vars.iter().rev().find(|v| v.0 == n.key) {
            return Some(Value::Num(v.1));
        }
        if let Some(v) = self.globals.get(&n.key) {
            return Some(v.clone());
        }
        if let Some((_, value)) = self.syms.points.get(&n.key).copied() {
            return self.eval(value, faults);
        }
        let (kind, message) = if self.syms.vars.contains_key(&n.key) {
            (ProblemKind::Unassigned, format!("`{}` has no value yet: no SET or HERE of it has run", n.text))
        } else {
            (ProblemKind::BadValue, format!("`{}` is not a variable or a point", n.text))
        };
        faults.push(Fault::new(kind, None, message, Some(n.span.start as usize)));
        None
    }

    /// `NAME[i]`: a taught element, through its joint values when taught
    /// on this scheme, else its world pose.
    fn element(&mut self, name: &'a Name, index: &'a Expr, faults: &mut Faults) -> Option<Value> {
        let Some((decl, size)) = self.syms.arrays.get(&name.key).copied() else {
            let message = format!("`{}` is not an array", name.text);
            faults.push(Fault::new(ProblemKind::BadValue, None, message, Some(name.span.start as usize)));
            return None;
        };
        let first = faults.len();
        let i = self.number(index, faults);
        for f in &mut faults[first..] {
            if f.numeric {
                f.message = format!("{}: an index of {} is a whole number in 1..={size}", f.message, decl.text);
                f.numeric = false;
            }
        }
        let i = i?;
        if !(i.fract() == 0.0 && i >= 1.0 && i <= size as f64) {
            let message = format!("index {i} is outside {}[1..{size}]", decl.text);
            faults.push(Fault::new(ProblemKind::IndexOutOfRange, None, message, None));
            return None;
        }
        let i = i as usize;
        self.elements.push(format!("{}[{i}]", decl.text));
        let Some(taught) = self.positions.and_then(|p| p.get(&name.key, i)) else {
            let message = format!("{}[{i}] has not been taught yet", decl.text);
            faults.push(Fault::new(ProblemKind::NotTaught, None, message, None));
            return None;
        };
        if self.same_scheme && taught.joints.len() == self.chain.dof() {
            Some(Value::Joints(self.chain.from_user(&taught.joints)))
        } else {
            let w = taught.world;
            Some(Value::Pose(algebra::trans(w)))
        }
    }

    /// Reports `faults` as problems of `cmd`.
    pub(super) fn report(&mut self, faults: Faults, cmd: &Command, sink: &mut dyn Sink) {
        for f in faults {
            let extra = Extra { code: f.code, at: f.at, ..Extra::default() };
            self.problem(sink, cmd, f.kind, f.message, extra);
        }
    }

    /// The value of `e`, its faults reported.
    pub(super) fn evaluate(&mut self, e: &'a Expr, cmd: &Command, sink: &mut dyn Sink) -> Option<Value> {
        let mut faults = Vec::new();
        let v = self.eval(e, &mut faults);
        self.report(faults, cmd, sink);
        v
    }

    /// The value of `e` if it is one of `q`'s; else a problem at the
    /// expression (out of range: E0524; no value: E0525; ...) and None.
    pub(super) fn value(&mut self, e: &'a Expr, q: &Quantity, cmd: &Command, sink: &mut dyn Sink) -> Option<f64> {
        let mut faults = Vec::new();
        let v = self.quantity(e, q, &mut faults);
        self.report(faults, cmd, sink);
        v
    }

    /// `e` as a pose, its faults reported.
    pub(super) fn pose_of(&mut self, e: &'a Expr, cmd: &Command, sink: &mut dyn Sink) -> Option<Iso> {
        let mut faults = Vec::new();
        let v = self.pose(e, &mut faults);
        self.report(faults, cmd, sink);
        v
    }

    /// The truth of a condition (None: a side has no value, reported).
    pub(super) fn test(&mut self, c: &'a Cond, cmd: &Command, sink: &mut dyn Sink) -> Option<bool> {
        let mut faults = Vec::new();
        let v = self.truth(c, &mut faults);
        self.report(faults, cmd, sink);
        v
    }

    fn truth(&mut self, c: &'a Cond, faults: &mut Faults) -> Option<bool> {
        Some(match c {
            Cond::Cmp(op, a, b) => {
                let x = self.number(a, faults);
                let y = self.number(b, faults)?;
                let x = x?;
                match op {
                    CmpOp::Eq => x == y,
                    CmpOp::Ne => x != y,
                    CmpOp::Lt => x < y,
                    CmpOp::Le => x <= y,
                    CmpOp::Gt => x > y,
                    CmpOp::Ge => x >= y,
                }
            }
            // Both sides are evaluated (no short cut): every fault is found.
            Cond::And(a, b) => {
                let x = self.truth(a, faults);
                let y = self.truth(b, faults)?;
                x? && y
            }
            Cond::Or(a, b) => {
                let x = self.truth(a, faults);
                let y = self.truth(b, faults)?;
                x? || y
            }
            Cond::Not(a) => !self.truth(a, faults)?,
        })
    }

    /// `SET name = expr`.
    pub(super) fn set(&mut self, name: &Name, value: &'a Expr, cmd: &Command, sink: &mut dyn Sink) -> String {
        match self.evaluate(value, cmd, sink) {
            Some(v) => {
                let shown = self.show(&v);
                self.globals.insert(name.key.clone(), v);
                format!("{} = {shown}", name.text)
            }
            None => "not set".into(),
        }
    }

    /// `HERE name`: the active tool point's pose now, where the sink
    /// measures the joints (`run`) at the measured joints, which the run
    /// then continues from.
    pub(super) fn here(&mut self, name: &Name, cmd: &Command, sink: &mut dyn Sink) -> String {
        if let Some(q) = sink.measured(cmd, self.heres, &self.q) {
            if q.len() == self.chain.dof() && q.iter().all(|x| x.is_finite()) {
                self.q = q;
            }
        }
        self.heres += 1;
        let p = self.tool_pose(&self.q);
        self.globals.insert(name.key.clone(), Value::Pose(p));
        format!("{} = {}", name.text, Pose::from_iso(&p))
    }

    /// `TOOL expr` / `TOOL`: the active tool point for what follows.
    pub(super) fn tool(&mut self, t: Option<&'a Expr>, cmd: &Command, sink: &mut dyn Sink) -> String {
        let tool = match t {
            None => Iso::identity(),
            // The transform is taken as it is, from the scheme's tool point
            // (a J() value here would be read as its FK pose).
            Some(e) => match self.pose_of(e, cmd, sink) {
                Some(p) => p,
                None => return "not changed".into(),
            },
        };
        self.tool = tool;
        if let Some(c) = self.planner.cartesian.as_mut() {
            c.set_tool(&tool);
        }
        match t {
            None => "scheme's tool".into(),
            Some(_) => format!("tool {}", Pose::from_iso(&tool)),
        }
    }

    fn show(&self, v: &Value) -> String {
        match v {
            Value::Num(n) => crate::diag::Num(*n).to_string(),
            Value::Pose(p) => Pose::from_iso(p).to_string(),
            Value::Joints(q) => {
                let u: Vec<String> =
                    self.chain.to_user(q).iter().map(|x| crate::kinematics::pose::fmt_num(*x)).collect();
                format!("J({})", u.join(", "))
            }
        }
    }
}

fn mismatch(e: &Expr, want: &str, got: &str) -> Fault {
    Fault::new(
        ProblemKind::BadValue,
        Some(Code::E0532),
        format!("expected {want}, found {got}"),
        Some(e.span.start as usize),
    )
}

/// Collects the problems of an evaluation outside a run.
struct Messages(Vec<String>);

impl Sink for Messages {
    fn done(&mut self, _cmd: &Command, _o: &super::Outcome) {}
    fn problem(&mut self, p: &super::Problem) {
        self.0.push(p.message.clone());
    }
}

/// Where the pose expression `text` (after `preamble`: the COORD and POINT
/// lines it may name, over `positions`) puts the arm, from joints `q`
/// (internal units): its joint values, or the IK solution nearest `q` for
/// a pose. The teach pendant's `goto`.
pub fn goal_joints(
    text: &str,
    preamble: &str,
    chain: &crate::kinematics::Chain,
    positions: &Positions,
    same_scheme: bool,
    q: &[f64],
) -> Result<Vec<f64>, String> {
    let mut program_text = preamble.to_string();
    let offset = program_text.len() + "MOVEJ ".len();
    program_text.push_str(&format!("MOVEJ {}\n", text.trim()));
    let env = super::super::CheckEnv { dof: Some(chain.dof()), positions: Some(positions) };
    let (program, diags) = super::super::compile(&program_text, env);
    if let Some(d) = diags.iter().find(|d| d.severity == crate::diag::Severity::Error) {
        let at = d.span.as_ref().map_or(0, |s| s.start.saturating_sub(offset) + 1);
        let help = d.help.as_ref().map(|h| format!("; {h}")).unwrap_or_default();
        return Err(format!("`{}`: {} (at column {at} of the expression){help}", text.trim(), d.message));
    }
    let Some(Stmt { kind: StmtKind::MoveJ { target, .. }, span }) = program.body.last() else {
        return Err(format!("`{}` is not a pose expression", text.trim()));
    };
    let inputs = super::super::inputs::Inputs::default();
    let planner = crate::sim::plan::Planner {
        cartesian: crate::sim::adapters::KinematicCartesian::new(chain)
            .map(|c| Box::new(c) as Box<dyn crate::sim::plan::Cartesian>),
        collision: None,
    };
    let setup = super::RunSetup {
        chain,
        text: &program_text,
        positions: Some(positions),
        same_scheme,
        planner,
        inputs: &inputs,
        limits: super::Limits::default(),
    };
    let mut m = Machine::new(&program, setup);
    m.q = q.to_vec();
    let cmd = Command {
        line: 1,
        col: 1,
        text: program_text.get(crate::program::token::range(span)).unwrap_or(""),
        depth: 0,
        time: 0.0,
    };
    let mut faults = Messages(Vec::new());
    let goal = match m.evaluate(target, &cmd, &mut faults) {
        Some(Value::Joints(q)) => Some(q),
        Some(Value::Pose(p)) => m.solve(&p, &cmd, &mut faults),
        Some(Value::Num(_)) | None => None,
    };
    match (goal, faults.0.first()) {
        (Some(q), None) => Ok(q),
        (_, Some(why)) => Err(format!("`{}`: {why}", text.trim())),
        (None, None) => Err(format!("`{}` has no value", text.trim())),
    }
}
