//! The teach pendant's core, independent of any front end: the arm's
//! state (joint values, mode, speed, the selected COORD array), the jog
//! actions with their safety checks (joint limits, swept collisions), and
//! HOLD into the positions file, written atomically after every HOLD.
//!
//! The arm is either the kinematic model alone (a dry pendant) or drives
//! on the bus behind [`Drives`]: a jog is planned on the model first
//! (limits, collisions), then the drives are moved to the planned
//! set-points and the actual positions read back become the state.

use std::path::{Path, PathBuf};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::catalog::{Catalog, JointKind};
use crate::cell::Cell;
use crate::collision::{Check, Checker, Geometry};
use crate::diag::Num;
use crate::kinematics::ik::{rotation_log, Axes};
use crate::kinematics::pose::fmt_num;
use crate::kinematics::step::{StepOptions, Twist};
use crate::kinematics::{Chain, Iso, Pose};
use crate::program::Positions;
use crate::scheme::Scheme;

/// Jog coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// One joint at a time.
    Joint,
    /// Translations and rotations along the world axes (rotations about
    /// the tool point).
    World,
    /// Along the axes fixed to the last link.
    Tool,
}

impl Mode {
    pub fn parse(text: &str) -> Option<Mode> {
        match text.to_ascii_lowercase().as_str() {
            "joint" | "j" => Some(Mode::Joint),
            "world" | "w" => Some(Mode::World),
            "tool" | "t" => Some(Mode::Tool),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::Joint => "JOINT",
            Mode::World => "WORLD",
            Mode::Tool => "TOOL",
        }
    }

    /// The next mode (JOINT -> WORLD -> TOOL -> JOINT).
    pub fn next(self) -> Mode {
        match self {
            Mode::Joint => Mode::World,
            Mode::World => Mode::Tool,
            Mode::Tool => Mode::Joint,
        }
    }
}

/// Speed: 1/4, 1/2, 3/4 or 1 of maximum, held as quarters 1..=4.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Speed(u8);

impl Speed {
    pub const FULL: Speed = Speed(4);
    pub const VALID: &'static str = "1/4, 1/2, 3/4 or 1";

    pub fn parse(text: &str) -> Option<Speed> {
        match text.trim() {
            "1/4" | "0.25" | ".25" | "25%" => Some(Speed(1)),
            "1/2" | "2/4" | "0.5" | ".5" | "50%" => Some(Speed(2)),
            "3/4" | "0.75" | ".75" | "75%" => Some(Speed(3)),
            "1" | "1/1" | "4/4" | "1.0" | "100%" | "full" => Some(Speed(4)),
            _ => None,
        }
    }

    pub fn fraction(self) -> f64 {
        f64::from(self.0) / 4.0
    }

    pub fn name(self) -> &'static str {
        ["1/4", "1/2", "3/4", "1"][usize::from(self.0.clamp(1, 4)) - 1]
    }

    /// The next speed, 1 wrapping to 1/4.
    pub fn next(self) -> Speed {
        Speed(self.0 % 4 + 1)
    }
}

/// What a jog moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JogAxis {
    /// Joint k (0-based).
    Joint(usize),
    /// Translation along x, y, z (0..3) of the mode's axes, mm.
    Move(usize),
    /// Rotation about x, y, z (0..3) of the mode's axes, deg.
    Turn(usize),
}

impl JogAxis {
    pub const CARTESIAN: &'static str = "x, y, z, rx, ry, rz";

    /// `j3`, `x`, `rz`, ...
    pub fn parse(text: &str) -> Option<JogAxis> {
        let t = text.to_ascii_lowercase();
        let cart = ["x", "y", "z"];
        if let Some(i) = cart.iter().position(|c| *c == t) {
            return Some(JogAxis::Move(i));
        }
        if let Some(i) = ["rx", "ry", "rz"].iter().position(|c| *c == t) {
            return Some(JogAxis::Turn(i));
        }
        let k: usize = t.strip_prefix('j')?.parse().ok()?;
        k.checked_sub(1).map(JogAxis::Joint)
    }

    pub fn name(self) -> String {
        match self {
            JogAxis::Joint(k) => format!("J{}", k + 1),
            JogAxis::Move(i) => ["X", "Y", "Z"][i].into(),
            JogAxis::Turn(i) => ["RX", "RY", "RZ"][i].into(),
        }
    }
}

/// A refused or failed action: what is wrong and what would be valid.
#[derive(Debug, Clone, PartialEq)]
pub struct TeachError(pub String);

impl std::fmt::Display for TeachError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn err<T>(m: impl Into<String>) -> Result<T, TeachError> {
    Err(TeachError(m.into()))
}

/// How a jog ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JogOutcome {
    /// `J3`, `X`, `RZ`.
    pub axis: String,
    /// Requested amount, deg / mm.
    pub requested: f64,
    /// Amount done, deg / mm (less when stopped early, 0 when refused).
    pub done: f64,
    /// Why it stopped short, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    /// Time the motion takes at the current speed (catalogue max speeds x
    /// the fraction), s.
    pub time_s: f64,
}

impl JogOutcome {
    pub fn refused(&self) -> bool {
        self.stopped.is_some() && self.done == 0.0
    }

    pub fn text(&self) -> String {
        if self.axis.contains('[') {
            // A go-to: `done` is the fraction of the way.
            let base = format!("go to {}", self.axis);
            return match &self.stopped {
                None => format!("{base}: done in {} s", fmt_num(self.time_s)),
                Some(why) if self.done == 0.0 => format!("{base}: REFUSED: {why}"),
                Some(why) => format!("{base}: STOPPED {}% of the way: {why}", (self.done * 100.0).round()),
            };
        }
        let unit = if self.axis.starts_with('R') {
            " deg"
        } else if self.axis.starts_with('J') {
            ""
        } else {
            " mm"
        };
        let base = format!("jog {} {}{unit}", self.axis, signed(self.requested));
        match &self.stopped {
            None => format!("{base}: done in {} s", fmt_num(self.time_s)),
            Some(why) if self.done == 0.0 => format!("{base}: REFUSED: {why}"),
            Some(why) => format!("{base}: STOPPED after {}: {why}", signed(self.done)),
        }
    }
}

fn signed(x: f64) -> String {
    if x > 0.0 {
        format!("+{}", fmt_num(x))
    } else {
        fmt_num(x)
    }
}

/// Drives on the bus: the pendant moves them along planned set-points and
/// takes their actual positions as the arm's state.
pub trait Drives {
    /// Actual joint values, internal units.
    fn read(&mut self) -> Result<Vec<f64>, String>;
    /// Moves through `path` (internal units) at `speed` (fraction of max),
    /// watched (collisions, deviation, stall, interrupt: emergency stop).
    /// Ok: the actual joint values at the end; Err: why it stopped, and
    /// the last actual joint values when known.
    fn move_path(&mut self, path: &[Vec<f64>], speed: f64) -> Result<Vec<f64>, (String, Option<Vec<f64>>)>;
    /// One line naming the bus (e.g. the port).
    fn describe(&self) -> String;
}

/// A program's COORD array.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Declared {
    pub name: String,
    pub size: usize,
}

/// A warning about the current pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// `limit`, `singularity`, `collision`.
    pub kind: &'static str,
    pub message: String,
}

/// Everything a front end shows.
#[derive(Debug, Clone, Serialize)]
pub struct State {
    pub scheme: String,
    pub mode: Mode,
    pub speed: String,
    /// deg / mm.
    pub joints: Vec<f64>,
    pub units: Vec<&'static str>,
    /// x, y, z (mm), rx, ry, rz (deg).
    pub pose: [f64; 6],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coord: Option<String>,
    /// Elements of the selected array: filled or not.
    pub entries: Vec<bool>,
    /// Next element HOLD fills (1-based).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub next: Option<usize>,
    /// Arrays the program declares.
    pub arrays: Vec<Declared>,
    /// Smallest distance of any checked shape pair, obstacle or the floor, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearest_mm: Option<f64>,
    pub sigma_min: f64,
    pub warnings: Vec<Warning>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub positions_file: Option<String>,
    pub on_bus: bool,
}

/// Thresholds of the warnings.
#[derive(Debug, Clone, Copy)]
pub struct WarnAt {
    /// deg (revolute) / mm (prismatic) from a limit.
    pub limit: f64,
    /// Smallest singular value of the weighted Jacobian.
    pub sigma: f64,
    /// mm of clearance left.
    pub distance: f64,
}

impl Default for WarnAt {
    fn default() -> Self {
        WarnAt { limit: 5.0, sigma: 0.05, distance: 20.0 }
    }
}

/// Largest Cartesian increment of one differential step, mm / deg.
const STEP_MM: f64 = 1.0;
const STEP_DEG: f64 = 0.5;
/// Tolerance of following the requested straight line, mm / rad.
const FOLLOW_MM: f64 = 0.2;
const FOLLOW_RAD: f64 = 0.2 * std::f64::consts::PI / 180.0;
/// Most elements an array may have here.
pub const MAX_ELEMENTS: usize = 10_000;
/// Largest jog of one command, mm (translations, prismatic joints) / deg
/// (rotations, revolute joints): a full turn, a metre.
pub const MAX_JOG_MM: f64 = 1000.0;
pub const MAX_JOG_DEG: f64 = 360.0;
/// Point motion between checked poses of the swept check, mm.
const SWEEP_RESOLUTION: f64 = 1.0;

/// The pendant. See the module notes.
pub struct Pendant {
    pub catalog: Catalog,
    pub scheme: Scheme,
    pub chain: Chain,
    model: Checker,
    /// Joint values, internal units (rad / mm).
    q: Vec<f64>,
    pub mode: Mode,
    pub speed: Speed,
    coord: Option<String>,
    declared: Vec<Declared>,
    positions: Positions,
    path: Option<PathBuf>,
    drives: Option<Box<dyn Drives>>,
    pub warn_at: WarnAt,
    /// Rank of the Jacobian away from singularities.
    rank: usize,
}

impl Pendant {
    /// A pendant on the model at the scheme's home pose. `positions` is
    /// the file HOLD writes (loaded when it exists); `declared` the
    /// program's COORD arrays (empty: any array may be named).
    pub fn new(
        catalog: Catalog,
        scheme: Scheme,
        chain: Chain,
        declared: Vec<Declared>,
        path: Option<PathBuf>,
    ) -> Result<Pendant, TeachError> {
        let geometry = std::sync::Arc::new(Geometry::new(&catalog, &scheme, &chain));
        Pendant::from_cell(Cell { catalog, scheme, chain, geometry }, declared, path)
    }

    /// As [`Pendant::new`], checking collisions on the cell's geometry.
    pub fn from_cell(cell: Cell, declared: Vec<Declared>, path: Option<PathBuf>) -> Result<Pendant, TeachError> {
        let Cell { catalog, scheme, chain, geometry } = cell;
        if let Some(p) = &path {
            // What a killed session left beside the file (its own temporary
            // file, the positions themselves are whole in either case).
            crate::fsutil::remove_stale_temps(p);
            // Refused now, not at the first HOLD of a long session.
            if std::fs::metadata(p).is_ok_and(|m| m.permissions().readonly()) {
                return err(format!(
                    "positions file {} is read-only: HOLD could not save what is taught; make it writable or name another with --positions",
                    p.display()
                ));
            }
        }
        let positions = match &path {
            Some(p) if p.exists() => {
                let len = std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
                if len > 64 << 20 {
                    return err(format!(
                        "{} is {} MB: not a positions file this pendant reads",
                        p.display(),
                        len >> 20
                    ));
                }
                Positions::load(p).map_err(TeachError)?
            }
            _ => Positions::for_scheme(&scheme),
        };
        let model = Checker::new(geometry);
        let q = chain.home();
        let mut positions = positions;
        if let Some(d) = declared.iter().find(|d| d.size > MAX_ELEMENTS) {
            return err(format!("COORD {}[{}]: the pendant teaches arrays of at most {MAX_ELEMENTS}", d.name, d.size));
        }
        for d in &declared {
            positions.declare(&d.name, d.size);
        }
        Ok(Pendant {
            catalog,
            scheme,
            chain,
            model,
            q,
            mode: Mode::Joint,
            speed: Speed::FULL,
            coord: None,
            declared,
            positions,
            path,
            drives: None,
            warn_at: WarnAt::default(),
            rank: 0,
        })
        .map(|mut p: Pendant| {
            p.rank = Self::generic_rank(&p.chain);
            p
        })
    }

    /// Puts the pendant on the bus: the state becomes the drives' actual
    /// positions.
    pub fn attach(&mut self, mut drives: Box<dyn Drives>) -> Result<(), TeachError> {
        let q = drives.read().map_err(|e| TeachError(format!("cannot read the drives: {e}")))?;
        if q.len() != self.chain.dof() {
            return err(format!("the bus gave {} joint values, the scheme has {} joints", q.len(), self.chain.dof()));
        }
        self.q = q;
        self.drives = Some(drives);
        Ok(())
    }

    /// Places the model at joint values `q` (internal units), refused when
    /// out of limits or in collision. Not on the bus (the drives say where
    /// the arm is).
    pub fn set_q(&mut self, q: Vec<f64>) -> Result<(), TeachError> {
        if self.on_bus() {
            return err("on the bus the drives give the pose; jog or go to an entry instead");
        }
        if q.len() != self.chain.dof() {
            return err(format!("{} joint values given, the scheme has {} joints", q.len(), self.chain.dof()));
        }
        if let Some((k, _)) = self.chain.out_of_limits(&q) {
            return err(format!("J{} is outside its limits", k + 1));
        }
        if self.model.collides(&q) {
            let why = self.contact_text(&q);
            return err(format!("the start pose collides: {why}"));
        }
        self.q = q;
        Ok(())
    }

    /// The collision geometry the pendant checks on (shared with a bus watch).
    pub fn geometry(&self) -> &std::sync::Arc<Geometry> {
        self.model.geometry()
    }

    pub fn on_bus(&self) -> bool {
        self.drives.is_some()
    }

    pub fn bus_name(&self) -> Option<String> {
        self.drives.as_ref().map(|d| d.describe())
    }

    /// Whether the file taught into was taught on this scheme's matrix.
    pub fn file_matches(&self) -> bool {
        self.positions.arrays.values().all(|a| a.iter().all(Option::is_none)) || self.positions.matches(&self.scheme)
    }

    /// Joint values, internal units.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint values, deg / mm.
    pub fn joints_user(&self) -> Vec<f64> {
        self.chain.to_user(&self.q)
    }

    pub fn tool(&self) -> Iso {
        self.chain.fk_tool(&self.q)
    }

    pub fn positions(&self) -> &Positions {
        &self.positions
    }

    pub fn positions_path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    pub fn declared(&self) -> &[Declared] {
        &self.declared
    }

    pub fn coord(&self) -> Option<&str> {
        self.coord.as_deref()
    }

    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    pub fn set_speed(&mut self, speed: Speed) {
        self.speed = speed;
    }

    /// The mask of a Cartesian jog: a full pose with 6 or more joints;
    /// fewer joints follow only the translation (or only the rotation).
    fn mask_for(&self, axis: JogAxis) -> [bool; 6] {
        if self.chain.dof() >= 6 {
            return [true; 6];
        }
        match axis {
            JogAxis::Turn(_) => [false, false, false, true, true, true],
            _ => [true, true, true, false, false, false],
        }
    }

    /// Singular values of the weighted Jacobian at `q` (tool point motion
    /// in units of `length_scale` mm per rad), largest first.
    fn singular_values(chain: &Chain, q: &[f64]) -> Vec<f64> {
        let l = StepOptions::default().length_scale;
        let mut j = chain.jacobian(q);
        for (c, joint) in chain.joints.iter().enumerate() {
            let s = if joint.kind == JointKind::Prismatic { l } else { 1.0 };
            for r in 0..6 {
                j[(r, c)] *= if r < 3 { s / l } else { s };
            }
        }
        let mut v: Vec<f64> = j.singular_values().iter().copied().collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    /// The rank the Jacobian has away from singularities (6 for a full
    /// arm; 3 for a planar one, whatever its joint count): the largest rank
    /// over a few spread-out poses.
    fn generic_rank(chain: &Chain) -> usize {
        let fracs = [0.37, 0.61, 0.23, 0.79, 0.45, 0.13, 0.87, 0.52];
        (0..3)
            .map(|k| {
                let q: Vec<f64> = chain
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(i, j)| j.min + (j.max - j.min) * fracs[(i + 3 * k) % fracs.len()])
                    .collect();
                Self::singular_values(chain, &q).iter().filter(|s| **s > 1e-6).count()
            })
            .max()
            .unwrap_or(0)
    }

    /// Smallest singular value of the weighted Jacobian among the ones a
    /// pose away from singularities has (see `generic_rank`): 0 at a
    /// singularity.
    pub fn sigma_min(&self) -> f64 {
        if self.rank == 0 {
            return 0.0;
        }
        Self::singular_values(&self.chain, &self.q).get(self.rank - 1).copied().unwrap_or(0.0)
    }

    /// Time to move `from` -> `to` at the current speed: the slowest
    /// joint at its catalogue max speed x the fraction, s.
    fn motion_time(&self, from: &[f64], to: &[f64]) -> f64 {
        let f = self.speed.fraction();
        from.iter()
            .zip(to)
            .zip(&self.chain.joints)
            .map(|((a, b), j)| if j.max_speed > 0.0 { (b - a).abs() / (j.max_speed * f) } else { 0.0 })
            .fold(0.0, f64::max)
    }

    /// Describes the first collision at `q`.
    fn contact_text(&mut self, q: &[f64]) -> String {
        let contacts = self.model.check(q).to_vec();
        match contacts.first() {
            Some(c) => {
                let r = self.model.record(c);
                format!("collision: {}", r.line().trim())
            }
            None => "collision".into(),
        }
    }

    /// Checks the joint-space motion `from` -> `to`: Ok(to), or the last
    /// collision-free point on it and why it stops there.
    fn sweep_to(&mut self, from: &[f64], to: &[f64]) -> (Vec<f64>, Option<String>) {
        let sweep = self.model.sweep(from, to, SWEEP_RESOLUTION);
        let Some(first) = sweep.first else {
            return (to.to_vec(), None);
        };
        let why = self.contact_text(&first.joints);
        // Back off from the first contact to a pose that is free.
        let mut s = first.fraction;
        let mut q = from.to_vec();
        let lerp = |s: f64, q: &mut Vec<f64>| {
            for ((o, a), b) in q.iter_mut().zip(from).zip(to) {
                *o = a + (b - a) * s;
            }
        };
        while s > 0.0 {
            s = (s - 0.002).max(0.0);
            lerp(s, &mut q);
            if !self.model.collides(&q) {
                return (q, Some(why));
            }
        }
        (from.to_vec(), Some(why))
    }

    /// Jogs `axis` by `amount` (deg for joints and rotations, mm for
    /// translations and prismatic joints), in the current mode's axes.
    pub fn jog(&mut self, axis: JogAxis, amount: f64) -> Result<JogOutcome, TeachError> {
        let mm = match axis {
            JogAxis::Joint(k) => self.chain.joints.get(k).is_some_and(|j| j.kind == JointKind::Prismatic),
            JogAxis::Move(_) => true,
            JogAxis::Turn(_) => false,
        };
        let (limit, unit) = if mm { (MAX_JOG_MM, "mm") } else { (MAX_JOG_DEG, "deg") };
        if !(amount.is_finite() && amount.abs() <= limit) {
            return err(format!(
                "jog {} {}: one jog moves -{limit}..={limit} {unit}; jog in smaller steps",
                axis.name().to_ascii_lowercase(),
                Num(amount)
            ));
        }
        match axis {
            JogAxis::Joint(k) => self.jog_joint(k, amount),
            JogAxis::Move(_) | JogAxis::Turn(_) if self.mode == Mode::Joint => err(format!(
                "{} is a Cartesian axis: in JOINT mode jog a joint (j1..j{}); `mode world` or `mode tool` jogs {}",
                axis.name().to_ascii_lowercase(),
                self.chain.dof(),
                JogAxis::CARTESIAN
            )),
            _ => self.jog_cartesian(axis, amount),
        }
    }

    fn jog_joint(&mut self, k: usize, amount: f64) -> Result<JogOutcome, TeachError> {
        let n = self.chain.dof();
        let Some(j) = self.chain.joints.get(k).cloned() else {
            return err(format!("J{} does not exist: the scheme has joints j1..j{n}", k + 1));
        };
        let name = format!("J{}", k + 1);
        let from = self.q.clone();
        let mut to = from.clone();
        to[k] = from[k] + j.from_user(amount);
        let mut stopped = None;
        if to[k] > j.max || to[k] < j.min {
            let lim = to[k].clamp(j.min, j.max);
            to[k] = lim;
            stopped = Some(format!("{name} reached its limit {} {}", fmt_num(j.to_user(lim)), j.unit()));
        }
        let (reached, why) = self.sweep_to(&from, &to);
        if why.is_some() {
            stopped = why;
        }
        let path = vec![reached];
        let end = self.execute(&from, path, &mut stopped);
        let done = j.to_user(end[k]) - j.to_user(from[k]);
        let done = if done.abs() < 1e-9 { 0.0 } else { done };
        let time_s = self.motion_time(&from, &end);
        Ok(JogOutcome { axis: name, requested: amount, done, stopped, time_s })
    }

    /// Target pose of a Cartesian jog by `s` (mm / deg) from `t0`.
    fn cart_target(&self, t0: &Iso, axis: JogAxis, s: f64) -> Iso {
        let (lin, rot) = match axis {
            JogAxis::Move(i) => {
                let mut v = Vector3::zeros();
                v[i] = s;
                (v, Vector3::zeros())
            }
            JogAxis::Turn(i) => {
                let mut v = Vector3::zeros();
                v[i] = s.to_radians();
                (Vector3::zeros(), v)
            }
            JogAxis::Joint(_) => (Vector3::zeros(), Vector3::zeros()),
        };
        let r = UnitQuaternion::from_scaled_axis(rot).to_rotation_matrix();
        match self.mode {
            // World axes; rotations about the tool point.
            Mode::World | Mode::Joint => {
                Iso::from_parts(Translation3::from(t0.translation.vector + lin), r * t0.rotation)
            }
            Mode::Tool => {
                Iso::from_parts(Translation3::from(t0.translation.vector + t0.rotation * lin), t0.rotation * r)
            }
        }
    }

    fn jog_cartesian(&mut self, axis: JogAxis, amount: f64) -> Result<JogOutcome, TeachError> {
        let name = axis.name();
        let from = self.q.clone();
        let t0 = self.chain.fk_tool(&from);
        let inc = if matches!(axis, JogAxis::Turn(_)) { STEP_DEG } else { STEP_MM };
        let steps = (amount.abs() / inc).ceil().max(1.0) as usize;
        let mask = self.mask_for(axis);
        let opts = StepOptions { mask, null_gain: 0.0, ..StepOptions::default() };
        let n = self.chain.dof();
        let mut q = from.clone();
        let mut dq = vec![0.0; n];
        let mut path: Vec<Vec<f64>> = Vec::new();
        let mut done = 0.0;
        let mut stopped = None;
        'outer: for i in 1..=steps {
            let s = amount * i as f64 / steps as f64;
            let target = self.cart_target(&t0, axis, s);
            let mut trial = q.clone();
            let mut held = Vec::new();
            let mut sigma = f64::INFINITY;
            for _ in 0..4 {
                let t = self.chain.fk_tool(&trial);
                let dp = target.translation.vector - t.translation.vector;
                let dw = rotation_log(&(target.rotation.matrix() * t.rotation.matrix().transpose()));
                let twist = Twist { linear: dp, angular: dw, axes: Axes::World };
                let info = self.chain.differential_step(&trial, &twist, &opts, &mut dq);
                sigma = sigma.min(info.sigma_min);
                held = info.held;
                for (a, d) in trial.iter_mut().zip(&dq) {
                    *a += d;
                }
            }
            // Did the tool follow the line?
            let t = self.chain.fk_tool(&trial);
            let dp = target.translation.vector - t.translation.vector;
            let dw = rotation_log(&(target.rotation.matrix() * t.rotation.matrix().transpose()));
            let (mut ep, mut ew) = (0.0f64, 0.0f64);
            for c in 0..3 {
                if mask[c] {
                    ep = ep.max(dp[c].abs());
                }
                if mask[c + 3] {
                    ew = ew.max(dw[c].abs());
                }
            }
            let off_line = ep > FOLLOW_MM || ew > FOLLOW_RAD;
            if off_line || self.chain.out_of_limits(&trial).is_some() {
                stopped = Some(if let Some(&k) = held.first() {
                    let j = &self.chain.joints[k];
                    let at = if trial[k] >= j.max - 1e-9 { j.max } else { j.min };
                    format!("J{} reached its limit {} {}", k + 1, fmt_num(j.to_user(at)), j.unit())
                } else if sigma < StepOptions::default().singular_threshold {
                    format!("near a singularity (smallest singular value {})", fmt_num(sigma))
                } else {
                    format!("the arm cannot move further along {name} here")
                });
                break 'outer;
            }
            let (reached, why) = self.sweep_to(&q, &trial);
            if let Some(why) = why {
                // Keep the line exact: stop at the last full increment.
                let _ = reached;
                stopped = Some(why);
                break 'outer;
            }
            q = trial;
            done = s;
            path.push(q.clone());
        }
        let end = if path.is_empty() { from.clone() } else { self.execute(&from, path, &mut stopped) };
        if self.on_bus() {
            // What the drives reached, measured along the requested axis.
            done = self.measure(&t0, axis, &end);
        }
        let done = if done.abs() < 1e-9 { 0.0 } else { done };
        let time_s = self.motion_time(&from, &end);
        Ok(JogOutcome { axis: name, requested: amount, done, stopped, time_s })
    }

    /// How far `q` is from `t0` along a Cartesian jog axis, mm / deg.
    fn measure(&self, t0: &Iso, axis: JogAxis, q: &[f64]) -> f64 {
        let t = self.chain.fk_tool(q);
        let (dp, dw) = (
            t.translation.vector - t0.translation.vector,
            rotation_log(&(t.rotation.matrix() * t0.rotation.matrix().transpose())),
        );
        let (dp, dw) =
            if self.mode == Mode::Tool { (t0.rotation.inverse() * dp, t0.rotation.inverse() * dw) } else { (dp, dw) };
        match axis {
            JogAxis::Move(i) => dp[i],
            JogAxis::Turn(i) => dw[i].to_degrees(),
            JogAxis::Joint(_) => 0.0,
        }
    }

    /// Moves the arm along `path` (already checked on the model): on the
    /// model it is simply there; on the bus the drives are moved and their
    /// actual positions taken. Returns the new joint values.
    fn execute(&mut self, from: &[f64], path: Vec<Vec<f64>>, stopped: &mut Option<String>) -> Vec<f64> {
        let speed = self.speed.fraction();
        let end = match &mut self.drives {
            None => path.last().cloned().unwrap_or_else(|| from.to_vec()),
            Some(d) => {
                if path.last().is_some_and(|q| q.as_slice() == from) {
                    from.to_vec()
                } else {
                    // Fewer set-points: one per ~5 increments keeps the bus
                    // busy moving rather than talking.
                    let mut pts: Vec<Vec<f64>> = path.iter().skip(4).step_by(5).cloned().collect();
                    if pts.last() != path.last() {
                        pts.push(path.last().cloned().unwrap_or_else(|| from.to_vec()));
                    }
                    match d.move_path(&pts, speed) {
                        Ok(q) => q,
                        Err((why, q)) => {
                            *stopped = Some(format!("EMERGENCY STOP: {why}"));
                            q.unwrap_or_else(|| from.to_vec())
                        }
                    }
                }
            }
        };
        self.q = end.clone();
        end
    }

    /// Selects the array HOLD fills. With a program, one of its COORD
    /// arrays; without, any name (`NAME` or `NAME[n]`).
    pub fn select_coord(&mut self, text: &str) -> Result<String, TeachError> {
        let text = text.trim();
        let (name, size) = match text.split_once('[') {
            Some((n, rest)) => {
                let size: usize =
                    rest.strip_suffix(']').and_then(|s| s.trim().parse().ok()).filter(|s| *s > 0).ok_or_else(|| {
                        TeachError(format!("`{text}`: write `coord NAME` or `coord NAME[n]`, n >= 1"))
                    })?;
                (n.trim(), Some(size))
            }
            None => (text, None),
        };
        let valid_name = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid_name {
            return err(format!("`{name}` is not an array name (letters, digits, _; starting with a letter)"));
        }
        let key = name.to_ascii_uppercase();
        if !self.declared.is_empty() {
            let Some(d) = self.declared.iter().find(|d| d.name == key) else {
                let list: Vec<String> = self.declared.iter().map(|d| format!("{}[{}]", d.name, d.size)).collect();
                return err(format!("the program declares no COORD {key}; its arrays are {}", list.join(", ")));
            };
            if size.is_some_and(|s| s != d.size) {
                return err(format!("the program declares COORD {}[{}]; write `coord {}`", d.name, d.size, d.name));
            }
        } else if let Some(s) = size {
            if s > MAX_ELEMENTS {
                return err(format!("`{text}`: an array has at most {MAX_ELEMENTS} elements"));
            }
            self.positions.declare(&key, s);
        }
        self.positions.arrays.entry(key.clone()).or_default();
        self.coord = Some(key.clone());
        Ok(format!("COORD {key}"))
    }

    fn declared_size(&self, name: &str) -> Option<usize> {
        self.declared.iter().find(|d| d.name == name).map(|d| d.size)
    }

    /// The elements of array `name`: filled or not.
    pub fn entries(&self, name: &str) -> Vec<bool> {
        self.positions.arrays.get(name).map(|a| a.iter().map(Option::is_some).collect()).unwrap_or_default()
    }

    /// The element the next HOLD fills (1-based): the first empty one, or
    /// one past the end when the array may grow; None when full.
    pub fn next_index(&self) -> Option<usize> {
        let name = self.coord.as_ref()?;
        let e = self.entries(name);
        match e.iter().position(|f| !f) {
            Some(i) => Some(i + 1),
            None => match self.declared_size(name) {
                Some(size) if e.len() >= size => None,
                _ => Some(e.len() + 1),
            },
        }
    }

    /// HOLD: stores the current position into the selected array's next
    /// element, or element `index` (1-based, overwriting it), then writes
    /// the positions file atomically.
    pub fn hold(&mut self, index: Option<usize>) -> Result<String, TeachError> {
        let Some(name) = self.coord.clone() else {
            let hint = if self.declared.is_empty() {
                "select an array first: `coord NAME`".to_string()
            } else {
                let list: Vec<&str> = self.declared.iter().map(|d| d.name.as_str()).collect();
                format!("select an array first: `coord {}` (the program's arrays: {})", list[0], list.join(", "))
            };
            return err(format!("no COORD array selected; {hint}"));
        };
        let size = self.declared_size(&name);
        let index = match index {
            Some(0) => return err("elements are numbered from 1"),
            Some(i) => {
                if i > MAX_ELEMENTS {
                    return err(format!("elements are numbered 1..{MAX_ELEMENTS}"));
                }
                if let Some(s) = size.filter(|s| i > *s) {
                    return err(format!("{name} has elements 1..{s} (COORD {name}[{s}])"));
                }
                i
            }
            None => self.next_index().ok_or_else(|| {
                TeachError(format!(
                    "{name} is full ({} of {}); `hold N` overwrites element N",
                    size.unwrap_or(0),
                    size.unwrap_or(0)
                ))
            })?,
        };
        let overwrite = self.positions.get(&name, index).is_some();
        self.positions.teach(&self.chain, &name, index, &self.q);
        // Printed values: no floating noise (29.999999999999996 -> 30).
        if let Some(Some(t)) = self.positions.arrays.get_mut(&name).and_then(|a| a.get_mut(index - 1)) {
            t.joints.iter_mut().for_each(|v| *v = crate::kinematics::pose::clean(*v));
            t.world.iter_mut().for_each(|v| *v = crate::kinematics::pose::clean(*v));
        }
        self.positions.scheme = self.scheme.name.clone();
        self.positions.matrix = crate::scheme::matrix::Matrix::of(&self.scheme).rows().to_vec();
        let saved = self.save()?;
        let verb = if overwrite { "overwrote" } else { "held" };
        Ok(format!("{verb} {name}[{index}]{saved}"))
    }

    /// Writes the positions file atomically; returns ` -> PATH` or "".
    pub fn save(&mut self) -> Result<String, TeachError> {
        match &self.path {
            None => Ok(String::new()),
            Some(p) => {
                self.positions
                    .save(p)
                    .map_err(|e| TeachError(format!("cannot write positions file {}: {e}", p.display())))?;
                Ok(format!(" -> {}", p.display()))
            }
        }
    }

    /// Parses `NAME[i]` (or `i` for the selected array).
    pub fn parse_ref(&self, text: &str) -> Result<(String, usize), TeachError> {
        let text = text.trim();
        let (name, idx) = match text.split_once('[') {
            Some((n, rest)) => (n.trim().to_ascii_uppercase(), rest.strip_suffix(']').unwrap_or("").trim()),
            None => match &self.coord {
                Some(c) => (c.clone(), text),
                None => return err(format!("`{text}`: write NAME[i], e.g. PICK[2]")),
            },
        };
        let i: usize = idx
            .parse()
            .ok()
            .filter(|i| *i > 0)
            .ok_or_else(|| TeachError(format!("`{text}`: write NAME[i], i >= 1")))?;
        if !self.positions.arrays.contains_key(&name) {
            let names: Vec<&String> = self.positions.arrays.keys().collect();
            return err(format!(
                "no array {name}; the arrays are {}",
                if names.is_empty() {
                    "none yet".into()
                } else {
                    names.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
                }
            ));
        }
        Ok((name, i))
    }

    /// Go-to: moves to taught element `name[index]` (checked like a jog:
    /// limits, swept collisions).
    pub fn goto(&mut self, name: &str, index: usize) -> Result<JogOutcome, TeachError> {
        let Some(t) = self.positions.get(name, index).cloned() else {
            return err(format!("{name}[{index}] is not taught yet"));
        };
        if t.joints.len() != self.chain.dof() || !self.positions.matches(&self.scheme) {
            return err(format!("{name}[{index}] was taught on another scheme; re-teach it here"));
        }
        let to = self.chain.from_user(&t.joints);
        if let Some((k, _)) = self.chain.out_of_limits(&to) {
            return err(format!("{name}[{index}] has J{} outside its limits", k + 1));
        }
        let from = self.q.clone();
        let (reached, mut stopped) = self.sweep_to(&from, &to);
        let end = self.execute(&from, vec![reached], &mut stopped);
        let total: f64 = from.iter().zip(&to).map(|(a, b)| (b - a).abs()).sum();
        let went: f64 = from.iter().zip(&end).map(|(a, b)| (b - a).abs()).sum();
        let done = if total > 0.0 { went / total } else { 1.0 };
        let time_s = self.motion_time(&from, &end);
        Ok(JogOutcome { axis: format!("{name}[{index}]"), requested: 1.0, done, stopped, time_s })
    }

    /// Warnings at the current pose, and the nearest distance.
    pub fn warnings(&mut self) -> (Vec<Warning>, Option<f64>) {
        let mut w = Vec::new();
        for (k, (j, v)) in self.chain.joints.iter().zip(&self.q).enumerate() {
            let (lo, hi) = (j.to_user(*v - j.min), j.to_user(j.max - *v));
            let (gap, lim) = if lo < hi { (lo, j.min) } else { (hi, j.max) };
            if gap < self.warn_at.limit {
                w.push(Warning {
                    kind: "limit",
                    message: format!(
                        "J{} {} {} from its limit {} {}",
                        k + 1,
                        fmt_num(gap.max(0.0)),
                        j.unit(),
                        fmt_num(j.to_user(lim)),
                        j.unit()
                    ),
                });
            }
        }
        let sigma = self.sigma_min();
        if sigma < self.warn_at.sigma {
            w.push(Warning {
                kind: "singularity",
                message: format!("near a singularity (smallest singular value {})", fmt_num(sigma)),
            });
        }
        let all = self.model.all_distances(&self.q);
        let nearest =
            all.iter().filter(|c| c.kind != Check::Centre).min_by(|a, b| a.distance.total_cmp(&b.distance)).copied();
        let d = nearest.map(|c| c.distance);
        if let Some(c) = nearest {
            if c.distance < self.warn_at.distance {
                let r = self.model.record(&c);
                w.push(Warning { kind: "collision", message: format!("near collision: {}", r.line().trim()) });
            }
        }
        (w, d)
    }

    /// Everything a front end shows.
    pub fn state(&mut self) -> State {
        let p = Pose::from_iso(&self.tool());
        let (warnings, nearest_mm) = self.warnings();
        let entries = self.coord.as_ref().map(|c| self.entries(c)).unwrap_or_default();
        State {
            scheme: self.scheme.name.clone(),
            mode: self.mode,
            speed: self.speed.name().into(),
            joints: self.joints_user().into_iter().map(crate::kinematics::pose::clean).collect(),
            units: self.chain.joints.iter().map(|j| j.unit()).collect(),
            pose: [p.xyz[0], p.xyz[1], p.xyz[2], p.rpy[0], p.rpy[1], p.rpy[2]].map(crate::kinematics::pose::clean),
            coord: self.coord.clone(),
            entries,
            next: self.next_index(),
            arrays: self.declared.clone(),
            nearest_mm: nearest_mm.map(crate::kinematics::pose::clean),
            sigma_min: crate::kinematics::pose::clean(self.sigma_min()),
            warnings,
            positions_file: self.path.as_ref().map(|p| p.display().to_string()),
            on_bus: self.on_bus(),
        }
    }

    /// Joint values as a renderer shot, for `snap`.
    pub fn snap(&self, path: &Path) -> Result<String, TeachError> {
        let arm = crate::render::Arm { catalog: &self.catalog, scheme: &self.scheme, chain: &self.chain };
        let shot = crate::render::Shot {
            q: self.q.clone(),
            note: format!("teach {}", self.mode.name()),
            ..crate::render::Shot::default()
        };
        let pm = crate::render::render_pose(arm, &shot, &crate::render::Options::default())
            .map_err(|e| TeachError(e.to_string()))?;
        crate::render::png::write(path, &pm).map_err(|e| TeachError(e.to_string()))?;
        Ok(format!("wrote {}", path.display()))
    }

    /// Units of joint `k` for display.
    pub fn unit(&self, k: usize) -> &'static str {
        self.chain.joints.get(k).map_or("", |j| if j.kind == JointKind::Prismatic { "mm" } else { "°" })
    }
}

/// The COORD arrays a program declares.
pub fn program_arrays(program: &crate::program::ast::Program) -> Vec<Declared> {
    let mut out: Vec<Declared> = Vec::new();
    for s in &program.body {
        if let crate::program::ast::StmtKind::Coord { name, size, .. } = &s.kind {
            if !out.iter().any(|d| d.name == name.key) {
                out.push(Declared { name: name.key.clone(), size: *size });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::example_schemes;

    fn pendant(name: &str, declared: Vec<Declared>) -> Pendant {
        let catalog = default_catalog();
        let scheme = example_schemes().into_iter().find(|s| s.name == name).unwrap();
        let chain = Chain::build(&catalog, &scheme).unwrap();
        Pendant::new(catalog, scheme, chain, declared, None).unwrap()
    }

    #[test]
    fn parses_speeds_modes_and_axes() {
        assert_eq!(Speed::parse("3/4").map(Speed::fraction), Some(0.75));
        assert_eq!(Speed::parse("2"), None);
        assert_eq!(Speed(4).next().name(), "1/4");
        assert_eq!(Mode::parse("TOOL"), Some(Mode::Tool));
        assert_eq!(JogAxis::parse("j3"), Some(JogAxis::Joint(2)));
        assert_eq!(JogAxis::parse("RZ"), Some(JogAxis::Turn(2)));
        assert_eq!(JogAxis::parse("j0"), None);
        assert_eq!(JogAxis::parse("w"), None);
    }

    #[test]
    fn hold_fills_the_next_element_and_stops_when_full() {
        let mut p = pendant("arm6", vec![Declared { name: "PICK".into(), size: 2 }]);
        assert!(p.hold(None).is_err());
        assert!(p.select_coord("place").is_err());
        p.select_coord("pick").unwrap();
        assert_eq!(p.next_index(), Some(1));
        p.hold(None).unwrap();
        p.hold(None).unwrap();
        assert_eq!(p.next_index(), None);
        assert!(p.hold(None).unwrap_err().0.contains("full"));
        assert!(p.hold(Some(3)).is_err());
        assert!(p.hold(Some(1)).unwrap().starts_with("overwrote PICK[1]"));
    }

    #[test]
    fn free_arrays_grow_without_a_program() {
        let mut p = pendant("arm6", vec![]);
        p.select_coord("A[2]").unwrap();
        for _ in 0..3 {
            p.hold(None).unwrap();
        }
        assert_eq!(p.entries("A"), vec![true, true, true]);
        assert!(p.select_coord("9x").is_err());
    }

    #[test]
    fn a_world_jog_keeps_the_orientation() {
        let mut p = pendant("arm6", vec![]);
        p.set_q(p.chain.from_user(&[20.0, 40.0, 80.0, 60.0, 50.0, 30.0])).unwrap();
        p.set_mode(Mode::World);
        let t0 = p.tool();
        let o = p.jog(JogAxis::Move(1), -12.0).unwrap();
        assert!(o.stopped.is_none(), "{o:?}");
        let t1 = p.tool();
        let d = t1.translation.vector - t0.translation.vector;
        assert!((d - Vector3::new(0.0, -12.0, 0.0)).norm() < 0.2, "{d}");
        let w = rotation_log(&(t1.rotation.matrix() * t0.rotation.matrix().transpose()));
        assert!(w.norm() < FOLLOW_RAD);
    }
}
