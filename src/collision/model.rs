//! The collision model of one scheme: every body with its module and part,
//! the pairs worth checking, bounding spheres, and buffers, built once so a
//! check neither allocates nor re-derives anything.
//!
//! Culling is two-level: each rigid group (a module's fixed or moving
//! part) has a bounding sphere, each body too; exact distances are only
//! computed for body pairs whose spheres come closer than the clearance.

use std::ops::Range;
use std::sync::Arc;

use nalgebra::{Point3, Vector3};

use crate::catalog::{Catalog, JointKind, Part, Shape};
use crate::kinematics::pose::{post_rotate_x, post_translate_x};
use crate::kinematics::{Chain, Frames, Iso};
use crate::scheme::Scheme;

use super::apart::always_apart;
use super::distance::{closer_than, distance, distance_within, floor_distance, Separation};
use super::report::{Check, Contact, ContactRecord, Member, Other, PoseReport, Side};
use super::shapes::{enclosing_sphere, local_bound, Posed};

/// Bodies whose lowest point is below `-FLOOR_TOLERANCE` (mm) are below
/// the floor (round-off of faces that rest on it is not).
pub const FLOOR_TOLERANCE: f64 = 1e-6;

/// A body of a module, in the frame of its part.
#[derive(Debug, Clone)]
pub struct BodyDef {
    pub module: usize,
    pub part: Part,
    pub name: String,
    pub shape: Shape,
    /// Index into the model's groups.
    pub group: usize,
    /// Bounding sphere in the part's frame.
    pub(crate) bound: (Point3<f64>, f64),
    /// The joint frame that carries it (0 world, k + 1 joint k after its
    /// motion), the shape and its bounding centre in that frame.
    pub(crate) anchor: usize,
    pub(crate) local: Posed,
    pub(crate) c: Point3<f64>,
}

/// A rigid group: the bodies on one part of one module.
#[derive(Debug, Clone)]
pub(crate) struct Group {
    pub module: usize,
    pub part: Part,
    pub bodies: Range<usize>,
    /// Bounding sphere in the part's frame.
    pub bound: (Point3<f64>, f64),
    /// As for bodies: carrying joint frame and bounding centre in it.
    pub anchor: usize,
    pub c: Point3<f64>,
}

/// An obstacle of the work cell, posed once.
#[derive(Debug, Clone)]
pub struct ObstacleDef {
    pub name: String,
    pub posed: Posed,
    pub(crate) bound: (Point3<f64>, f64),
}

/// The static collision geometry of a scheme: bodies, pairs, proofs,
/// bounds and obstacles, built once and never changed, so one geometry is
/// shared by every checker, thread and tool (`Arc<Geometry>`). See the
/// module notes.
#[derive(Debug)]
pub struct Geometry {
    pub chain: Chain,
    pub bodies: Vec<BodyDef>,
    pub obstacles: Vec<ObstacleDef>,
    /// Shapes closer than this (mm) collide.
    pub clearance: f64,
    /// Centres closer than this (mm) collide.
    pub min_centre_distance: f64,
    pub(crate) groups: Vec<Group>,
    /// Group pairs (a nearer the base) of the modules checked against
    /// each other (not neighbours, not allowed to meet).
    pub(crate) group_pairs: Vec<(usize, usize)>,
    /// The group pairs that may come closer than the clearance: the rest
    /// are proved apart over every configuration (see `apart`).
    pub(crate) near_pairs: Vec<(usize, usize)>,
    /// Per near pair: the distance between the group centres below which
    /// the bounding spheres come within the clearance, and its square
    /// (what a check compares with).
    pub(crate) near_reach: Vec<f64>,
    near_reach2: Vec<f64>,
    /// The paper's check: which centre pairs count, and the screen's tiles.
    pub(crate) centres: super::centre::Centres,
    /// Groups checked against the floor (the base stands on it).
    pub(crate) floor_groups: Vec<usize>,
    type_names: Vec<String>,
    /// Centres of the paper's check: carrying joint frame, point in it.
    pub(crate) centre_local: Vec<(usize, Point3<f64>)>,
    /// Swept-check bounds: per joint the motion of a point per unit of
    /// joint motion; per group / centre the last joint that moves it.
    pub(crate) reach: super::swept::Reach,
}

/// How far a scan of one pose goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scan {
    /// Every contact, recorded with its exact distance.
    All,
    /// Only whether there is one: stop at the first.
    First,
}

/// A collision checker: a shared [`Geometry`] and the buffers one user
/// poses into (checks, sweeps, the centre screen). Cheap to make from a
/// geometry; one per thread or tool. Reads of the geometry go through
/// `Deref` (`checker.chain`, `checker.record(..)`).
#[derive(Debug, Clone)]
pub struct Checker {
    pub(crate) geo: Arc<Geometry>,
    // Per-check buffers: the joint frames ([0] the world).
    pub(crate) joint: Vec<Iso>,
    pub(crate) group_c: Vec<Point3<f64>>,
    pub(crate) body_c: Vec<Point3<f64>>,
    pub(crate) posed: Vec<Posed>,
    /// Generation in which `body_c` and `posed` were last computed.
    pub(crate) body_c_gen: Vec<u32>,
    pub(crate) posed_gen: Vec<u32>,
    pub(crate) generation: u32,
    pub(crate) contacts: Vec<Contact>,
    /// The near pairs (indices) whose group spheres come within the
    /// clearance at the current pose.
    close: Vec<usize>,
    /// The centres posed: exact (f64) and for the screen (f32 blocks).
    pub(crate) centre_at: super::centre::PosedCentres,
    pub(crate) sweep_pref: Vec<f64>,
    pub(crate) sweep_items: Vec<super::swept::Item>,
    /// Per pose of a sweep: each revolute joint's axis (origin and
    /// direction; None for a slide), and per item the prefix sums by joint
    /// of its pose-local rate and of the revolute |dq|, valid in
    /// generation `rate_gen[item]`.
    pub(crate) axes: Vec<Option<(Vector3<f64>, Vector3<f64>)>>,
    pub(crate) rate_pref: Vec<f64>,
    pub(crate) turn_pref: Vec<f64>,
    pub(crate) rate_gen: Vec<u32>,
    pub(crate) moving: super::swept::Moving,
}

// Shared across threads and tools: the geometry must stay `Send + Sync`.
const _: fn() = || {
    fn shareable<T: Send + Sync>() {}
    shareable::<Geometry>();
};

impl std::ops::Deref for Checker {
    type Target = Geometry;
    #[inline]
    fn deref(&self) -> &Geometry {
        &self.geo
    }
}

/// Whether modules `a` and `b` (module numbers, base 0) are checked
/// against each other: not the same, not parent and child, not allowed.
pub fn checked_pair(a: usize, b: usize, allowed: &[(usize, usize)]) -> bool {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    hi > lo + 1 && !allowed.iter().any(|&(x, y)| (x == lo && y == hi) || (x == hi && y == lo))
}

impl Geometry {
    /// Builds the geometry of `scheme` (compiled as `chain`) with
    /// `catalog`'s bodies.
    pub fn new(catalog: &Catalog, scheme: &Scheme, chain: &Chain) -> Geometry {
        Geometry::with_proofs(catalog, scheme, chain, true)
    }

    /// [`Geometry::new`] without proving pairs apart over the joint ranges
    /// (every pair is checked): the same answers, cheaper to build for a
    /// few poses (the enumeration checks each scheme at home only).
    pub fn unproved(catalog: &Catalog, scheme: &Scheme, chain: &Chain) -> Geometry {
        Geometry::with_proofs(catalog, scheme, chain, false)
    }

    fn with_proofs(catalog: &Catalog, scheme: &Scheme, chain: &Chain, prove: bool) -> Geometry {
        // Everything rides on the frame of the last joint before it: the
        // constant transform from that frame to the part's is folded into
        // the shapes once, so FK only computes the joint frames.
        let n = chain.dof();
        let zero = vec![0.0; n];
        let mut frames0 = Frames::new(chain);
        chain.fk_all(&zero, &mut frames0);
        let mut joint0 = vec![Iso::identity(); n + 1];
        joint_frames(chain, &zero, &mut joint0);
        let anchor_of = |module: usize, part: Part| -> (usize, Iso) {
            let k = (0..n)
                .rev()
                .find(|&j| {
                    let jm = chain.joints[j].module;
                    jm < module || (jm == module && part == Part::Moving)
                })
                .map_or(0, |j| j + 1);
            (k, joint0[k].inverse() * frames0.part(module, part))
        };
        let centre_local: Vec<(usize, Point3<f64>)> = chain
            .centres
            .iter()
            .map(|c| {
                let (k, t) = anchor_of(c.module, c.part);
                (k, t * c.at)
            })
            .collect();
        let mut bodies = Vec::new();
        let mut groups = Vec::new();
        let mut type_names = Vec::new();
        let base = scheme.base_type(catalog);
        for (m, link) in chain.modules.iter().enumerate() {
            let ty = if m == 0 { Some(&*base) } else { catalog.module(link.type_id) };
            type_names.push(ty.map_or_else(|| format!("type {}", link.type_id), |t| t.name.clone()));
            let Some(ty) = ty else { continue };
            for part in [Part::Fixed, Part::Moving] {
                let start = bodies.len();
                for b in ty.bodies.iter().filter(|b| b.part == part) {
                    let k = anchor_of(m, part);
                    let bound = local_bound(&b.shape);
                    bodies.push(BodyDef {
                        module: m,
                        part,
                        name: b.name.clone(),
                        shape: b.shape.clone(),
                        group: groups.len(),
                        bound,
                        anchor: k.0,
                        local: Posed::new(&b.shape, &k.1),
                        c: k.1 * bound.0,
                    });
                }
                if bodies.len() > start {
                    let spheres: Vec<_> = bodies[start..].iter().map(|b| b.bound).collect();
                    let bound = enclosing_sphere(&spheres);
                    let k = anchor_of(m, part);
                    groups.push(Group {
                        module: m,
                        part,
                        bodies: start..bodies.len(),
                        bound,
                        anchor: k.0,
                        c: k.1 * bound.0,
                    });
                }
            }
        }
        let allowed = &scheme.collision.allowed;
        let mut group_pairs = Vec::new();
        for i in 0..groups.len() {
            for j in i + 1..groups.len() {
                if checked_pair(groups[i].module, groups[j].module, allowed) {
                    group_pairs.push((i, j));
                }
            }
        }
        let clearance = scheme.collision.clearance;
        let (mut near_pairs, mut near_reach) = (Vec::new(), Vec::new());
        for &(i, j) in &group_pairs {
            let (a, b) = (&groups[i], &groups[j]);
            let reach = a.bound.1 + b.bound.1 + clearance;
            if !(prove && always_apart(chain, (a.anchor, a.c), (b.anchor, b.c), reach)) {
                near_pairs.push((i, j));
                near_reach.push(reach);
            }
        }
        let centre_modules: Vec<usize> = chain.centres.iter().map(|c| c.module).collect();
        let reach = super::swept::Reach::new(chain, &groups);
        let min = scheme.collision.min_centre_distance;
        let apart = |i: usize, j: usize| prove && always_apart(chain, centre_local[i], centre_local[j], min);
        let centres =
            super::centre::Centres::new(&centre_modules, &centre_local, allowed, &apart, min, reach.centre_bound);
        let floor_groups = (0..groups.len()).filter(|g| groups[*g].module != 0).collect();
        let id = Iso::identity();
        let obstacles = scheme
            .obstacles
            .iter()
            .map(|o| ObstacleDef {
                name: o.name.clone(),
                posed: Posed::new(&o.shape, &id),
                bound: local_bound(&o.shape),
            })
            .collect();
        Geometry {
            reach,
            centre_local,
            chain: chain.clone(),
            obstacles,
            clearance: scheme.collision.clearance,
            min_centre_distance: scheme.collision.min_centre_distance,
            bodies,
            groups,
            group_pairs,
            near_reach2: near_reach.iter().map(|r| r * r).collect(),
            near_reach,
            near_pairs,
            centres,
            floor_groups,
            type_names,
        }
    }

    /// Builds the chain and the geometry from a validated scheme.
    pub fn build(catalog: &Catalog, scheme: &Scheme) -> Result<Geometry, crate::kinematics::BuildError> {
        let chain = Chain::build(catalog, scheme)?;
        Ok(Geometry::new(catalog, scheme, &chain))
    }

    /// Number of module body pairs the shape check covers (those not
    /// proved apart at build time).
    pub fn pair_count(&self) -> usize {
        self.near_pairs.iter().map(|&(a, b)| self.groups[a].bodies.len() * self.groups[b].bodies.len()).sum()
    }

    /// Module type name of module `m`.
    pub fn type_name(&self, m: usize) -> &str {
        self.type_names.get(m).map_or("?", String::as_str)
    }

    pub(crate) fn member(&self, b: usize) -> Member {
        let m = self.bodies[b].module;
        Member { module: m, type_id: self.chain.modules[m].type_id, item: b }
    }

    /// Body `b`'s contact of `kind` with `other`, at separation `s`.
    fn body_contact(&self, kind: Check, b: usize, other: Other, s: &Separation) -> Contact {
        Contact { kind, a: self.member(b), b: other, distance: s.distance, points: [s.pa.into(), s.pb.into()] }
    }

    /// A checker with its own buffers on this geometry.
    pub fn checker(self: &Arc<Self>) -> Checker {
        Checker::new(Arc::clone(self))
    }
}

impl Checker {
    /// A checker on `geometry`, with buffers sized for it.
    pub fn new(geometry: Arc<Geometry>) -> Checker {
        let g = &geometry;
        let n = g.bodies.len();
        let dummy = Posed::Sphere { c: Point3::origin(), r: 0.0 };
        let (per_joint, items) = (g.reach.arm.len(), g.reach.last.len());
        Checker {
            sweep_pref: Vec::new(),
            sweep_items: Vec::new(),
            axes: vec![None; g.chain.dof()],
            rate_pref: vec![0.0; per_joint],
            turn_pref: vec![0.0; per_joint],
            rate_gen: vec![0; items],
            moving: Default::default(),
            joint: vec![Iso::identity(); g.chain.dof() + 1],
            group_c: vec![Point3::origin(); g.groups.len()],
            body_c: vec![Point3::origin(); n],
            body_c_gen: vec![0; n],
            posed: vec![dummy; n],
            posed_gen: vec![0; n],
            generation: 0,
            contacts: Vec::with_capacity(16),
            close: vec![0; g.near_pairs.len()],
            centre_at: g.centres.posed(),
            geo: geometry,
        }
    }

    /// The chain and a checker on a geometry of its own, from a validated
    /// scheme (for one-off uses and tests; a cell shares one geometry).
    pub fn build(catalog: &Catalog, scheme: &Scheme) -> Result<Checker, crate::kinematics::BuildError> {
        Ok(Checker::new(Arc::new(Geometry::build(catalog, scheme)?)))
    }

    /// The shared geometry.
    pub fn geometry(&self) -> &Arc<Geometry> {
        &self.geo
    }

    /// Every contact at joint values `q` (rad / mm): centre pairs below the
    /// minimum centre distance, body pairs and obstacles closer than the
    /// clearance, bodies below the floor. Empty = clean. Does not allocate
    /// (beyond growing the contact buffer the first time it is needed).
    pub fn check(&mut self, q: &[f64]) -> &[Contact] {
        self.fk(q);
        self.check_posed()
    }

    /// Whether `q` collides: always `!check(q).is_empty()`, but it stops
    /// at the first colliding pair and decides each pair without its exact
    /// distance or depth. For callers that only need yes or no.
    pub fn collides(&mut self, q: &[f64]) -> bool {
        self.fk(q);
        self.scan(Scan::First)
    }

    /// The joint frames the checks pose from at `q` (rad / mm): `[0]` the
    /// world, `[k + 1]` joint k's frame after its motion. For checks at
    /// frames computed apart ([`Checker::centre_check_at`]).
    pub fn frames(&self, q: &[f64]) -> Vec<Iso> {
        let mut out = vec![Iso::identity(); self.joint.len()];
        joint_frames(&self.geo.chain, q, &mut out);
        out
    }

    /// The joint frames for `q` (rad / mm), nothing else.
    #[inline]
    pub(crate) fn fk(&mut self, q: &[f64]) {
        joint_frames(&self.geo.chain, q, &mut self.joint);
    }

    /// Starts a new pose: group centres in world coordinates.
    pub(crate) fn begin(&mut self) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.posed_gen.fill(0);
            self.body_c_gen.fill(0);
            self.rate_gen.fill(0);
            self.generation = 1;
        }
        for (g, grp) in self.geo.groups.iter().enumerate() {
            self.group_c[g] = self.joint[grp.anchor] * grp.c;
        }
    }

    /// The bodies of groups `ga` and `gb`, with their bounding-sphere
    /// centres posed for the current frames (once per pose): sphere tests
    /// come first and need no more.
    #[inline]
    pub(crate) fn pose_pair_centres(&mut self, ga: usize, gb: usize) -> (Range<usize>, Range<usize>) {
        let (ra, rb) = (self.geo.groups[ga].bodies.clone(), self.geo.groups[gb].bodies.clone());
        for b in ra.clone() {
            self.body_centre(b);
        }
        for b in rb.clone() {
            self.body_centre(b);
        }
        (ra, rb)
    }

    /// World centre of body `b`'s bounding sphere for the current frames.
    /// Always inlined: as a call it was 6 % of arm8's full check.
    #[inline(always)]
    pub(crate) fn body_centre(&mut self, b: usize) -> Point3<f64> {
        if self.body_c_gen[b] != self.generation {
            let body = &self.geo.bodies[b];
            self.body_c[b] = self.joint[body.anchor] * body.c;
            self.body_c_gen[b] = self.generation;
        }
        self.body_c[b]
    }

    /// Poses body `b`'s shape for the current frames once per pose.
    #[inline]
    pub(crate) fn pose_body(&mut self, b: usize) {
        if self.posed_gen[b] != self.generation {
            let body = &self.geo.bodies[b];
            self.posed[b] = body.local.transformed(&self.joint[body.anchor]);
            self.posed_gen[b] = self.generation;
        }
    }

    fn check_posed(&mut self) -> &[Contact] {
        self.scan(Scan::All);
        &self.contacts
    }

    /// The checks at the frames of the last FK, in the order contacts are
    /// listed: centres, shapes, floor, obstacles. `Scan::All` records
    /// every contact; `Scan::First` records none and stops at the first.
    /// Returns whether something collides.
    fn scan(&mut self, scan: Scan) -> bool {
        self.contacts.clear();
        self.begin();
        match scan {
            Scan::All => self.centre_contacts(),
            // The floor before the pairs: it is a few height tests, and
            // random poses often end below it.
            Scan::First => {
                if !self.centres_clear() || self.floor(scan) {
                    return true;
                }
            }
        }
        let close = self.close_pairs();
        let clearance = self.geo.clearance;
        for k in 0..close {
            let (ga, gb) = self.geo.near_pairs[self.close[k]];
            let (ra, rb) = self.pose_pair_centres(ga, gb);
            for ba in ra {
                for bb in rb.clone() {
                    if self.body_pair(ba, bb, clearance, scan) && scan == Scan::First {
                        return true;
                    }
                }
            }
        }
        if scan == Scan::All {
            self.floor(scan);
        }
        for o in 0..self.geo.obstacles.len() {
            let (oc, or) = self.geo.obstacles[o].bound;
            for g in 0..self.geo.groups.len() {
                let reach = or + self.geo.groups[g].bound.1 + clearance;
                if (self.group_c[g] - oc).norm_squared() >= reach * reach {
                    continue;
                }
                for b in self.geo.groups[g].bodies.clone() {
                    if self.obstacle_body(b, o, clearance, scan) && scan == Scan::First {
                        return true;
                    }
                }
            }
        }
        !self.contacts.is_empty()
    }

    /// The bodies below the floor (recorded for `Scan::All`; for
    /// `Scan::First` whether there is one).
    fn floor(&mut self, scan: Scan) -> bool {
        for i in 0..self.geo.floor_groups.len() {
            let g = self.geo.floor_groups[i];
            if self.group_c[g].z - self.geo.groups[g].bound.1 >= -FLOOR_TOLERANCE {
                continue;
            }
            for b in self.geo.groups[g].bodies.clone() {
                if self.floor_body(b, scan) && scan == Scan::First {
                    return true;
                }
            }
        }
        false
    }

    /// The near pairs whose group spheres come within the clearance at the
    /// current pose, into `close[..n]`; returns n. A loop of its own, with
    /// no branch: it runs over every pair (a hundred on arm8), and few
    /// pass.
    fn close_pairs(&mut self) -> usize {
        let (c, reach2, close) = (&self.group_c, &self.geo.near_reach2, &mut self.close);
        let mut n = 0;
        for (p, (&(ga, gb), &r2)) in self.geo.near_pairs.iter().zip(reach2).enumerate() {
            // Squared: most pairs are clear and need no square root.
            close[n] = p;
            n += usize::from((c[gb] - c[ga]).norm_squared() < r2);
        }
        n
    }

    /// Whether bodies `ba` and `bb` collide (recorded for `Scan::All`).
    fn body_pair(&mut self, ba: usize, bb: usize, clearance: f64, scan: Scan) -> bool {
        // Squared, as for groups: most body pairs are clear too.
        let reach = self.geo.bodies[ba].bound.1 + self.geo.bodies[bb].bound.1 + clearance;
        if (self.body_c[bb] - self.body_c[ba]).norm_squared() >= reach * reach {
            return false;
        }
        self.pose_body(ba);
        self.pose_body(bb);
        let (a, b) = (&self.posed[ba], &self.posed[bb]);
        if scan == Scan::First {
            return closer_than(a, b, clearance);
        }
        let s = distance_within(a, b, clearance);
        if s.distance >= clearance {
            return false;
        }
        let c = self.body_contact(Check::Shape, ba, Other::Module(self.member(bb)), &s);
        self.contacts.push(c);
        true
    }

    /// Whether body `b` is below the floor (recorded for `Scan::All`).
    fn floor_body(&mut self, b: usize, scan: Scan) -> bool {
        self.pose_body(b);
        if scan == Scan::First {
            return self.posed[b].min_z() < -FLOOR_TOLERANCE;
        }
        let s = floor_distance(&self.posed[b]);
        if s.distance >= -FLOOR_TOLERANCE {
            return false;
        }
        let c = self.body_contact(Check::Floor, b, Other::Floor, &s);
        self.contacts.push(c);
        true
    }

    /// Whether body `b` meets obstacle `o` (recorded for `Scan::All`).
    fn obstacle_body(&mut self, b: usize, o: usize, clearance: f64, scan: Scan) -> bool {
        let (oc, or) = self.geo.obstacles[o].bound;
        if (self.body_centre(b) - oc).norm() - or - self.geo.bodies[b].bound.1 >= clearance {
            return false;
        }
        self.pose_body(b);
        let (body, obstacle) = (&self.posed[b], &self.geo.obstacles[o].posed);
        if scan == Scan::First {
            return closer_than(body, obstacle, clearance);
        }
        let s = distance_within(body, obstacle, clearance);
        if s.distance >= clearance {
            return false;
        }
        let c = self.body_contact(Check::Obstacle, b, Other::Obstacle(o), &s);
        self.contacts.push(c);
        true
    }

    /// Every checked pair with its exact distance at `q` (for listings and
    /// drawings; slower than [`Checker::check`], allocates).
    pub fn all_distances(&mut self, q: &[f64]) -> Vec<Contact> {
        self.fk(q);
        self.begin();
        self.pose_centres();
        let mut out = Vec::new();
        self.all_centre_distances(&mut out);
        for b in 0..self.geo.bodies.len() {
            self.pose_body(b);
        }
        for p in 0..self.geo.group_pairs.len() {
            let (ga, gb) = self.geo.group_pairs[p];
            for ba in self.geo.groups[ga].bodies.clone() {
                for bb in self.geo.groups[gb].bodies.clone() {
                    let s = distance(&self.posed[ba], &self.posed[bb]);
                    out.push(self.body_contact(Check::Shape, ba, Other::Module(self.member(bb)), &s));
                }
            }
        }
        for &g in &self.geo.floor_groups {
            for b in self.geo.groups[g].bodies.clone() {
                let s = floor_distance(&self.posed[b]);
                out.push(self.body_contact(Check::Floor, b, Other::Floor, &s));
            }
        }
        for (o, obs) in self.geo.obstacles.iter().enumerate() {
            for b in 0..self.geo.bodies.len() {
                let s = distance(&self.posed[b], &obs.posed);
                out.push(self.body_contact(Check::Obstacle, b, Other::Obstacle(o), &s));
            }
        }
        out
    }
}

impl Geometry {
    /// Whether a contact is a collision under this model's limits.
    pub fn is_collision(&self, c: &Contact) -> bool {
        match c.kind {
            Check::Centre => c.distance < self.min_centre_distance,
            Check::Shape | Check::Obstacle => c.distance < self.clearance,
            Check::Floor => c.distance < -FLOOR_TOLERANCE,
        }
    }

    fn side(&self, m: &Member, centre: bool) -> Side {
        let body = if centre {
            let n = self.chain.centres[..m.item].iter().filter(|c| c.module == m.module).count();
            format!("centre {}", n + 1)
        } else {
            self.bodies[m.item].name.clone()
        };
        Side {
            module: Some(m.module),
            type_id: Some(m.type_id),
            name: self.type_name(m.module).to_string(),
            body: Some(body),
        }
    }

    /// A contact with names.
    pub fn record(&self, c: &Contact) -> ContactRecord {
        let centre = c.kind == Check::Centre;
        let b = match &c.b {
            Other::Module(m) => self.side(m, centre),
            Other::Obstacle(o) => Side {
                module: None,
                type_id: None,
                name: self.obstacles.get(*o).map_or("?", |x| x.name.as_str()).to_string(),
                body: None,
            },
            Other::Floor => Side { module: None, type_id: None, name: "floor".into(), body: None },
        };
        let limit = match c.kind {
            Check::Centre => self.min_centre_distance,
            Check::Floor => 0.0,
            _ => self.clearance,
        };
        ContactRecord {
            check: c.kind,
            a: self.side(&c.a, centre),
            b,
            distance_mm: round6(c.distance),
            limit_mm: limit,
            points: c.points.map(|p| p.map(round6)),
            collides: self.is_collision(c),
        }
    }

    /// The named report of contacts found at `q` (internal units).
    pub fn report(&self, q: &[f64], contacts: &[Contact]) -> PoseReport {
        let records: Vec<ContactRecord> = contacts.iter().map(|c| self.record(c)).collect();
        PoseReport {
            joints: self.chain.to_user(q).into_iter().map(round6).collect(),
            collides: records.iter().any(|r| r.collides),
            clearance_mm: self.clearance,
            min_centre_distance_mm: self.min_centre_distance,
            contacts: records,
        }
    }
}

/// `out[k + 1]`: joint k's frame after its motion (x along its axis);
/// `out[0]`: the world. The chain's folded segments make this one product
/// per joint.
#[inline]
pub(crate) fn joint_frames(chain: &Chain, q: &[f64], out: &mut [Iso]) {
    let n = chain.kinds.len();
    debug_assert_eq!(q.len(), n);
    out[0] = Iso::identity();
    let mut t = chain.segs[0];
    for i in 0..n {
        match chain.kinds[i] {
            JointKind::Revolute => {
                let (s, c) = q[i].sin_cos();
                post_rotate_x(&mut t, s, c);
            }
            JointKind::Prismatic => post_translate_x(&mut t, q[i]),
        }
        out[i + 1] = t;
        if i + 1 < n {
            t *= chain.segs[i + 1];
        }
    }
}

fn round6(x: f64) -> f64 {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::example_schemes;

    #[test]
    fn a_catalogue_with_fewer_bodies_than_joints_still_checks() {
        // The joint frames are sized by the joints, not by the bodies.
        let mut catalog = default_catalog();
        catalog.base.bodies.clear();
        for m in &mut catalog.modules {
            m.bodies.clear();
        }
        for scheme in example_schemes() {
            let mut m = Checker::build(&catalog, &scheme).expect("compiles");
            let home = m.chain.home();
            assert!(m.bodies.is_empty());
            let _ = m.check(&home);
            let _ = m.sweep(&home, &m.chain.mid(), 2.0);
        }
    }
}
