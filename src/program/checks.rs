//! Static checks, before any motion: names, indices, teaching, subroutines,
//! recursion, arity against the scheme. Every finding is reported, not
//! only the first.

use std::collections::HashMap;

use crate::diag::Diagnostic;

use super::ast::*;
use super::numbers::{self, evaluate, Quantity};
use super::positions::Positions;
use super::suggest::did_you_mean;
use crate::codes::Code;

/// What the checks know about the world outside the program.
#[derive(Debug, Clone, Copy, Default)]
pub struct CheckEnv<'a> {
    /// Actuated joints of the scheme (None: arity not checked).
    pub dof: Option<usize>,
    /// The positions file in force (None: teaching not checked).
    pub positions: Option<&'a Positions>,
}

/// The program's declared names.
#[derive(Debug, Default)]
pub struct Symbols<'p> {
    pub points: HashMap<String, (&'p Name, &'p Target)>,
    pub arrays: HashMap<String, (&'p Name, usize)>,
    pub subs: HashMap<String, &'p Sub>,
    /// The variables SET or HERE assign, with their first assignment and
    /// their type (None while it cannot be told).
    pub vars: HashMap<String, (&'p Name, Option<Ty>)>,
}

impl<'p> Symbols<'p> {
    /// Collects declarations (hoisted: a name is known in the whole file).
    pub fn collect(program: &'p Program, diags: &mut Vec<Diagnostic>) -> Symbols<'p> {
        let mut s = Symbols::default();
        let mut seen: HashMap<String, &Name> = HashMap::new();
        let dup = |name: &'p Name, seen: &mut HashMap<String, &'p Name>, diags: &mut Vec<Diagnostic>| -> bool {
            if let Some(first) = seen.get(&name.key) {
                diags.push(
                    Diagnostic::error(Code::E0514, format!("`{}` is defined twice", name.text))
                        .at(name.span.clone())
                        .label("second definition")
                        .help(format!(
                            "the first `{}` is at byte {}; rename one of them",
                            first.text, first.span.start
                        )),
                );
                return true;
            }
            seen.insert(name.key.clone(), name);
            false
        };
        // The declarations only (main body first, then the SUBs).
        let mut decls = Vec::new();
        let mut take = |st: &'p Stmt| {
            if matches!(st.kind, StmtKind::Point { .. } | StmtKind::Coord { .. }) {
                decls.push(st)
            }
        };
        visit(&program.body, &mut take);
        for sub in &program.subs {
            visit(&sub.body, &mut take);
        }
        for st in decls {
            match &st.kind {
                StmtKind::Point { name, value } if !dup(name, &mut seen, diags) => {
                    s.points.insert(name.key.clone(), (name, value));
                }
                StmtKind::Coord { name, size, .. } if !dup(name, &mut seen, diags) => {
                    s.arrays.insert(name.key.clone(), (name, *size));
                }
                _ => {}
            }
        }
        s.vars = variables(program, &s);
        let mut sub_seen: HashMap<String, &Name> = HashMap::new();
        for sub in &program.subs {
            if !dup(&sub.name, &mut sub_seen, diags) {
                s.subs.insert(sub.name.key.clone(), sub);
            }
        }
        s
    }
}

/// Calls `f` on every statement, nested ones included.
pub fn visit<'p>(body: &'p [Stmt], f: &mut impl FnMut(&'p Stmt)) {
    for st in body {
        f(st);
        match &st.kind {
            StmtKind::For { body, .. } | StmtKind::Loop { body, .. } => visit(body, f),
            StmtKind::If { then, otherwise, .. } | StmtKind::IfCond { then, otherwise, .. } => {
                visit(then, f);
                visit(otherwise, f);
            }
            StmtKind::While { body, .. } => visit(body, f),
            _ => {}
        }
    }
}

/// Whether the program has a HERE (its run then depends on where the arm is).
pub fn reads_here(program: &Program) -> bool {
    !statements(program, |st| matches!(st.kind, StmtKind::Here(_))).is_empty()
}

/// The statements of the program `pick` takes (main body, then the SUBs,
/// nested ones included), in text order. Only those: a list of every
/// statement was a tenth of a long listing's peak memory.
fn statements<'p>(program: &'p Program, pick: impl Fn(&Stmt) -> bool) -> Vec<&'p Stmt> {
    let mut all = Vec::new();
    let mut take = |st: &'p Stmt| {
        if pick(st) {
            all.push(st)
        }
    };
    visit(&program.body, &mut take);
    for sub in &program.subs {
        visit(&sub.body, &mut take);
    }
    all.sort_by_key(|st| st.span.start);
    all
}

/// The SET / HERE variables and their types: each takes the type of its
/// first assignment in the text whose type can be told (a SET of another
/// variable is told once that one is).
fn variables<'p>(program: &'p Program, syms: &Symbols<'p>) -> HashMap<String, (&'p Name, Option<Ty>)> {
    let assigns: Vec<(&Name, Option<&Expr>)> =
        statements(program, |st| matches!(st.kind, StmtKind::Set { .. } | StmtKind::Here(_)))
            .into_iter()
            .filter_map(|st| match &st.kind {
                StmtKind::Set { name, value } => Some((&**name, Some(value))),
                StmtKind::Here(name) => Some((&**name, None)),
                _ => None,
            })
            .collect();
    let mut loops = std::collections::HashSet::new();
    for st in statements(program, |st| matches!(st.kind, StmtKind::For { .. })) {
        if let StmtKind::For { var, .. } = &st.kind {
            loops.insert(var.key.clone());
        }
    }
    let mut vars: HashMap<String, (&Name, Option<Ty>)> = HashMap::new();
    for (name, _) in &assigns {
        vars.entry(name.key.clone()).or_insert((*name, None));
    }
    // Each round tells at least one more type or ends.
    for _ in 0..=assigns.len() {
        let mut changed = false;
        for (name, value) in &assigns {
            if vars[&name.key].1.is_some() {
                continue;
            }
            let ty = match value {
                None => Some(Ty::Pose),
                Some(e) => infer(e, &|n: &Name| {
                    if let Some((_, t)) = vars.get(&n.key) {
                        return *t;
                    }
                    if syms.points.contains_key(&n.key) {
                        return Some(Ty::Pose);
                    }
                    loops.contains(&n.key).then_some(Ty::Num)
                }),
            };
            if ty.is_some() {
                vars.get_mut(&name.key).expect("collected").1 = ty;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    vars
}

/// The type of `e` without reporting anything (None: cannot be told).
pub fn infer(e: &Expr, var: &dyn Fn(&Name) -> Option<Ty>) -> Option<Ty> {
    match &e.kind {
        ExprKind::Num(_) | ExprKind::Neg(_) => Some(Ty::Num),
        ExprKind::Bin(BinOp::Compound, ..) => Some(Ty::Pose),
        ExprKind::Bin(..) => Some(Ty::Num),
        ExprKind::Var(n) => var(n),
        ExprKind::Element(_) | ExprKind::Joints(_) | ExprKind::World(_) => Some(Ty::Pose),
        ExprKind::Call { func, .. } => Some(func.result()),
    }
}

/// Runs every static check; returns the findings (errors and warnings).
pub fn check(program: &Program, env: CheckEnv) -> Vec<Diagnostic> {
    let mut diags = Vec::new();
    let syms = Symbols::collect(program, &mut diags);
    let mut c = Checker { syms: &syms, env, diags: &mut diags, scope: Vec::new(), target: None };
    c.body(&program.body);
    for sub in &program.subs {
        c.body(&sub.body);
    }
    diags.extend(super::assigned::check(program, &syms));
    recursion(program, &syms, &mut diags);
    diags.sort_by_key(|d| d.span.as_ref().map_or(0, |s| s.start));
    diags
}

struct Checker<'a, 'p> {
    syms: &'a Symbols<'p>,
    env: CheckEnv<'a>,
    diags: &'a mut Vec<Diagnostic>,
    /// Loop variables in scope (upper case).
    scope: Vec<String>,
    /// The variable the SET being checked assigns for the first time
    /// (upper case): it has no value yet in its own value, so it is no
    /// "did you mean" there.
    target: Option<String>,
}

impl Checker<'_, '_> {
    fn body(&mut self, body: &[Stmt]) {
        for st in body {
            self.stmt(st);
        }
    }

    fn stmt(&mut self, st: &Stmt) {
        match &st.kind {
            StmtKind::Point { value, .. } => self.pose(value),
            StmtKind::Coord { .. }
            | StmtKind::Grip { .. }
            | StmtKind::Print(_)
            | StmtKind::Pause(_)
            | StmtKind::Stop => {}
            StmtKind::Speed(_) | StmtKind::Home { .. } => {}
            StmtKind::MoveJ { target, .. } | StmtKind::MoveL { target, .. } => self.pose(target),
            StmtKind::MoveC { via, target, .. } => {
                self.pose(via);
                self.pose(target);
            }
            StmtKind::Blend(e) => self.value(e, &numbers::BLEND),
            StmtKind::Break => {}
            StmtKind::Appro { target, distance, .. } => {
                self.pose(target);
                self.value(distance, &numbers::DISTANCE);
            }
            StmtKind::Depart { distance, .. } => self.value(distance, &numbers::DISTANCE),
            StmtKind::MoveJoint { steps, .. } => {
                for s in steps.iter() {
                    if let Some(dof) = self.env.dof {
                        if usize::from(s.joint) > dof {
                            self.diags.push(
                                Diagnostic::error(Code::E0522, format!("the scheme has no joint J{}", s.joint))
                                    .at(s.joint_span())
                                    .label(format!("joints are J1..J{dof}"))
                                    .help(format!("this scheme has {dof} actuated joints")),
                            );
                        }
                    }
                    self.value(&s.delta, &numbers::JOINT_STEP);
                }
            }
            StmtKind::MoveRel { steps, .. } => {
                for s in steps {
                    self.value(&s.delta, if s.axis < 3 { &numbers::SHIFT } else { &numbers::TURN });
                }
            }
            StmtKind::Delay(e) => self.value(e, &numbers::DELAY),
            StmtKind::Payload(e) => self.value(e, &numbers::PAYLOAD),
            StmtKind::Out { output: e, .. } => self.value(e, &numbers::SIGNAL),
            StmtKind::WaitIn { input, timeout, .. } => {
                self.value(input, &numbers::SIGNAL);
                if let Some(t) = timeout {
                    self.value(t, &numbers::TIMEOUT);
                }
            }
            StmtKind::If { input, then, otherwise, .. } => {
                self.value(input, &numbers::SIGNAL);
                self.body(then);
                self.body(otherwise);
            }
            StmtKind::Loop { count, body } => {
                self.value(count, &numbers::LOOP_COUNT);
                self.body(body);
            }
            StmtKind::For { var, from, to, body } => {
                self.free_name(var, false);
                self.value(from, &numbers::FOR_BOUND);
                self.value(to, &numbers::FOR_BOUND);
                self.scope.push(var.key.clone());
                self.body(body);
                self.scope.pop();
            }
            StmtKind::IfCond { cond, then, otherwise } => {
                self.cond(cond);
                self.body(then);
                self.body(otherwise);
            }
            StmtKind::While { cond, body } => {
                self.cond(cond);
                self.body(body);
            }
            StmtKind::Set { name, value } => {
                self.assignable(name);
                let first = self.syms.vars.get(&name.key).is_some_and(|v| v.0.span == name.span);
                self.target = first.then(|| name.key.clone());
                let got = self.expr(value);
                self.target = None;
                if got == Some(Ty::Num) {
                    self.no_value(value, "a SET value is a finite number or a pose");
                }
                self.same_type(name, got, value);
            }
            StmtKind::Here(name) => {
                self.assignable(name);
                self.same_type(
                    name,
                    Some(Ty::Pose),
                    &Expr { kind: ExprKind::Var(name.clone()), span: name.span.clone() },
                );
            }
            StmtKind::Tool(t) => {
                if let Some(t) = t {
                    self.pose(t);
                }
            }
            StmtKind::Call(name) => {
                if !self.syms.subs.contains_key(&name.key) {
                    let mut d = Diagnostic::error(Code::E0510, format!("no SUB named `{}`", name.text))
                        .at(name.span.clone())
                        .label("unknown subroutine");
                    let subs: Vec<&str> = self.syms.subs.values().map(|s| s.name.text.as_str()).collect();
                    d = match did_you_mean(&name.text, subs.iter().copied()) {
                        Some(s) => d.help(format!("did you mean `{s}`?")),
                        None if subs.is_empty() => d.help("define it with `SUB name` ... `END`"),
                        None => d.help(format!("subroutines defined: {}", subs.join(", "))),
                    };
                    self.diags.push(d);
                }
            }
        }
    }

    /// Checks `e` as a number, and when it is constant its value against
    /// the range of `q`; a division by zero or an overflow is an error
    /// even when the rest of the expression is not constant.
    fn value(&mut self, e: &Expr, q: &Quantity) {
        self.expect(e, Ty::Num);
        match evaluate(e, &|_| None) {
            Err(err) => self.diags.push(
                Diagnostic::error(Code::E0525, err.message())
                    .at(err.span().clone())
                    .label("has no value")
                    .help(q.valid()),
            ),
            Ok(Some(v)) => {
                if let Some(fault) = q.fault(v) {
                    self.diags.push(
                        Diagnostic::error(q.code, fault).at(e.span.clone()).label("not valid here").help(q.valid()),
                    );
                }
            }
            Ok(None) => {}
        }
    }

    /// A constant number without a value (division by zero, SQRT of a
    /// negative, too large) is an error wherever it is.
    fn no_value(&mut self, e: &Expr, help: &str) {
        if let Err(err) = evaluate(e, &|_| None) {
            self.diags.push(
                Diagnostic::error(Code::E0525, err.message())
                    .at(err.span().clone())
                    .label("has no value")
                    .help(help.to_string()),
            );
        }
    }

    /// Checks an index expression's names and arithmetic (its range is
    /// the array's, checked by the caller).
    fn index(&mut self, e: &Expr) {
        self.expect(e, Ty::Num);
        self.no_value(e, "an array index is a whole number from 1 to the array's size");
    }

    /// Checks a condition: numbers on both sides of every comparison.
    fn cond(&mut self, c: &Cond) {
        match c {
            Cond::Cmp(_, a, b) => {
                for e in [a, b] {
                    self.expect(e, Ty::Num);
                    self.no_value(e, "a condition compares finite numbers");
                }
            }
            Cond::And(a, b) | Cond::Or(a, b) => {
                self.cond(a);
                self.cond(b);
            }
            Cond::Not(a) => self.cond(a),
        }
    }

    /// Checks a pose expression (a motion target, a TOOL, an operand).
    fn pose(&mut self, e: &Expr) {
        self.expect(e, Ty::Pose);
    }

    /// Checks `e` and that it is a `want`.
    fn expect(&mut self, e: &Expr, want: Ty) {
        let got = match &e.kind {
            ExprKind::Var(n) => self.name(n, Some(want)),
            _ => self.expr(e),
        };
        if let Some(got) = got.filter(|g| *g != want) {
            let help = match want {
                Ty::Num => "poses do not take part in arithmetic; DISTANCE(a, b) gives the mm between two poses",
                Ty::Pose => "a pose is a point, an array element `NAME[i]`, J(...), W(...), TRANS(...), a pose variable or pose algebra over them",
            };
            self.diags.push(
                Diagnostic::error(Code::E0532, format!("expected {}, found {}", want.describe(), got.describe()))
                    .at(e.span.clone())
                    .label(format!("{} here", got.describe()))
                    .help(help),
            );
        }
    }

    /// Checks `e` (names, types, arities); returns its type (None when it
    /// cannot be told, an error having been reported).
    fn expr(&mut self, e: &Expr) -> Option<Ty> {
        match &e.kind {
            ExprKind::Num(_) => Some(Ty::Num),
            ExprKind::Var(n) => self.name(n, None),
            ExprKind::Neg(a) => {
                self.expect(a, Ty::Num);
                Some(Ty::Num)
            }
            ExprKind::Bin(BinOp::Compound, ab) => {
                let [a, b] = &**ab;
                self.expect(a, Ty::Pose);
                self.expect(b, Ty::Pose);
                Some(Ty::Pose)
            }
            ExprKind::Bin(_, ab) => {
                let [a, b] = &**ab;
                self.expect(a, Ty::Num);
                self.expect(b, Ty::Num);
                Some(Ty::Num)
            }
            ExprKind::Call { func, args } => {
                for (i, (a, ty)) in args.iter().zip(func.params()).enumerate() {
                    match func {
                        Func::Trans => {
                            self.value(a, if i < 3 { &numbers::TRANS_POSITION } else { &numbers::TRANS_ANGLE })
                        }
                        Func::Shift if i > 0 => self.value(a, &numbers::SHIFT_BY),
                        _ => self.expect(a, *ty),
                    }
                }
                Some(func.result())
            }
            ExprKind::Joints(_) | ExprKind::World(_) | ExprKind::Element(_) => {
                self.target(e);
                Some(Ty::Pose)
            }
        }
    }

    /// The type of a name in an expression: a FOR variable in scope, a
    /// SET / HERE variable, a POINT; else an error (E0507 where a pose is
    /// wanted, E0518 where a number is).
    fn name(&mut self, n: &Name, want: Option<Ty>) -> Option<Ty> {
        if self.scope.contains(&n.key) {
            return Some(Ty::Num);
        }
        if let Some((_, ty)) = self.syms.vars.get(&n.key) {
            return *ty;
        }
        if self.syms.points.contains_key(&n.key) {
            return Some(Ty::Pose);
        }
        if let Some((_, size)) = self.syms.arrays.get(&n.key) {
            self.diags.push(
                Diagnostic::error(Code::E0515, format!("`{}` is an array of {size} positions", n.text))
                    .at(n.span.clone())
                    .label("missing index")
                    .help(format!("pick one element, e.g. `{}[1]` (arrays count from 1)", n.text)),
            );
            return Some(Ty::Pose);
        }
        if want == Some(Ty::Pose) {
            self.undefined(n);
            return None;
        }
        let mut d = Diagnostic::error(Code::E0518, format!("no variable `{}` here", n.text))
            .at(n.span.clone())
            .label("not a FOR variable in scope nor a SET / HERE variable");
        let known: Vec<String> = self
            .scope
            .iter()
            .cloned()
            .chain(self.syms.vars.values().map(|v| v.0.text.to_ascii_uppercase()))
            .filter(|k| self.target.as_ref() != Some(k))
            .collect();
        d = match did_you_mean(&n.text, known.iter().map(String::as_str)) {
            Some(v) => d.help(format!("did you mean `{}`?", v.to_ascii_lowercase())),
            None => d.help(
                "values are numbers, FOR loop variables or variables given a value with SET, e.g. `FOR i = 1 TO 4`",
            ),
        };
        self.diags.push(d);
        None
    }

    /// `name` is not a POINT or COORD (E0507, with "did you mean").
    fn undefined(&mut self, name: &Name) {
        let mut d = Diagnostic::error(Code::E0507, format!("`{}` is not defined", name.text))
            .at(name.span.clone())
            .label("no POINT or COORD of this name");
        let names: Vec<&str> = self
            .syms
            .points
            .values()
            .map(|p| p.0.text.as_str())
            .chain(self.syms.arrays.values().map(|a| a.0.text.as_str()))
            .chain(self.syms.vars.values().filter(|v| v.1 == Some(Ty::Pose)).map(|v| v.0.text.as_str()))
            .collect();
        d = match did_you_mean(&name.text, names.iter().copied()) {
            Some(n) => d.help(format!("did you mean `{n}`?")),
            None => d.help(
                "declare it with `POINT name = J(...)` or `COORD name[n]`, or give it a value with `SET name = ...`",
            ),
        };
        self.diags.push(d);
    }

    /// A SET or HERE variable may not be named like a word of the
    /// language, nor any variable like a joint (a FOR variable may: `FOR j`
    /// reads as a count, never as `J(...)`); false (and E0535) when it is.
    fn free_name(&mut self, name: &Name, words: bool) -> bool {
        let (what, label) = if words && super::parser::is_reserved(&name.text) {
            ("a word of the language", "reserved word")
        } else if super::parser::is_joint_name(&name.text) {
            ("a joint's name", "names a joint")
        } else {
            return true;
        };
        self.diags.push(
            Diagnostic::error(Code::E0535, format!("`{}` is {what}, not a variable to assign", name.text))
                .at(name.span.clone())
                .label(label)
                .help(format!("give the variable a name of its own, e.g. `{}_value`", name.text.to_ascii_lowercase())),
        );
        false
    }

    /// SET / HERE may not assign a POINT, a COORD or a FOR variable in scope.
    fn assignable(&mut self, name: &Name) {
        if !self.free_name(name, true) {
            return;
        }
        let what = if self.scope.contains(&name.key) {
            "a FOR variable in scope"
        } else if self.syms.points.contains_key(&name.key) {
            "a POINT"
        } else if self.syms.arrays.contains_key(&name.key) {
            "a COORD array"
        } else {
            return;
        };
        self.diags.push(
            Diagnostic::error(Code::E0535, format!("`{}` is {what}, not a variable to assign", name.text))
                .at(name.span.clone())
                .label("cannot be assigned")
                .help("give the variable a name of its own"),
        );
    }

    /// A variable keeps the type of its first assignment (E0533).
    fn same_type(&mut self, name: &Name, got: Option<Ty>, value: &Expr) {
        let Some((_, Some(ty))) = self.syms.vars.get(&name.key).copied() else { return };
        let Some(got) = got.filter(|g| *g != ty) else { return };
        self.diags.push(
            Diagnostic::error(
                Code::E0533,
                format!(
                    "`{}` holds {} (from its first assignment), this gives it {}",
                    name.text,
                    ty.describe(),
                    got.describe()
                ),
            )
            .at(value.span.clone())
            .label(format!("{} here", got.describe()))
            .help("a variable holds numbers or poses, not both: use another name"),
        );
    }

    /// Checks a literal or an array element.
    fn target(&mut self, t: &Expr) {
        match &t.kind {
            ExprKind::Joints(values) => {
                let span = &t.span;
                values.iter().for_each(|e| self.value(e, &numbers::JOINT_VALUE));
                if let Some(dof) = self.env.dof {
                    if values.len() != dof {
                        self.diags.push(
                            Diagnostic::error(
                                Code::E0513,
                                format!("J() has {} values, the scheme has {dof} joints", values.len()),
                            )
                            .at(span.clone())
                            .label(format!("expected {dof} values"))
                            .help(format!(
                                "give one value per joint J1..J{dof} (deg for rotation modules, mm for linear)"
                            )),
                        );
                    }
                }
            }
            ExprKind::World(values) => {
                let span = &t.span;
                for (i, e) in values.iter().enumerate() {
                    self.value(e, if i < 3 { &numbers::POSITION } else { &numbers::ANGLE });
                }
                if values.len() != 6 {
                    self.diags.push(
                        Diagnostic::error(Code::E0513, format!("W() has {} values, a pose has 6", values.len()))
                            .at(span.clone())
                            .label("expected 6 values")
                            .help("write `W(x, y, z, rx, ry, rz)` in mm and deg"),
                    );
                }
            }
            ExprKind::Element(element) => {
                let (name, index) = &**element;
                let span = &t.span;
                self.index(index);
                if self.syms.points.contains_key(&name.key) {
                    self.diags.push(
                        Diagnostic::error(Code::E0515, format!("`{}` is a POINT, not an array", name.text))
                            .at(span.clone())
                            .label("indexed point")
                            .help(format!("write `{}` without `[..]`", name.text)),
                    );
                    return;
                }
                if self.scope.contains(&name.key) || self.syms.vars.contains_key(&name.key) {
                    self.diags.push(
                        Diagnostic::error(Code::E0515, format!("`{}` is a variable, not an array", name.text))
                            .at(span.clone())
                            .label("indexed variable")
                            .help(format!("write `{}` without `[..]`", name.text)),
                    );
                    return;
                }
                let Some((_, size)) = self.syms.arrays.get(&name.key).copied() else {
                    self.undefined(name);
                    return;
                };
                let Some(v) = const_eval(index) else { return };
                if v.fract() != 0.0 || v < 1.0 || v > size as f64 {
                    self.diags.push(
                        Diagnostic::error(Code::E0508, format!("index {v} is outside `{}[1..{size}]`", name.text))
                            .at(index.span.clone())
                            .label("out of range")
                            .help(format!("`COORD {}[{size}]` has elements 1 to {size}", name.text)),
                    );
                    return;
                }
                if let Some(pos) = self.env.positions {
                    if pos.get(&name.key, v as usize).is_none() {
                        self.diags.push(
                            Diagnostic::error(Code::E0509, format!("`{}[{v}]` has not been taught yet", name.text))
                                .at(span.clone())
                                .label("no taught position")
                                .help(
                                    "teach it with the pendant (HOLD), or check that the right positions file is used",
                                ),
                        );
                    }
                }
            }
            _ => {}
        }
    }
}

/// Value of an expression without variables (None: not constant, or no
/// value at all, which [`check`] reports).
pub fn const_eval(e: &Expr) -> Option<f64> {
    evaluate(e, &|_| None).ok().flatten()
}

/// Reports every CALL that closes a cycle of subroutine calls.
fn recursion(program: &Program, syms: &Symbols, diags: &mut Vec<Diagnostic>) {
    fn calls_of(body: &[Stmt]) -> Vec<&Name> {
        let mut v: Vec<&Name> = Vec::new();
        visit(body, &mut |st| {
            if let StmtKind::Call(n) = &st.kind {
                v.push(n);
            }
        });
        v
    }
    let graph: HashMap<&str, Vec<&Name>> = syms.subs.iter().map(|(k, s)| (k.as_str(), calls_of(&s.body))).collect();
    // One iterative DFS over all SUBs (each explored once, so a long call
    // chain stays linear); a call back to a SUB on the current path is
    // recursion.
    let mut reported = std::collections::HashSet::new();
    let mut done = std::collections::HashSet::new();
    for sub in &program.subs {
        let root = sub.name.key.as_str();
        if !graph.contains_key(root) || done.contains(root) {
            continue;
        }
        let mut path: Vec<&str> = vec![root];
        let mut on_path: HashMap<&str, usize> = HashMap::from([(root, 0)]);
        let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
        let mut nodes: Vec<&str> = vec![root];
        while let Some((node, next)) = stack.last_mut() {
            let name = nodes[*node];
            let edges = &graph[name];
            if *next >= edges.len() {
                done.insert(name);
                stack.pop();
                path.pop();
                on_path.remove(name);
                continue;
            }
            let callee = edges[*next];
            *next += 1;
            let key = callee.key.as_str();
            if !graph.contains_key(key) || done.contains(key) {
                continue;
            }
            if let Some(&at) = on_path.get(key) {
                let mut members: Vec<&str> = path[at..].to_vec();
                members.sort_unstable();
                if reported.insert(members) {
                    let text = |k: &str| syms.subs.get(k).map_or(k.to_string(), |s| s.name.text.clone());
                    let cycle: Vec<String> = path[at..].iter().chain(std::iter::once(&key)).map(|s| text(s)).collect();
                    diags.push(
                        Diagnostic::error(Code::E0511, format!("recursive call: {}", cycle.join(" -> ")))
                            .at(callee.span.clone())
                            .label("calls a SUB that is still running")
                            .help("subroutines cannot call themselves, directly or through others; use LOOP or FOR to repeat"),
                    );
                }
                continue;
            }
            nodes.push(key);
            on_path.insert(key, path.len());
            path.push(key);
            stack.push((nodes.len() - 1, 0));
        }
    }
}
