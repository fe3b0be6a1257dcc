//! Joint loads along the dry run's motions: the torque (force) every joint
//! needs for the positions, speeds and accelerations the timing gives
//! (inverse dynamics, `kinematics::dynamics`), against the catalogue's
//! rated and maximum values, and each joint's peak utilisation of the run.

use crate::kinematics::{Chain, DynamicsScratch};
use crate::scheme::Payload;

use super::centre::{step, steps};
use super::profile::Profile;
use super::timing::Timed;

/// A joint over its rated or maximum load at one point of a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excess {
    /// Joint index (0-based).
    pub joint: usize,
    /// The torque (N·m) or force (N) needed, signed.
    pub value: f64,
    /// The limit it exceeds (rated or maximum), positive.
    pub limit: f64,
    /// Over the maximum (an error), not only the rated (a warning).
    pub over_max: bool,
    /// Fraction of the move (0..1) and seconds since the move started.
    pub fraction: f64,
    pub time: f64,
}

impl Excess {
    fn ratio(&self) -> f64 {
        self.value.abs() / self.limit
    }

    /// The worse of two: over the maximum beats over the rated, then the
    /// larger ratio.
    pub fn worse(a: Option<Excess>, b: Option<Excess>) -> Option<Excess> {
        match (a, b) {
            (Some(a), Some(b)) => Some(if (b.over_max, b.ratio()) > (a.over_max, a.ratio()) { b } else { a }),
            (a, b) => a.or(b),
        }
    }
}

/// Load bookkeeping of one run (or one pendant session).
#[derive(Debug, Clone)]
pub struct Loads<'c> {
    chain: &'c Chain,
    scratch: DynamicsScratch,
    payload: Option<Payload>,
    tau: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// Peak |load| / rated per joint so far (0 without a rating).
    peak: Vec<f64>,
    /// A move's screened peaks (scratch of [`Loads::joint_move`]).
    screened: Vec<f64>,
    /// Every evaluated state's (seconds since its move started, |load| /
    /// rated per joint, NaN without a rating), kept only when asked
    /// ([`Loads::record`]: the report plots them).
    recorded: Option<Vec<(f64, Vec<f64>)>>,
}

/// Uniform samples in time of a joint move's profile.
const JOINT_MOVE_SAMPLES: usize = 48;

/// How far below every rated load a short move's screen must stay to
/// skip the full sampling. Between two nodes a smooth load can rise
/// above the larger node value by at most its curvature along the path
/// times h^2 / 8: with h the nodes' joint step summed over the joints, at
/// most [`SCREEN_SPAN`] (0.14 rad), 0.25 % of the gravity moment's scale:
/// under 1.7 % of rated on the shipped arms, whose worst static load
/// (`torque --worst`) is at most 6.5x rated (arm8's J2).
const SCREEN_MARGIN: f64 = 0.02;

/// The screen's node spacing: the joints' steps (1 deg / 2 mm) between
/// two nodes, summed over the joints, stay within this many (8 deg).
/// Summed, not each joint's: a move of 3 joints of 8 is screened at as
/// many nodes as its travel needs, not as 8 joints moving would.
const SCREEN_SPAN: f64 = 8.0;

/// The screen's node intervals for a move `from` -> `to` (at least one).
fn screen_nodes(chain: &Chain, from: &[f64], to: &[f64]) -> usize {
    let summed: f64 =
        chain.joints.iter().zip(from.iter().zip(to)).map(|(j, (a, b))| (b - a).abs() / step(j.kind)).sum();
    (summed / SCREEN_SPAN).ceil().max(1.0) as usize
}

/// Both sides of a profile's phase changes (where the acceleration
/// jumps), within the move; `end`: also just before its end. `once`: a
/// triangle's two phase changes, one instant, give their sides once (the
/// full sampling keeps both: its recorded states are plotted).
fn phase_sides(profile: &Profile, end: bool, once: bool) -> impl Iterator<Item = f64> {
    let (big_t, r) = (profile.duration, profile.ramp);
    let eps = 1e-9 * big_t;
    let sides = [r - eps, r + eps, big_t - r - eps, big_t - r + eps];
    let changes = if once && big_t - r == r { 1 } else { 2 };
    let end = end.then_some(big_t - eps);
    sides.into_iter().take(2 * changes).chain(end).filter(move |t| (0.0..=big_t).contains(t))
}

impl<'c> Loads<'c> {
    /// Starts with the scheme's payload.
    pub fn new(chain: &'c Chain) -> Loads<'c> {
        let n = chain.dof();
        Loads {
            chain,
            scratch: DynamicsScratch::remembering(chain),
            payload: chain.payload(),
            tau: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            peak: vec![0.0; n],
            screened: vec![0.0; n],
            recorded: None,
        }
    }

    /// Keeps every evaluated state from here on (for a plot of the loads).
    pub fn record(&mut self) {
        self.recorded.get_or_insert_with(Vec::new);
    }

    /// The states kept since the last call (times since their move's
    /// start); empty when not recording.
    pub fn take_recorded(&mut self) -> Vec<(f64, Vec<f64>)> {
        self.recorded.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// `PAYLOAD kg`: a new mass at the scheme's payload centre (the tool
    /// point when the scheme gives none).
    pub fn set_payload_mass(&mut self, kg: f64) {
        let com = self.payload.map(|p| p.com).unwrap_or([0.0; 3]);
        self.payload = Some(Payload { mass: kg, com });
    }

    pub fn payload(&self) -> Option<Payload> {
        self.payload
    }

    /// Each joint's peak utilisation so far: |load| / rated (0 for joints
    /// the catalogue gives no rating).
    pub fn peaks(&self) -> &[f64] {
        &self.peak
    }

    /// The loads at one state (internal units); the worst excess, if any.
    pub fn state(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], fraction: f64, time: f64) -> Option<Excess> {
        let chain = self.chain;
        chain.inverse_dynamics(q, qd, qdd, self.payload.as_ref(), &mut self.scratch, &mut self.tau);
        let mut worst = None;
        if let Some(kept) = &mut self.recorded {
            let used =
                chain.joints.iter().zip(&self.tau).map(|(j, v)| j.rated_effort.map_or(f64::NAN, |r| v.abs() / r));
            kept.push((time, used.collect()));
        }
        for (i, j) in chain.joints.iter().enumerate() {
            let (Some(rated), Some(max)) = (j.rated_effort, j.max_effort) else { continue };
            let value = self.tau[i];
            self.peak[i] = self.peak[i].max(value.abs() / rated);
            let e = if value.abs() > max {
                Some(Excess { joint: i, value, limit: max, over_max: true, fraction, time })
            } else if value.abs() > rated {
                Some(Excess { joint: i, value, limit: rated, over_max: false, fraction, time })
            } else {
                None
            };
            worst = Excess::worse(worst, e);
        }
        worst
    }

    /// Holding still at `q`.
    pub fn hold(&mut self, q: &[f64]) -> Option<Excess> {
        self.qd.fill(0.0);
        self.qdd.fill(0.0);
        let (qd, qdd) = (std::mem::take(&mut self.qd), std::mem::take(&mut self.qdd));
        let r = self.state(q, &qd, &qdd, 1.0, 0.0);
        (self.qd, self.qdd) = (qd, qdd);
        r
    }

    /// A synchronised joint move `from` -> `goal` timed by `profile`
    /// (times since its start), and the hold at `goal`: the worst excess.
    ///
    /// A short move (under [`JOINT_MOVE_SAMPLES`] steps of the joint line)
    /// is screened first at its nodes ([`SCREEN_SPAN`] apart) and both
    /// sides of its phase changes: within a phase the acceleration is
    /// constant and the speed monotone, so only the joints' travel between
    /// nodes moves the torque away from the samples, by far less than
    /// [`SCREEN_MARGIN`]. A move whose screen
    /// stays under that margin below every rated value exceeds nothing;
    /// any other (and every one whose states are recorded) is sampled in
    /// full, so what is reported is unchanged.
    pub fn joint_move(&mut self, from: &[f64], goal: &[f64], profile: &Profile) -> Option<Excess> {
        let big_t = profile.duration;
        let short = big_t > 0.0 && self.recorded.is_none() && steps(self.chain, from, goal) < JOINT_MOVE_SAMPLES;
        if short && self.screen(from, goal, profile, screen_nodes(self.chain, from, goal)) {
            return None;
        }
        let mut worst = None;
        if big_t > 0.0 {
            let uniform = (0..=JOINT_MOVE_SAMPLES).map(|k| big_t * k as f64 / JOINT_MOVE_SAMPLES as f64);
            for t in uniform.chain(phase_sides(profile, true, false)) {
                let (q, qd, qdd) = self.move_state(from, goal, profile, t);
                let e = self.state(&q, &qd, &qdd, profile.progress(t), t);
                (self.q, self.qd, self.qdd) = (q, qd, qdd);
                worst = Excess::worse(worst, e);
            }
        }
        let hold = self.hold(goal).map(|e| Excess { time: big_t, ..e });
        Excess::worse(worst, hold)
    }

    /// The state of a joint move at `t`, in the (taken) buffers: give them
    /// back.
    fn move_state(&mut self, from: &[f64], goal: &[f64], profile: &Profile, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let s = profile.progress(t);
        let (v, a) = profile.rates(t);
        let (mut q, mut qd, mut qdd) =
            (std::mem::take(&mut self.q), std::mem::take(&mut self.qd), std::mem::take(&mut self.qdd));
        for i in 0..from.len() {
            let d = goal[i] - from[i];
            q[i] = from[i] + d * s;
            qd[i] = d * v;
            qdd[i] = d * a;
        }
        (q, qd, qdd)
    }

    /// Whether every joint stays under `1 - SCREEN_MARGIN` of its rated
    /// load at the move's `nodes + 1` nodes, both sides of its phase
    /// changes and the hold at `goal`; if so, their loads are the move's
    /// peaks.
    fn screen(&mut self, from: &[f64], goal: &[f64], profile: &Profile, nodes: usize) -> bool {
        let chain = self.chain;
        let mut top = std::mem::take(&mut self.screened);
        top.fill(0.0);
        let at_nodes = (0..=nodes).map(|k| profile.time_at(k as f64 / nodes as f64));
        let mut states = at_nodes.chain(phase_sides(profile, false, true)).map(Some).chain([None]);
        let clear = states.all(|t| {
            let (q, qd, qdd) = match t {
                Some(t) => self.move_state(from, goal, profile, t),
                None => {
                    let (mut q, mut qd, mut qdd) =
                        (std::mem::take(&mut self.q), std::mem::take(&mut self.qd), std::mem::take(&mut self.qdd));
                    q.copy_from_slice(goal);
                    qd.fill(0.0);
                    qdd.fill(0.0);
                    (q, qd, qdd)
                }
            };
            chain.inverse_dynamics(&q, &qd, &qdd, self.payload.as_ref(), &mut self.scratch, &mut self.tau);
            (self.q, self.qd, self.qdd) = (q, qd, qdd);
            chain.joints.iter().zip(&self.tau).zip(top.iter_mut()).all(|((j, v), top)| {
                let (Some(rated), Some(_)) = (j.rated_effort, j.max_effort) else { return true };
                *top = top.max(v.abs() / rated);
                *top <= 1.0 - SCREEN_MARGIN
            })
        });
        if clear {
            for (p, t) in self.peak.iter_mut().zip(&top) {
                *p = p.max(*t);
            }
        }
        self.screened = top;
        clear
    }

    /// A timed path (straight lines, arcs, blends) over its nodes
    /// `nodes` (a range of node indices, `first` excluded), times since
    /// `timed`'s start; the hold at the last node when `holds` (the arm
    /// stops there). Each node's state, with the bend's acceleration, and
    /// each interval's middle, where the path speed ramps.
    pub fn path(&mut self, timed: &Timed, first: usize, last: usize, holds: bool) -> Option<Excess> {
        let times = timed.times();
        let span = (last.saturating_sub(first)).max(1) as f64;
        let mut worst = None;
        for k in first + 1..=last.min(times.len().saturating_sub(1)) {
            let fraction = (k - first) as f64 / span;
            let mid = 0.5 * (times[k - 1] + times[k]);
            let (q, qd, qdd) = timed.state(mid);
            worst = Excess::worse(worst, self.state(&q, &qd, &qdd, fraction - 0.5 / span, mid));
            // The node itself, as the next interval leaves it.
            let t = times[k];
            let (q, qd, mut qdd) = timed.state(t);
            for (a, b) in qdd.iter_mut().zip(timed.bend_accel(k)) {
                *a += b;
            }
            worst = Excess::worse(worst, self.state(&q, &qd, &qdd, fraction, t));
        }
        if holds {
            if let Some(q) = timed.nodes().get(last) {
                let t = times.get(last).copied().unwrap_or(0.0);
                worst = Excess::worse(worst, self.hold(q).map(|e| Excess { time: t, ..e }));
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::random::random_q;
    use crate::kinematics::testing::test_schemes;
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// The short-move screen never passes a move that the full sampling
    /// finds over a rated or maximum load: random short moves of every
    /// test scheme, half of them of one to three joints (whose nodes
    /// [`SCREEN_SPAN`] spaces widest), with payloads that put many of them
    /// near the ratings.
    #[test]
    fn the_screen_never_passes_a_move_the_full_sampling_finds_over() {
        let catalog = crate::catalog::default_catalog();
        let mut rng = SmallRng::seed_from_u64(7);
        let (mut passed, mut near) = (0, 0);
        for scheme in test_schemes() {
            let chain = Chain::build(&catalog, &scheme).unwrap();
            if !crate::sim::hold::rated(&chain) {
                continue;
            }
            for _ in 0..150 {
                let from = random_q(&chain, &mut rng);
                // Up to 20 deg (or 20 mm) a joint: under the screen's 48 steps.
                let few = rng.gen_bool(0.5).then(|| rng.gen_range(1..=3.min(chain.dof())));
                let moving: Vec<bool> = match few {
                    Some(k) => {
                        let mut m = vec![false; chain.dof()];
                        for _ in 0..k {
                            m[rng.gen_range(0..chain.dof())] = true;
                        }
                        m
                    }
                    None => vec![true; chain.dof()],
                };
                let goal: Vec<f64> = from
                    .iter()
                    .zip(&chain.joints)
                    .zip(&moving)
                    .map(|((q, j), m)| {
                        let reach = if j.kind == crate::catalog::JointKind::Prismatic { 20.0 } else { 0.349 };
                        q + if *m { rng.gen_range(-1.0..1.0) * reach } else { 0.0 }
                    })
                    .collect();
                let dist: Vec<f64> = goal.iter().zip(&from).map(|(g, f)| g - f).collect();
                let speed: Vec<f64> = chain.joints.iter().map(|j| j.max_speed).collect();
                let accel: Vec<f64> = chain.joints.iter().map(|j| j.max_accel).collect();
                let profile = Profile::sync(&dist, &speed, &accel);
                let kg = rng.gen_range(0.0..0.6);
                let mut screened = Loads::new(&chain);
                screened.set_payload_mass(kg);
                let mut full = Loads::new(&chain);
                full.set_payload_mass(kg);
                full.record();
                let s = screened.joint_move(&from, &goal, &profile);
                let f = full.joint_move(&from, &goal, &profile);
                assert_eq!(s.is_some(), f.is_some(), "{}: {from:?} -> {goal:?} at {kg} kg: {s:?} / {f:?}", scheme.name);
                let peak = full.peaks().iter().cloned().fold(0.0, f64::max);
                if s.is_none() {
                    passed += 1;
                    near += usize::from(peak > 0.95);
                }
            }
        }
        // The property was tried where it matters: moves that pass, some
        // of them within 5 % of a rating.
        assert!(passed > 100 && near > 5, "passed {passed}, near {near}");
    }
}
