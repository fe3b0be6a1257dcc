//! Every realisable scheme of N modules, once each up to equivalence: a
//! depth-first walk over partial chains from the base out. A prefix is
//! kept only when it passes the scheme rules (`scheme::validate`) and its
//! home pose is free (`cell::home`); since adding modules never removes a
//! body or a joint of the prefix, a prefix that fails fails for every
//! scheme grown from it, so the walk cuts it. Only canonical columns are
//! grown ([`super::canon`]), so each arm comes out once, as its canonical
//! matrix. A search (`design`) walks the same tree with its own [`Visit`]
//! and cuts where its bound says so.
//!
//! The subtrees below a fixed depth ([`Space::roots`]) are the unit of
//! work: rayon walks them on every core and `--shard K/N` takes every N-th
//! of them, so shards cover the space exactly once and their output, in
//! root order, does not depend on the number of threads.

use std::ops::RangeInclusive;

use rayon::prelude::*;

use std::sync::Arc;

use crate::catalog::Catalog;
use crate::collision::Geometry;
use crate::kinematics::Chain;
use crate::scheme::validate::MAX_ACTUATED;
use crate::scheme::{ModuleRef, Scheme};

use super::canon::column_canonical;
use super::symmetry::Symmetries;

/// Depth of the subtrees that threads and shards share out.
pub const SPLIT_DEPTH: usize = 3;

/// The most modules an enumeration may ask for.
pub const MAX_MODULES: usize = 16;

/// An impossible request.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpaceError {
    #[error("--modules {0}: a scheme has 1..{MAX_MODULES} modules")]
    Modules(usize),
    #[error("no module types to build from")]
    NoTypes,
    #[error("module type {0} is not in the catalogue (it has {1})")]
    UnknownType(u8, String),
    /// The joint range's own messages leave the range out: the caller
    /// names it as the user wrote it (`--joints 9..20`, `--joints 3`).
    #[error("is empty")]
    EmptyJoints(usize, usize),
    #[error(
        "{modules} modules of types {types} make at least {least} joints, but one bus drives at most {MAX_ACTUATED}"
    )]
    TooManyJoints { modules: usize, types: String, least: usize },
    /// `--joints MIN..MAX` as asked (MAX not clamped to the bus's joints).
    #[error("schemes of {modules} modules of types {types} have {least}..{most} joints")]
    NoJointCount { min: usize, max: usize, modules: usize, types: String, least: usize, most: usize },
}

/// What a walk does at each node.
pub trait Visit {
    /// A realisable, canonical prefix (not yet complete) and its cell;
    /// false cuts every scheme grown from it.
    fn prefix(&mut self, _scheme: &Scheme, _geometry: &Arc<Geometry>) -> bool {
        true
    }
    /// A complete realisable scheme in canonical form.
    fn scheme(&mut self, scheme: Scheme, geometry: Arc<Geometry>);
}

/// How much a walk checked.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Candidate matrices (prefixes and complete) checked.
    pub candidates: u64,
    /// Complete schemes found.
    pub schemes: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.candidates += o.candidates;
        self.schemes += o.schemes;
    }
}

/// The schemes of `modules` modules of some types, with a joint count.
#[derive(Debug, Clone)]
pub struct Space {
    catalog: Catalog,
    sym: Symmetries,
    modules: usize,
    types: Vec<u8>,
    joints: RangeInclusive<usize>,
}

impl Space {
    /// The space of `modules` modules of `types` (all of the catalogue's
    /// when None) with a joint count in `joints` (any the bus drives when
    /// None).
    pub fn new(
        catalog: Catalog,
        modules: usize,
        types: Option<&[u8]>,
        joints: Option<RangeInclusive<usize>>,
    ) -> Result<Space, SpaceError> {
        if modules == 0 || modules > MAX_MODULES {
            return Err(SpaceError::Modules(modules));
        }
        let mut types: Vec<u8> = types.map_or_else(|| catalog.type_ids(), <[u8]>::to_vec);
        types.sort_unstable();
        types.dedup();
        if types.is_empty() {
            return Err(SpaceError::NoTypes);
        }
        for t in &types {
            if catalog.modules.iter().all(|m| m.id != *t) {
                let have = catalog.modules.iter().map(|m| format!("{} ({})", m.id, m.name)).collect::<Vec<_>>();
                return Err(SpaceError::UnknownType(*t, have.join(", ")));
            }
        }
        let names = types.iter().map(u8::to_string).collect::<Vec<_>>().join(",");
        let ty = |t: &u8| catalog.modules.iter().find(|m| m.id == *t).expect("checked");
        // The fewest and most joints a chain of these types can have.
        let passive_later = types.iter().any(|t| ty(t).joint.is_none() && !ty(t).first_only);
        let passive_first = types.iter().any(|t| ty(t).joint.is_none());
        let active_later = types.iter().any(|t| ty(t).joint.is_some() && !ty(t).first_only);
        let active_first = types.iter().any(|t| ty(t).joint.is_some());
        let least = usize::from(!passive_first) + if passive_later { 0 } else { modules - 1 };
        let most = usize::from(active_first) + if active_later { modules - 1 } else { 0 };
        if least > MAX_ACTUATED {
            return Err(SpaceError::TooManyJoints { modules, types: names, least });
        }
        let joints = joints.unwrap_or(0..=MAX_ACTUATED);
        let (lo, hi) = (*joints.start(), *joints.end());
        if lo > hi {
            return Err(SpaceError::EmptyJoints(lo, hi));
        }
        if lo > most || hi < least {
            return Err(SpaceError::NoJointCount { min: lo, max: hi, modules, types: names, least, most });
        }
        let hi = hi.min(MAX_ACTUATED);
        let sym = Symmetries::of(&catalog);
        Ok(Space { catalog, sym, modules, types, joints: lo..=hi })
    }

    pub fn modules(&self) -> usize {
        self.modules
    }

    pub fn catalog(&self) -> &Catalog {
        &self.catalog
    }

    /// The joint counts of the space's arms.
    pub fn joints(&self) -> RangeInclusive<usize> {
        self.joints.clone()
    }

    /// The candidates for the column after `prefix`, in matrix order:
    /// type, then place, then orientation. Only what the catalogue
    /// describes: types of the space (first-only ones first), places of the
    /// parent.
    pub fn next_columns(&self, prefix: &[ModuleRef]) -> Vec<ModuleRef> {
        let parent = match prefix.last() {
            None => &self.catalog.base,
            Some(m) => self.catalog.module(m.kind).expect("a type of the space"),
        };
        let mut places = parent.place_ids();
        places.sort_unstable();
        let mut out = Vec::new();
        for &kind in &self.types {
            let ty = self.catalog.module(kind).expect("a type of the space");
            if ty.first_only && !prefix.is_empty() {
                continue;
            }
            for &place in &places {
                for orientation in 1..=4 {
                    out.push(ModuleRef { kind, place, orientation });
                }
            }
        }
        out
    }

    /// The tool place a scheme ending in `m` gets: place 1, or the last
    /// module's first place when it has none numbered 1.
    fn tool_place(&self, last: &ModuleRef) -> u8 {
        let ty = self.catalog.module(last.kind).expect("a type of the space");
        if ty.place(1).is_some() {
            1
        } else {
            ty.place_ids().into_iter().min().unwrap_or(1)
        }
    }

    /// The scheme of `cols`, unnamed (a name is given to what passes).
    fn scheme_of(&self, cols: &[ModuleRef]) -> Scheme {
        let mut s = Scheme::from_modules(String::new(), cols.to_vec());
        s.tool.place = self.tool_place(cols.last().expect("not empty"));
        s
    }

    /// Whether `cols` passes every rule that needs no geometry and is
    /// canonical, as a prefix or (when `complete`) as a whole scheme, with
    /// the joint counts still reachable: the cheap part of a check.
    pub fn admissible(&self, cols: &[ModuleRef], complete: bool) -> Option<Scheme> {
        let n = cols.len();
        // Columns before the last were checked as inner ones already.
        if n >= 2 && !column_canonical(&self.sym, cols, n - 2, 0) {
            return None;
        }
        if complete && !column_canonical(&self.sym, cols, n - 1, self.tool_place(&cols[n - 1])) {
            return None;
        }
        let joints = cols.iter().filter(|m| self.catalog.module(m.kind).is_some_and(|t| t.joint.is_some())).count();
        if joints > *self.joints.end() || joints + (self.modules - n) < *self.joints.start() {
            return None;
        }
        if complete && !self.joints.contains(&joints) {
            return None;
        }
        let scheme = self.scheme_of(cols);
        crate::scheme::validate::check(&scheme, &self.catalog).is_empty().then_some(scheme)
    }

    /// The scheme and its collision geometry when `cols` is realisable
    /// (the home pose free, the cell's rules) and canonical.
    pub fn check(&self, cols: &[ModuleRef], complete: bool) -> Option<(Scheme, Arc<Geometry>)> {
        let mut scheme = self.admissible(cols, complete)?;
        scheme.name = name(cols);
        let chain = Chain::build(&self.catalog, &scheme).ok()?;
        let geometry = Arc::new(Geometry::unproved(&self.catalog, &scheme, &chain));
        crate::cell::home::is_clean(&geometry).then_some((scheme, geometry))
    }

    /// The arm of `cols` (as many as the space's modules) in its canonical
    /// form, when that is realisable and in the space (its tool where the
    /// space puts it).
    pub fn canonical(&self, cols: &[ModuleRef]) -> Option<(Scheme, Arc<Geometry>)> {
        if cols.len() != self.modules {
            return None;
        }
        let tool = self.tool_place(cols.last()?);
        let (canon, at) = super::canon::canon(&self.sym, cols, tool, super::canon::Level::Same);
        (at == self.tool_place(canon.last()?)).then_some(())?;
        self.check(&canon, true)
    }

    /// Walks the subtree of `prefix` (itself already checked), depth first
    /// in matrix order.
    pub fn walk(&self, prefix: &mut Vec<ModuleRef>, visit: &mut impl Visit, stats: &mut Stats) {
        for c in self.next_columns(prefix) {
            prefix.push(c);
            let complete = prefix.len() == self.modules;
            stats.candidates += 1;
            if let Some((scheme, geometry)) = self.check(prefix, complete) {
                if complete {
                    stats.schemes += 1;
                    visit.scheme(scheme, geometry);
                } else if visit.prefix(&scheme, &geometry) {
                    self.walk(prefix, visit, stats);
                }
            }
            prefix.pop();
        }
    }

    /// The realisable prefixes of depth N - 1 (1..=[`SPLIT_DEPTH`]) in matrix
    /// order: the subtrees threads and shards share out (found on every
    /// core, level by level; the order does not depend on the threads).
    pub fn roots(&self) -> (Vec<Vec<ModuleRef>>, Stats) {
        // Shallower than the schemes, so the roots are cheap next to the
        // subtrees (every shard finds them all).
        let depth = (self.modules - 1).clamp(1, SPLIT_DEPTH);
        let mut stats = Stats::default();
        let mut level: Vec<Vec<ModuleRef>> = vec![Vec::new()];
        for d in 1..=depth {
            let next: Vec<Vec<Vec<ModuleRef>>> = level
                .par_iter()
                .map(|p| {
                    let mut kept = Vec::new();
                    for c in self.next_columns(p) {
                        let mut q = p.clone();
                        q.push(c);
                        if self.check(&q, d == self.modules).is_some() {
                            kept.push(q);
                        }
                    }
                    kept
                })
                .collect();
            stats.candidates += level.iter().map(|p| self.next_columns(p).len() as u64).sum::<u64>();
            level = next.into_iter().flatten().collect();
        }
        (level, stats)
    }

    /// The schemes of one root subtree, in matrix order.
    pub fn subtree(&self, root: &[ModuleRef]) -> (Vec<Scheme>, Stats) {
        struct Collect(Vec<Scheme>);
        impl Visit for Collect {
            fn scheme(&mut self, scheme: Scheme, _: Arc<Geometry>) {
                self.0.push(scheme);
            }
        }
        let mut stats = Stats::default();
        if root.len() == self.modules {
            // A root of a whole scheme is one (its check was counted).
            let (scheme, _) = self.check(root, true).expect("roots are checked");
            stats.schemes = 1;
            return (vec![scheme], stats);
        }
        let mut c = Collect(Vec::new());
        self.walk(&mut root.to_vec(), &mut c, &mut stats);
        (c.0, stats)
    }

    /// Walks `roots` on every core, handing the schemes to `emit` in root
    /// order (a batch of subtrees at a time, so output streams).
    pub fn par_schemes(&self, roots: &[Vec<ModuleRef>], mut emit: impl FnMut(usize, Vec<Scheme>)) -> Stats {
        let batch = (rayon::current_num_threads() * 4).max(1);
        let mut stats = Stats::default();
        let mut done = 0;
        for chunk in roots.chunks(batch) {
            let results: Vec<(Vec<Scheme>, Stats)> = chunk.par_iter().map(|r| self.subtree(r)).collect();
            for (schemes, s) in results {
                stats += s;
                done += 1;
                emit(done, schemes);
            }
        }
        stats
    }
}

/// A name that says the matrix, column by column, e.g. `m-111-212`; the
/// same in every shard.
pub fn name(cols: &[ModuleRef]) -> String {
    let c: Vec<String> = cols.iter().map(|m| format!("{}{}{}", m.kind, m.place, m.orientation)).collect();
    format!("m-{}", c.join("-"))
}

/// Which roots shard `k` of `n` (1-based) takes: every n-th from the k-th.
pub fn shard<T: Clone>(roots: &[T], k: usize, n: usize) -> Vec<T> {
    roots.iter().skip(k - 1).step_by(n).cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;

    #[test]
    fn a_visit_cuts_subtrees_as_a_search_would() {
        // A bound that refuses every prefix on the linear module: none of
        // its schemes come out, every other one still does.
        struct NoLinear(Vec<Scheme>);
        impl Visit for NoLinear {
            fn prefix(&mut self, scheme: &Scheme, _: &Arc<Geometry>) -> bool {
                scheme.modules[0].kind != 3
            }
            fn scheme(&mut self, scheme: Scheme, _: Arc<Geometry>) {
                self.0.push(scheme);
            }
        }
        let space = Space::new(default_catalog(), 2, None, None).unwrap();
        let mut v = NoLinear(Vec::new());
        let mut stats = Stats::default();
        space.walk(&mut Vec::new(), &mut v, &mut stats);
        let (roots, _) = space.roots();
        let all: Vec<Scheme> = roots.iter().flat_map(|r| space.subtree(r).0).collect();
        let kept: Vec<&Scheme> = all.iter().filter(|s| s.modules[0].kind != 3).collect();
        assert!(kept.len() < all.len());
        assert_eq!(v.0.iter().collect::<Vec<_>>(), kept);
    }

    #[test]
    fn impossible_requests_are_refused() {
        let c = default_catalog();
        assert_eq!(Space::new(c.clone(), 0, None, None).unwrap_err(), SpaceError::Modules(0));
        assert_eq!(Space::new(c.clone(), 2, Some(&[]), None).unwrap_err(), SpaceError::NoTypes);
        assert!(matches!(Space::new(c.clone(), 9, Some(&[1]), None), Err(SpaceError::TooManyJoints { least: 9, .. })));
        assert!(Space::new(c.clone(), 9, Some(&[1, 2]), None).is_ok());
        assert!(matches!(Space::new(c.clone(), 2, Some(&[7]), None), Err(SpaceError::UnknownType(7, _))));
        assert!(matches!(Space::new(c, 2, Some(&[2]), Some(1..=2)), Err(SpaceError::NoJointCount { .. })));
    }
}
