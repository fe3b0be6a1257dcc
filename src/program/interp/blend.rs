//! Blended sequences (`BLEND r`, `BREAK`): consecutive motions of one
//! block whose corners are rounded within r mm of each target, timed as
//! one path so the arm does not stop at a blended target.
//!
//! A motion is timed only once the next one is known, so while a blend is
//! open the run's events are held back (a motion's samples, its time, the
//! listing's line) and given out in their order when the sequence ends:
//! at a motion without a blend, at `BREAK`, at any command that needs the
//! arm at rest (I/O, DELAY, WAIT, PAUSE, HERE, TOOL, PAYLOAD, STOP), at
//! a block's start or end, or after [`MAX_CHAIN`] motions.
//!
//! A corner between two Cartesian motions (lines, arcs) is a quadratic
//! Bezier of the tool point from r before the target to r after it, with
//! the target as its control point (inside that triangle, never farther
//! than r from the target), orientation by slerp; a corner with a joint
//! move is the same curve in joint space. A blend that cannot be followed
//! (reach, limits, collision) is a warning and that target an exact stop.

use nalgebra::Vector3;

use crate::codes::{Code, ProblemKind};
use crate::sim::centre::steps;
use crate::sim::profile::Profile;
use crate::sim::timing::Timed;

use super::{Command, Extra, Flow, IoEvent, Machine, Outcome, Problem, Sink};

/// Most motions of one blended sequence: the next starts from an exact
/// stop (the held events stay bounded).
pub(super) const MAX_CHAIN: usize = 100;

/// One planned motion: its joint path (the start first) and how it joins
/// the next.
#[derive(Debug, Clone)]
pub(crate) struct Part {
    nodes: Vec<Vec<f64>>,
    /// A straight line or arc (corners blend in space), else a joint move.
    cartesian: bool,
    speed: f64,
    /// Blend radius at its end, mm (0: exact stop).
    radius: f64,
    /// A joint move's trapezoid, for when it is timed alone.
    profile: Option<Profile>,
    /// It reached its target (no problem stopped it short).
    complete: bool,
}

impl Part {
    pub(super) fn joint(nodes: Vec<Vec<f64>>, profile: Profile, speed: f64, radius: f64) -> Part {
        Part { nodes, cartesian: false, speed, radius, profile: Some(profile), complete: true }
    }

    pub(super) fn path(nodes: Vec<Vec<f64>>, cartesian: bool, speed: f64, radius: f64, complete: bool) -> Part {
        Part { nodes, cartesian, speed, radius, profile: None, complete }
    }
}

/// A command as held (its text owned).
#[derive(Debug, Clone)]
struct Cmd {
    line: usize,
    col: usize,
    text: String,
    depth: usize,
}

impl Cmd {
    fn of(c: &Command) -> Cmd {
        Cmd { line: c.line, col: c.col, text: c.text.to_string(), depth: c.depth }
    }

    fn at(&self, time: f64) -> Command<'_> {
        Command { line: self.line, col: self.col, text: &self.text, depth: self.depth, time }
    }
}

#[derive(Debug, Clone)]
enum Event {
    Before(Cmd),
    Problem(Problem),
    Io(Cmd, IoEvent),
    Resolved(Cmd, Vec<String>),
    Load(f64, Vec<f64>),
    Sample(f64, Vec<f64>),
    /// A command's end; the part it planned, if any.
    Done(Cmd, Outcome, Option<usize>),
}

/// An open blended sequence: the events held back and the motions.
#[derive(Debug, Clone)]
pub(super) struct Held {
    events: Vec<Event>,
    parts: Vec<Part>,
    /// The run's time when it began.
    t0: f64,
}

impl Held {
    pub(super) fn new(t0: f64) -> Held {
        Held { events: Vec::new(), parts: Vec::new(), t0 }
    }

    /// Takes the part the command just run planned (after its `done`).
    pub(super) fn add(&mut self, part: Part) {
        self.parts.push(part);
        let k = self.parts.len() - 1;
        if let Some(Event::Done(_, _, slot)) = self.events.last_mut() {
            *slot = Some(k);
        }
    }

    /// Whether the sequence ends with the last motion (no blend after it,
    /// or full).
    pub(super) fn ends(&self) -> bool {
        self.parts.last().is_some_and(|p| p.radius <= 0.0) || self.parts.len() >= MAX_CHAIN
    }
}

impl Sink for Held {
    fn before(&mut self, cmd: &Command) -> bool {
        self.events.push(Event::Before(Cmd::of(cmd)));
        true
    }
    fn done(&mut self, cmd: &Command, outcome: &Outcome) {
        self.events.push(Event::Done(Cmd::of(cmd), outcome.clone(), None));
    }
    fn problem(&mut self, p: &Problem) {
        self.events.push(Event::Problem(p.clone()));
    }
    fn sample(&mut self, t: f64, q: &[f64]) {
        self.events.push(Event::Sample(t, q.to_vec()));
    }
    fn io(&mut self, cmd: &Command, event: &IoEvent) {
        self.events.push(Event::Io(Cmd::of(cmd), *event));
    }
    fn resolved(&mut self, cmd: &Command, elements: &[String]) {
        self.events.push(Event::Resolved(Cmd::of(cmd), elements.to_vec()));
    }
    fn load(&mut self, t: f64, used: &[f64]) {
        self.events.push(Event::Load(t, used.to_vec()));
    }
    // `flows` is not held: the sequence's own blends are known when it is
    // given out.
}

/// A timed stretch of path from rest to rest: one or more parts.
struct Run {
    nodes: Vec<Vec<f64>>,
    timed: Option<Timed>,
    /// A joint move alone keeps its trapezoid.
    profile: Option<Profile>,
    /// When it starts in the run, s (set as its first part is given out).
    start: f64,
}

impl Run {
    fn times(&self) -> Vec<f64> {
        match (&self.timed, &self.profile) {
            (Some(t), _) => t.times().to_vec(),
            (None, Some(p)) => {
                let n = self.nodes.len().saturating_sub(1).max(1);
                (0..self.nodes.len()).map(|k| p.time_at(k as f64 / n as f64)).collect()
            }
            (None, None) => vec![0.0; self.nodes.len()],
        }
    }
}

/// Whether a statement keeps a blended sequence open (it needs neither
/// the arm at rest nor a block of its own).
pub(super) fn continues(kind: &super::StmtKind) -> bool {
    use super::StmtKind as K;
    super::is_motion(kind)
        || matches!(kind, K::Speed(_) | K::Blend(_) | K::Set { .. } | K::Print(_) | K::Point { .. } | K::Coord { .. })
}

impl<'a> Machine<'a> {
    /// `BLEND r`: the blend radius of the following motions.
    pub(super) fn set_blend(&mut self, e: &'a super::Expr, cmd: &Command, sink: &mut dyn Sink) -> String {
        match self.value(e, &crate::program::numbers::BLEND, cmd, sink) {
            Some(r) => {
                self.blend = r;
                if r >= 0.0005 {
                    format!("blend {} mm", crate::diag::Dec(r))
                } else if r > 0.0 {
                    // Under what three decimals show: not "blend 0 mm",
                    // which reads as off.
                    format!("blend {r:e} mm")
                } else {
                    "blend off (exact stops)".into()
                }
            }
            None => "blend unchanged".into(),
        }
    }

    /// A planned motion: held while a blended sequence is open, else timed
    /// and given out now. The result for the listing.
    pub(super) fn commit(&mut self, part: Part, cmd: &Command, sink: &mut dyn Sink) -> String {
        if self.holding {
            self.part = Some(part);
            return String::new();
        }
        let complete = part.complete;
        let mut run = self.run_of(vec![part]);
        run.start = self.t;
        let last = run.nodes.len() - 1;
        let d = self.give_out(&run, (0, last), true, cmd, sink);
        self.t += d;
        result(d, complete, false)
    }

    /// The run of consecutive `parts`, each one's nodes after the first
    /// (the previous one's last).
    fn run_of(&self, parts: Vec<Part>) -> Run {
        if parts.len() == 1 && parts[0].profile.is_some() {
            let p = parts.into_iter().next().expect("one part");
            return Run { nodes: p.nodes, timed: None, profile: p.profile, start: 0.0 };
        }
        let mut nodes: Vec<Vec<f64>> = Vec::new();
        let mut speeds = Vec::new();
        for p in parts {
            let skip = usize::from(!nodes.is_empty());
            for q in p.nodes.into_iter().skip(skip) {
                if !nodes.is_empty() {
                    speeds.push(p.speed);
                }
                nodes.push(q);
            }
        }
        let timed = self.time_scaled(nodes.clone(), &speeds);
        Run { nodes, timed: Some(timed), profile: None, start: 0.0 }
    }

    /// Gives out nodes `first..=last` of `run` for `cmd`: samples, tool
    /// path length, loads (the hold at the end when the arm `stops`
    /// there). Their duration, s.
    fn give_out(
        &mut self,
        run: &Run,
        (first, last): (usize, usize),
        stops: bool,
        cmd: &Command,
        sink: &mut dyn Sink,
    ) -> f64 {
        let times = run.times();
        let mut prev = self.tool_pose(&run.nodes[first]).translation.vector;
        for (q, t) in run.nodes[first + 1..=last].iter().zip(&times[first + 1..=last]) {
            let p = self.tool_pose(q).translation.vector;
            self.summary.path_length += (p - prev).norm();
            prev = p;
            sink.sample(run.start + t, q);
        }
        let excess = match (&run.timed, &run.profile) {
            (Some(t), _) if last > first => self.loads.path(t, first, last, stops),
            (None, Some(p)) => {
                let (from, goal) = (&run.nodes[0], &run.nodes[run.nodes.len() - 1]);
                self.loads.joint_move(from, goal, p)
            }
            _ => None,
        };
        self.overload(excess, run.start, cmd, sink);
        times[last] - times[first]
    }

    /// Ends the open blended sequence, if any: rounds its corners, times
    /// it and gives out its held events in order.
    pub(super) fn flush(&mut self, sink: &mut dyn Sink) -> Flow {
        let Some(held) = self.held.take() else { return Flow::Next };
        let Held { events, mut parts, t0 } = held;
        let n = parts.len();
        let mut joins = vec![false; n];
        let mut warnings: Vec<Option<String>> = vec![None; n];
        for k in 0..n.saturating_sub(1) {
            if parts[k].radius <= 0.0 || !parts[k].complete {
                continue;
            }
            match self.corner(&parts[k], &parts[k + 1]) {
                Ok(Some(c)) => {
                    parts[k].nodes.truncate(c.cut_a + 1);
                    parts[k].nodes.extend(c.curve);
                    let rest = parts[k + 1].nodes.split_off(c.cut_b);
                    parts[k + 1].nodes = std::iter::once(c.exit).chain(rest).collect();
                    joins[k] = true;
                }
                Ok(None) => {}
                Err(why) => warnings[k] = Some(why),
            }
        }
        // Runs: parts joined by blends, each timed as one path.
        let mut place = vec![(0usize, 0usize, 0usize); n];
        let mut runs: Vec<Run> = Vec::new();
        let mut k = 0;
        while k < n {
            let mut j = k;
            while j + 1 < n && joins[j] {
                j += 1;
            }
            let mut first = 0;
            for (i, p) in parts[k..=j].iter().enumerate() {
                let len = p.nodes.len().saturating_sub(1);
                place[k + i] = (runs.len(), first, first + len);
                first += len;
            }
            runs.push(self.run_of(parts[k..=j].to_vec()));
            k = j + 1;
        }
        let mut t = t0;
        let mut started = vec![false; runs.len()];
        for ev in events {
            match ev {
                Event::Before(c) => {
                    if !sink.before(&c.at(t)) {
                        self.t = t;
                        return Flow::Abort;
                    }
                }
                Event::Problem(mut p) => {
                    p.time = t + (p.time - t0).max(0.0);
                    sink.problem(&p);
                }
                Event::Io(c, e) => sink.io(&c.at(t), &e),
                Event::Resolved(c, e) => sink.resolved(&c.at(t), &e),
                Event::Load(x, used) => sink.load(x, &used),
                Event::Sample(x, q) => sink.sample(x, &q),
                Event::Done(c, o, None) => sink.done(&c.at(t), &o),
                Event::Done(c, mut o, Some(k)) => {
                    let cmd = c.at(t);
                    if let Some(why) = warnings[k].take() {
                        let ex = Extra { code: Some(Code::E0544), fraction: 1.0, ..Extra::default() };
                        self.problem(sink, &cmd, ProblemKind::BlendNotFollowed, why, ex);
                    }
                    let (r, first, last) = place[k];
                    if !started[r] {
                        runs[r].start = t;
                        started[r] = true;
                    }
                    let d = self.give_out(&runs[r], (first, last), !joins[k], &cmd, sink);
                    t += d;
                    o.duration = d;
                    o.result = result(d, parts[k].complete, joins[k]);
                    if joins[k] {
                        sink.flows();
                    }
                    sink.done(&cmd, &o);
                }
            }
        }
        self.t = t;
        Flow::Next
    }

    /// The blend of the corner between `a` and `b` within `a`'s radius:
    /// None when there is nothing to round (a motion whose tool point does
    /// not move); Err(why) when it cannot be followed.
    fn corner(&mut self, a: &Part, b: &Part) -> Result<Option<Corner>, String> {
        let pa: Vec<Vector3<f64>> = a.nodes.iter().map(|q| self.tool_pose(q).translation.vector).collect();
        let pb: Vec<Vector3<f64>> = b.nodes.iter().map(|q| self.tool_pose(q).translation.vector).collect();
        let (Some(&corner), true) = (pa.last(), pb.len() > 1) else { return Ok(None) };
        let length = |p: &[Vector3<f64>]| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>();
        // Never past half of either motion: two blends do not overlap.
        let r = a.radius.min(length(&pa) / 2.0).min(length(&pb) / 2.0);
        if r < 0.01 {
            return Ok(None);
        }
        // The last node of `a` farther than r from the corner, and the
        // first of `b`; the blend starts and ends on the path between.
        let Some(ia) = (0..pa.len()).rev().find(|i| (pa[*i] - corner).norm() > r) else { return Ok(None) };
        let Some(ib) = (0..pb.len()).find(|i| (pb[*i] - corner).norm() > r) else { return Ok(None) };
        if ia + 1 >= a.nodes.len() || ib == 0 {
            return Ok(None);
        }
        let entry = self.at_distance(&a.nodes[ia], &a.nodes[ia + 1], &corner, r);
        let exit = self.at_distance(&b.nodes[ib], &b.nodes[ib - 1], &corner, r);
        let c = &b.nodes[0];
        let mut curve = if a.cartesian && b.cartesian {
            self.cartesian_curve(&entry, &corner, &exit)?
        } else {
            let n = (steps(self.chain, &entry, c) + steps(self.chain, c, &exit)).max(2);
            (1..=n)
                .map(|k| {
                    let u = k as f64 / n as f64;
                    (0..c.len())
                        .map(|i| (1.0 - u).powi(2) * entry[i] + 2.0 * u * (1.0 - u) * c[i] + u * u * exit[i])
                        .collect()
                })
                .collect()
        };
        if let Some(last) = curve.last_mut() {
            last.clone_from(&exit);
        }
        let mut prev = entry.clone();
        for q in std::iter::once(&entry).chain(&curve) {
            if let Some((i, v)) = self.chain.out_of_limits(q) {
                let j = &self.chain.joints[i];
                return Err(format!(
                    "the blend here cannot be followed: J{} would reach {:.2} {}, outside its limits; \
                     the arm stops exactly at this target",
                    i + 1,
                    j.to_user(v),
                    j.unit()
                ));
            }
            if let Some(col) = self.planner.collision.as_mut() {
                if let Some(hit) = col.sweep(&prev, q) {
                    return Err(format!(
                        "the blend here cannot be followed: collision of {} ({} {:.1} mm, limit {:.1} mm); \
                         the arm stops exactly at this target",
                        hit.describe(),
                        hit.check,
                        hit.distance,
                        hit.limit
                    ));
                }
            }
            prev.clone_from(q);
        }
        curve.insert(0, entry);
        Ok(Some(Corner { cut_a: ia, curve, cut_b: ib, exit }))
    }

    /// Joints between `far` (farther than `r` mm from `corner`) and `near`
    /// (within it), linearly, where the tool point is `r` from `corner`.
    fn at_distance(&self, far: &[f64], near: &[f64], corner: &Vector3<f64>, r: f64) -> Vec<f64> {
        let lerp = |s: f64| -> Vec<f64> { far.iter().zip(near).map(|(a, b)| a + (b - a) * s).collect() };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if (self.tool_pose(&lerp(mid)).translation.vector - corner).norm() > r {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lerp(hi)
    }

    /// The Cartesian blend from the tool pose at `entry` to the one at
    /// `exit`, the tool point on the quadratic Bezier with `corner` as its
    /// control point, orientation by slerp: joint samples after `entry`.
    fn cartesian_curve(&mut self, entry: &[f64], corner: &Vector3<f64>, exit: &[f64]) -> Result<Vec<Vec<f64>>, String> {
        let (e, x) = (self.tool_pose(entry), self.tool_pose(exit));
        let (pe, px) = (e.translation.vector, x.translation.vector);
        let n = (((pe - corner).norm() + (px - corner).norm()) / crate::sim::arc::CHORD_MM).ceil().max(2.0) as usize;
        let poses: Vec<_> = (1..=n)
            .map(|k| {
                let u = k as f64 / n as f64;
                let p = pe * (1.0 - u).powi(2) + corner * (2.0 * u * (1.0 - u)) + px * (u * u);
                let turn = crate::kinematics::cartesian::interpolate(&e, &x, u);
                crate::kinematics::Iso::from_parts(nalgebra::Translation3::from(p), turn.rotation)
            })
            .collect();
        let dof = entry.len();
        let mut buf = Vec::new();
        let Some(cart) = self.planner.cartesian.as_mut() else { return Err("no Cartesian solver".into()) };
        cart.path(entry, &poses, &mut buf).map_err(|f| {
            format!("the blend here cannot be followed ({}); the arm stops exactly at this target", f.message)
        })?;
        Ok(buf.chunks(dof.max(1)).map(<[f64]>::to_vec).collect())
    }
}

/// A rounded corner: `a` keeps its nodes up to `cut_a`, then `curve`
/// (from the entry to `exit`); `b` goes on from `exit` with its nodes from
/// `cut_b`.
struct Corner {
    cut_a: usize,
    curve: Vec<Vec<f64>>,
    cut_b: usize,
    exit: Vec<f64>,
}

/// A motion's result in the listing.
fn result(d: f64, complete: bool, blended: bool) -> String {
    match (complete, blended) {
        (true, true) => format!("ok {d:.2} s, blended"),
        (true, false) => format!("ok {d:.2} s"),
        _ => format!("stopped after {d:.2} s"),
    }
}
