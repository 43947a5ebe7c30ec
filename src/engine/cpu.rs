//! The `cpu` backend: pair tables on their sub-grids (`pairs`), sphere-tree queries
//! (`query`), all cores (rayon). Exact over the sample points (thesis Eq. 2.16).

use rayon::prelude::*;

use super::capsule::{self, Capsule};
use super::pairs::{embed_offsets, PairJob};
use super::query::{self, Contact, BAND_MM};
use super::sphere_tree::SphereTree;
use super::{PairTable, CODE_BAND, CODE_COLLIDE, CODE_DEEP};
use crate::math::{DIso, Iso, Vec3A};
use crate::scene::Scene;

/// Per-scene data shared by all pair evaluations.
///
/// Everything here lives in a *shifted* world whose origin is the centre of the scene's
/// bounding box (`origin`): distances do not change under a translation, but f32 rounding
/// scales with coordinate magnitude, so a cell exported in plant coordinates (parts metres
/// from the CAD origin) keeps the precision of one modelled at the origin (issue 9).
pub struct Prepared {
    pub trees: Vec<SphereTree>,
    pub capsules: Vec<Capsule>,
    /// Per body, capsules of the parts of its cloud ([`super::capsule::parts`]).
    pub parts: Vec<Vec<Capsule>>,
    /// Per joint, the rotation `R(θ)` for every grid value (f64), conjugated by the shift:
    /// `Tr(−origin) · R(θ) · Tr(origin)`, so chains compose as before.
    pub tables: Vec<Vec<DIso>>,
    /// World point that became the origin [mm].
    pub origin: crate::math::DVec3,
    /// Per body, [`super::block::reaches`], computed when first asked (a body is in many
    /// pairs: the arm's 50 pair tables asked 100 times; with `next_to_last`, half of the
    /// arm's 24 ms of pair setup at 2.5°).
    pub(crate) reaches: Vec<std::sync::OnceLock<Vec<(usize, f64)>>>,
    /// [`super::block::next_to_last`]'s weights per (body, joint `i`, joint `k`), before the
    /// pair's clamp: computed when first asked, as `reaches`.
    pub(crate) next_to_last: std::sync::Mutex<NextToLastCache>,
}

/// See [`Prepared::next_to_last`].
pub(crate) type NextToLastCache =
    std::collections::HashMap<(usize, usize, usize), std::sync::Arc<Vec<f64>>>;

/// Chains of fewer configurations are always tabulated pose by pose ([`Poses`]): their
/// table stays in the cache.
const ROW_POSES_MIN: usize = 4096;

/// A chain's f32 poses over its sub-grid (row-major over its joints), as
/// [`Prepared::chain_poses`] composes them: in f64 root first, rounded once.
pub enum Poses {
    /// Every pose, tabulated.
    Table(Vec<Iso>),
    /// Each row's f64 product of all but the last joint, and the last joint's table: a pose
    /// is `to_f32(rows[i / n] · run[i % n])`, the same operations as `chain_poses`, so the
    /// same bits, formed when asked. The block stage asks for a few scattered poses of a
    /// large chain (a 7-axis arm's 3-axis chain at 2.5°: 743 337 poses, 48 MB of f32): their
    /// loads missed the cache, and were 77 % of `PairEval::pose_ab`'s time (`perf annotate`),
    /// more than the product; at 1° the table was 728 MB and composing it 0.3–0.4 s a build.
    Rows { rows: Vec<DIso>, run: Vec<DIso> },
}

impl Poses {
    pub fn len(&self) -> usize {
        match self {
            Poses::Table(t) => t.len(),
            Poses::Rows { rows, run } => rows.len() * run.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every pose, in order (rows in parallel).
    pub fn to_vec(&self) -> Vec<Iso> {
        match self {
            Poses::Table(t) => t.clone(),
            Poses::Rows { rows, run } => {
                let mut out = vec![Iso::IDENTITY; self.len()];
                out.par_chunks_mut(run.len().max(1))
                    .zip(rows.par_iter())
                    .for_each(|(row, t)| {
                        for (o, m) in row.iter_mut().zip(run) {
                            *o = to_f32(&(*t * *m));
                        }
                    });
                out
            }
        }
    }

    /// Pose `i`.
    #[inline]
    pub fn get(&self, i: usize) -> Iso {
        match self {
            Poses::Table(t) => t[i],
            Poses::Rows { rows, run } => {
                let n = run.len();
                to_f32(&(rows[i / n] * run[i % n]))
            }
        }
    }
}

impl Prepared {
    pub fn new(scene: &Scene) -> Prepared {
        Self::with_leaf(scene, super::sphere_tree::LEAF_OCCUPANCY)
    }

    /// For a build with or without clearance: trees with the leaves that build's queries
    /// measured fastest with ([`super::sphere_tree::LEAF_SIZE`]). Results never depend on it.
    pub fn for_build(scene: &Scene, clearance: bool) -> Prepared {
        use super::sphere_tree::{LEAF_OCCUPANCY, LEAF_SIZE};
        Self::with_leaf(scene, if clearance { LEAF_SIZE } else { LEAF_OCCUPANCY })
    }

    /// With sphere-tree leaves of at most `leaf` points (the GPU backend uses its own size).
    pub fn with_leaf(scene: &Scene, leaf: usize) -> Prepared {
        let origin = scene_centre(scene);
        let shifted: Vec<Vec<crate::math::Vec3>> = scene
            .bodies
            .par_iter()
            .map(|b| {
                b.points
                    .iter()
                    .map(|p| (p.as_dvec3() - origin).as_vec3())
                    .collect()
            })
            .collect();
        let (to, back) = (
            DIso::from_translation(-origin),
            DIso::from_translation(origin),
        );
        let trees: Vec<SphereTree> = shifted
            .par_iter()
            .map(|p| SphereTree::build_with_leaf(p, leaf))
            .collect();
        Prepared {
            parts: trees.iter().map(super::capsule::parts).collect(),
            trees,
            capsules: shifted.iter().map(|p| Capsule::fit(p)).collect(),
            tables: scene
                .joints
                .iter()
                .map(|j| j.table_f64().iter().map(|r| to * *r * back).collect())
                .collect(),
            origin,
            reaches: scene.bodies.iter().map(|_| Default::default()).collect(),
            next_to_last: Default::default(),
        }
    }

    /// The poses of chain `chain` for a pair whose other chain has `reuse` poses (each of
    /// this chain's poses is used that often, [`TABULATE_REUSE`]): tabulated, unless the
    /// chain is large ([`ROW_POSES_MIN`]) and its poses are used only a few times each, then
    /// per row ([`Poses::Rows`]).
    pub fn poses(&self, scene: &Scene, chain: &[usize], reuse: usize) -> Poses {
        let rows = self.row_poses(scene, chain);
        match rows.len() >= ROW_POSES_MIN && reuse < TABULATE_REUSE {
            true => rows,
            false => Poses::Table(rows.to_vec()),
        }
    }

    /// Poses of a chain over its own sub-grid (row-major over the chain's joints), composed
    /// in f64 root first, stored f32 ([`Poses::to_vec`] of [`Prepared::row_poses`]).
    pub fn chain_poses(&self, scene: &Scene, chain: &[usize]) -> Vec<Iso> {
        self.row_poses(scene, chain).to_vec()
    }

    /// A chain's poses as [`Poses::Rows`]: each row's product of all but the last joint
    /// composed once (the same products in the same order as one configuration at a time,
    /// so the same bits), rows in parallel. No joints: the identity, one row of one.
    pub fn row_poses(&self, scene: &Scene, chain: &[usize]) -> Poses {
        let Some((&last, outer)) = chain.split_last() else {
            return Poses::Rows {
                rows: vec![DIso::IDENTITY],
                run: vec![DIso::IDENTITY],
            };
        };
        let g = super::pairs::sub_grid(scene, chain);
        let run = self.tables[last].clone();
        let rows = (0..g.len().checked_div(run.len()).unwrap_or(0))
            .into_par_iter()
            .map(|r| {
                let idx = g.unindex(r * run.len());
                let mut t = DIso::IDENTITY;
                for (k, &j) in outer.iter().enumerate() {
                    t *= self.tables[j][idx[k]];
                }
                t
            })
            .collect();
        Poses::Rows { rows, run }
    }
}

/// Centre of the bounding box of every body's points (f64), the shifted world's origin.
fn scene_centre(scene: &Scene) -> crate::math::DVec3 {
    use crate::math::DVec3;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for b in &scene.bodies {
        for p in &b.points {
            lo = lo.min(p.as_dvec3());
            hi = hi.max(p.as_dvec3());
        }
    }
    if lo.is_finite() && hi.is_finite() {
        (lo + hi) * 0.5
    } else {
        DVec3::ZERO
    }
}

pub fn to_f32(t: &DIso) -> Iso {
    Iso::from_mat3_translation(t.matrix3.as_mat3(), t.translation.as_vec3())
}

/// `query` run without the witness in `hint` (occupancy, after [`PairEval::hit_first`] found
/// it misses at this very pose: the threshold query's first test would only repeat that). A
/// witness the query finds replaces it; else it stays for the next configuration. Same result:
/// a witness only ever ends a query early with the hit it proves.
#[inline]
fn without_witness(
    hint: &mut query::Hint,
    query: impl FnOnce(&mut query::Hint) -> (u8, f32),
) -> (u8, f32) {
    let mut h = query::NO_HINT;
    let r = query(&mut h);
    if h != query::NO_HINT {
        *hint = h;
    }
    r
}

/// Classify one relative pose: code bits and clearance.
#[inline]
#[allow(clippy::too_many_arguments)]
fn classify(
    ta: &SphereTree,
    tb: &SphereTree,
    t: &Iso,
    slack: f32,
    thr: f32,
    cap: Option<f32>,
    hint: &mut query::Hint,
    cut: Option<&mut query::Cut>,
) -> (u8, f32) {
    match cap {
        None => match query::threshold(ta, tb, t, slack, thr, hint) {
            Contact::Free => (0, f32::INFINITY),
            Contact::Near(d) => (if d <= thr { CODE_COLLIDE } else { 0 } | CODE_BAND, d),
            Contact::Hit => (CODE_COLLIDE | CODE_DEEP, 0.0),
        },
        Some(cap) => {
            let cap = cap.max(thr + 2.0 * BAND_MM);
            let d = match cut {
                Some(cut) => query::min_distance_cut(ta, tb, t, slack, cap, hint, cut),
                None => query::min_distance(ta, tb, t, slack, cap, hint),
            };
            (code_of_distance(d, thr), d.min(cap))
        }
    }
}

/// Code bits of an exact minimum distance against threshold `thr`.
#[inline]
pub fn code_of_distance(d: f32, thr: f32) -> u8 {
    let mut c = 0;
    if d <= thr {
        c |= CODE_COLLIDE;
    }
    if (d - thr).abs() <= BAND_MM {
        c |= CODE_BAND;
    } else if d < thr {
        c |= CODE_DEEP;
    }
    c
}

/// Evaluate one pair over its sub-grid with configuration blocks ([`super::block`]): the
/// same codes and clearance as [`eval_pair_per_config`] outside the band.
pub fn eval_pair(scene: &Scene, prep: &Prepared, job: &PairJob, cap: Option<f32>) -> PairTable {
    super::block::eval_pair(scene, prep, job, cap, &indicatif::ProgressBar::hidden()).0
}

/// One pair, every configuration queried on its own (the path before issue 19; the
/// benchmarks' baseline and the tests' oracle for the block stage).
pub fn eval_pair_per_config(
    scene: &Scene,
    prep: &Prepared,
    job: &PairJob,
    cap: Option<f32>,
) -> PairTable {
    eval_pair_progress(scene, prep, job, cap, &indicatif::ProgressBar::hidden())
}

/// A chain's per-pose bounds (world root centres and capsule ends, B's inverse poses) are
/// tabulated when the other chain has at least this many poses ([`Chains::Disjoint`]).
pub const TABULATE_REUSE: usize = 8;

/// Bytes [`Prepared::poses`] holds for a chain of `n` poses, the last joint's `last` of them,
/// whose pair's other chain has `other` poses (the memory estimate, `engine::memory_needed_for`):
/// the rows' f64 products and the last joint's table (96 B each), and unless the chain is
/// kept per row ([`Poses::Rows`]) its f32 table (64 B a pose) beside them while it is formed.
pub fn pose_bytes(n: f64, other: f64, last: f64) -> f64 {
    let rows = 96.0 * (n / last.max(1.0) + last);
    match n >= ROW_POSES_MIN as f64 && other < TABULATE_REUSE as f64 {
        true => rows,
        false => rows + 64.0 * n,
    }
}

/// Everything the per-configuration query of one pair needs, addressed by the pair table's
/// multi-index (its axes are `job.joints`). Shared by the per-configuration path and by the
/// block stage, so both query a configuration with the same f32 operations.
pub struct PairEval<'a> {
    pub ta: &'a SphereTree,
    pub tb: &'a SphereTree,
    pub parts_a: &'a [Capsule],
    pub parts_b: &'a [Capsule],
    pub thr: f32,
    pub cap: Option<f32>,
    /// Cull radius: beyond it the pair is free and saturated.
    pub reach: f32,
    pub chains: Chains,
}

/// How a configuration's relative pose is formed.
#[allow(clippy::large_enum_variant)] // one per pair evaluation
pub enum Chains {
    /// The chains less the joints they share (`pairs::own_chains`, so no joint in common):
    /// f32 poses of each chain over its own sub-grid ([`Poses`]: tabulated, or per row where
    /// the chain is large and the other chain small), composed per configuration as `B⁻¹·A`
    /// (root spheres and capsules moved once per chain pose).
    Disjoint {
        pa: Poses,
        pb: Poses,
        /// B's inverse poses, and each chain's world root centres and capsule ends per pose,
        /// tabulated where the other chain has at least [`TABULATE_REUSE`] poses (each is then
        /// used that often); else empty, and formed per configuration from the pose by the
        /// same f32 operations, so the same values (a 3-axis arm over a table at 1°: 11.4 M
        /// poses, each used once at most, 1.1 GB of tables a pair, built 25 times a build).
        pb_inv: Vec<Iso>,
        wa: Vec<Vec3A>,
        wb: Vec<Vec3A>,
        sa: Vec<(Vec3A, Vec3A)>,
        sb: Vec<(Vec3A, Vec3A)>,
        /// The root centres and capsules those are formed from.
        ca: Vec3A,
        cb: Vec3A,
        cap_a: Capsule,
        cap_b: Capsule,
        ra: f32,
        rb: f32,
        /// Per table axis, its stride in A's (B's) chain sub-grid, 0 when not on that chain.
        stride_a: Vec<usize>,
        stride_b: Vec<usize>,
    },
    /// [`PairEval::composed`]: both chains' poses (less the joints they share) composed in
    /// f64 per configuration, rounded once; nothing is held per chain configuration.
    Composed {
        tables_a: Vec<Vec<DIso>>,
        tables_b: Vec<Vec<DIso>>,
        /// Per joint of A's (B's) chain, root first, its table axis.
        pos_a: Vec<usize>,
        pos_b: Vec<usize>,
    },
}

impl<'a> PairEval<'a> {
    pub fn new(scene: &Scene, prep: &'a Prepared, job: &PairJob, cap: Option<f32>) -> Self {
        Self::with_poses(scene, prep, job, cap, true)
    }

    /// Like [`PairEval::new`], but always composing each configuration's poses on the fly
    /// ([`Chains::Composed`]), never tabulating a chain's poses over its whole sub-grid: for
    /// sub-grids far too large to hold (the collision matrix's full joint ranges, where only
    /// a few configurations are ever queried).
    pub fn composed(scene: &Scene, prep: &'a Prepared, job: &PairJob, cap: Option<f32>) -> Self {
        Self::with_poses(scene, prep, job, cap, false)
    }

    fn with_poses(
        scene: &Scene,
        prep: &'a Prepared,
        job: &PairJob,
        cap: Option<f32>,
        tabulate: bool,
    ) -> Self {
        // The joints both chains share move both bodies alike: the relative pose is formed
        // from the rest (`pairs::own_chains`), which are disjoint.
        let (ca, cb) = super::pairs::own_chains(scene, job.a, job.b);
        let (ta, tb) = (&prep.trees[job.a], &prep.trees[job.b]);
        let thr = job.thr;
        let reach = cap.map_or(thr + BAND_MM, |c| c.max(thr + 2.0 * BAND_MM));
        let chains = if tabulate {
            let n = |c: &[usize]| super::pairs::sub_grid(scene, c).len();
            let (pa, pb) = (
                prep.poses(scene, &ca, n(&cb)),
                prep.poses(scene, &cb, n(&ca)),
            );
            let (tab_a, tab_b) = (pb.len() >= TABULATE_REUSE, pa.len() >= TABULATE_REUSE);
            let pb_inv: Vec<Iso> = match tab_b {
                true => (0..pb.len())
                    .into_par_iter()
                    .map(|i| pb.get(i).inverse())
                    .collect(),
                false => Vec::new(),
            };
            let (c_a, c_b): (Vec3A, Vec3A) = (ta.root().center().into(), tb.root().center().into());
            let centres = |p: &Poses, c: Vec3A, tab: bool| match tab {
                true => (0..p.len())
                    .into_par_iter()
                    .map(|i| p.get(i).transform_point3a(c))
                    .collect(),
                false => Vec::new(),
            };
            let (wa, wb) = (centres(&pa, c_a, tab_a), centres(&pb, c_b, tab_b));
            let (cap_a, cap_b) = (prep.capsules[job.a], prep.capsules[job.b]);
            let ends = |p: &Poses, cap: &Capsule, tab: bool| match tab {
                true => (0..p.len())
                    .into_par_iter()
                    .map(|i| cap.transformed(&p.get(i)))
                    .collect(),
                false => Vec::new(),
            };
            let (sa, sb) = (ends(&pa, &cap_a, tab_a), ends(&pb, &cap_b, tab_b));
            let stride_in = |chain: &[usize]| -> Vec<usize> {
                let g = super::pairs::sub_grid(scene, chain);
                job.joints
                    .iter()
                    .map(|j| chain.iter().position(|x| x == j).map_or(0, |k| g.stride(k)))
                    .collect()
            };
            Chains::Disjoint {
                pa,
                pb,
                pb_inv,
                wa,
                wb,
                sa,
                sb,
                ca: c_a,
                cb: c_b,
                cap_a,
                cap_b,
                ra: ta.root().radius,
                rb: tb.root().radius,
                stride_a: stride_in(&ca),
                stride_b: stride_in(&cb),
            }
        } else {
            let pos = |chain: &[usize]| -> Vec<usize> {
                chain
                    .iter()
                    .map(|j| job.joints.iter().position(|x| x == j).expect("chain joint"))
                    .collect()
            };
            let tables = |chain: &[usize]| chain.iter().map(|&j| prep.tables[j].clone()).collect();
            Chains::Composed {
                tables_a: tables(&ca),
                tables_b: tables(&cb),
                pos_a: pos(&ca),
                pos_b: pos(&cb),
            }
        };
        PairEval {
            ta,
            tb,
            parts_a: &prep.parts[job.a],
            parts_b: &prep.parts[job.b],
            thr,
            cap,
            reach,
            chains,
        }
    }

    /// Chain configuration indices `(ia, ib)` of a table multi-index (disjoint chains).
    #[inline]
    fn chain_indices(stride_a: &[usize], stride_b: &[usize], idx: &[usize]) -> (usize, usize) {
        let (mut ia, mut ib) = (0, 0);
        for k in 0..idx.len() {
            ia += idx[k] * stride_a[k];
            ib += idx[k] * stride_b[k];
        }
        (ia, ib)
    }

    /// Relative pose `B⁻¹·A` composed at a configuration ([`Chains::Composed`]), and its
    /// rounding slack.
    fn composed_pose(
        tables_a: &[Vec<DIso>],
        tables_b: &[Vec<DIso>],
        pos_a: &[usize],
        pos_b: &[usize],
        idx: &[usize],
    ) -> (Iso, f32) {
        let pose = |tables: &[Vec<DIso>], pos: &[usize]| {
            let mut t = DIso::IDENTITY;
            for (tab, &k) in tables.iter().zip(pos) {
                t *= tab[idx[k]];
            }
            t
        };
        let t = to_f32(&(pose(tables_b, pos_b).inverse() * pose(tables_a, pos_a)));
        (t, query::pose_slack(t.translation, Vec3A::ZERO))
    }

    /// The relative pose `B⁻¹·A` of disjoint chains' configurations `ia`, `ib` and its
    /// rounding slack, or `None` when root spheres, capsules or part capsules prove every pair
    /// farther than `level` (cheapest first).
    #[inline]
    fn pose_ab(&self, ia: usize, ib: usize, level: f32) -> Option<(Iso, f32)> {
        let Chains::Disjoint {
            pa,
            pb,
            pb_inv,
            wa,
            wb,
            sa,
            sb,
            ca,
            cb,
            cap_a,
            cap_b,
            ra,
            rb,
            ..
        } = &self.chains
        else {
            unreachable!("pose_ab on composed chains")
        };
        let (ta, tb) = (&pa.get(ia), &pb.get(ib));
        let w = |tab: &[Vec3A], i: usize, t: &Iso, c: Vec3A| match tab.get(i) {
            Some(&x) => x,
            None => t.transform_point3a(c),
        };
        if capsule::sphere_lower_bound(w(wa, ia, ta, *ca), *ra, w(wb, ib, tb, *cb), *rb) > level {
            return None;
        }
        let s = |tab: &[(Vec3A, Vec3A)], i: usize, t: &Iso, cap: &Capsule| match tab.get(i) {
            Some(&x) => x,
            None => cap.transformed(t),
        };
        if capsule::lower_bound(
            s(sa, ia, ta, cap_a),
            cap_a.radius,
            s(sb, ib, tb, cap_b),
            cap_b.radius,
        ) > level
        {
            return None;
        }
        let (t, slack) = Self::relative(pb_inv, ib, ta, tb);
        // The root pair's sphere-to-box bound (`query::node_bound`, as the threshold walk's
        // first test) before the part capsules: a flat body's (a table's) capsules are as wide
        // as it, its box is not.
        if query::node_bound(&t, self.ta, self.tb, 0, 0, slack) > level {
            return None;
        }
        if capsule::parts_beyond(self.parts_a, self.parts_b, &t, slack, level) {
            return None;
        }
        Some((t, slack))
    }

    /// `B⁻¹·A` from chain poses `ta` (A's) and `tb` (B's, configuration `ib`: its inverse is
    /// tabulated in `pb_inv` or formed here), and its rounding slack.
    #[inline]
    fn relative(pb_inv: &[Iso], ib: usize, ta: &Iso, tb: &Iso) -> (Iso, f32) {
        let inv = pb_inv.get(ib).copied().unwrap_or_else(|| tb.inverse());
        (
            inv * *ta,
            query::pose_slack(ta.translation, inv.translation),
        )
    }

    /// The relative pose `B⁻¹·A` at `idx` and its rounding slack, no bound tested: the same
    /// values as [`Self::pose_unless_beyond`]'s.
    fn pose_at(&self, idx: &[usize]) -> (Iso, f32) {
        match &self.chains {
            Chains::Disjoint {
                pa,
                pb,
                pb_inv,
                stride_a,
                stride_b,
                ..
            } => {
                let (ia, ib) = Self::chain_indices(stride_a, stride_b, idx);
                Self::relative(pb_inv, ib, &pa.get(ia), &pb.get(ib))
            }
            Chains::Composed {
                tables_a,
                tables_b,
                pos_a,
                pos_b,
            } => Self::composed_pose(tables_a, tables_b, pos_a, pos_b, idx),
        }
    }

    /// Occupancy, after a neighbour's hit (its witness leaf pair in `hint`): that leaf pair is
    /// checked at the pose before any bound. A point pair closer than `thr − band` is a hit
    /// whatever the bounds say (they bound every point pair from below, this one's too: no
    /// bound can exceed `thr + band` there), so this returns the code and clearance
    /// [`Self::eval_from`] does, and skips the root, capsule, box and part-capsule bounds
    /// that a configuration inside a C-obstacle always fails (the part capsules alone were
    /// 27 % of W6's 0.5° shard 10/40, `perf`). `None`: no hit there, or a clearance build
    /// (its query needs the minimum).
    #[inline]
    fn hit_first(&self, t: &Iso, slack: f32, hint: &query::Hint) -> Option<(u8, f32)> {
        (self.cap.is_none() && query::hint_hits(self.ta, self.tb, t, slack, self.thr, hint))
            .then_some((CODE_COLLIDE | CODE_DEEP, 0.0))
    }

    /// [`Self::eval_from`] at a configuration whose neighbour just before was a hit: see
    /// [`Self::hit_first`]; the same result.
    pub fn eval_after_hit(
        &self,
        idx: &[usize],
        hint: &mut query::Hint,
        cut: Option<&mut query::Cut>,
    ) -> (u8, f32) {
        if self.cap.is_none() {
            let (t, slack) = self.pose_at(idx);
            if let Some(r) = self.hit_first(&t, slack, hint) {
                return r;
            }
            return without_witness(hint, |h| self.eval_from(idx, h, cut));
        }
        self.eval_from(idx, hint, cut)
    }

    /// Code and clearance of one configuration of disjoint chains (`ia`, `ib`): root spheres,
    /// then capsules, part capsules, then the trees — the per-configuration path. A clearance
    /// query starts from `cut` (see [`query::Cut`]). `after_hit`: the configuration just
    /// before was a hit, whose witness is checked first ([`Self::hit_first`]; same result).
    #[inline]
    pub fn eval_ab(
        &self,
        ia: usize,
        ib: usize,
        hint: &mut query::Hint,
        cut: &mut query::Cut,
        after_hit: bool,
    ) -> (u8, f32) {
        if let (true, None, Chains::Disjoint { pa, pb, pb_inv, .. }) =
            (after_hit, self.cap, &self.chains)
        {
            let (t, slack) = Self::relative(pb_inv, ib, &pa.get(ia), &pb.get(ib));
            if let Some(r) = self.hit_first(&t, slack, hint) {
                return r;
            }
            return without_witness(hint, |h| self.eval_ab(ia, ib, h, cut, false));
        }
        match self.pose_ab(ia, ib, self.reach) {
            None => (0, self.cap.unwrap_or(f32::INFINITY)),
            Some((t, slack)) => classify(
                self.ta,
                self.tb,
                &t,
                slack,
                self.thr,
                self.cap,
                hint,
                Some(cut),
            ),
        }
    }

    /// Code and clearance (saturated at the cap) of the configuration at table multi-index
    /// `idx`: the per-configuration path (bounds first, then the trees).
    pub fn eval(&self, idx: &[usize], hint: &mut query::Hint) -> (u8, f32) {
        self.eval_from(idx, hint, None)
    }

    /// [`Self::eval`], a clearance query started from `cut` (see [`query::Cut`]) when given
    /// (occupancy queries ignore it: started from a cut they measured no faster, W1 0.33 s
    /// against 0.30 s).
    pub fn eval_from(
        &self,
        idx: &[usize],
        hint: &mut query::Hint,
        cut: Option<&mut query::Cut>,
    ) -> (u8, f32) {
        match self.pose_unless_beyond(idx, self.reach) {
            None => (0, self.cap.unwrap_or(f32::INFINITY)),
            Some((t, slack)) => {
                let (c, d) = classify(self.ta, self.tb, &t, slack, self.thr, self.cap, hint, cut);
                (c, self.cap.map_or(d, |cp| d.min(cp)))
            }
        }
    }

    /// [`Self::eval_from`] in a clearance build where an earlier pair's table bounds the
    /// full-grid clearance at `idx` by `below` ([`super::known`]): the distance is proven only
    /// up to `level = max(min(cap, below), thr + 2·band)`. Below `level` the value is
    /// `eval_from`'s (the minimum over the same point pairs); at or above it, some value in
    /// `level ..= cap`, which the fold's minimum with that table makes no difference to. The
    /// code is `eval_from`'s: `level` clears the band. Occupancy: `eval_from`.
    pub fn eval_below(
        &self,
        idx: &[usize],
        below: f32,
        hint: &mut query::Hint,
        cut: &mut query::Cut,
    ) -> (u8, f32) {
        let level = below.max(self.thr + 2.0 * BAND_MM);
        match self.cap {
            Some(cap) if level < self.reach => match self.pose_unless_beyond(idx, level) {
                None => (0, cap),
                Some((t, slack)) => {
                    let (c, d) = classify(
                        self.ta,
                        self.tb,
                        &t,
                        slack,
                        self.thr,
                        Some(level),
                        hint,
                        Some(cut),
                    );
                    (c, d.min(cap))
                }
            },
            _ => self.eval_from(idx, hint, Some(cut)),
        }
    }

    /// The relative pose `B⁻¹·A` at `idx` and its rounding slack, or `None` when the root
    /// spheres or capsules (tabulated chains) or the root nodes (composed ones), then the part
    /// capsules, already prove every pair farther than `level`.
    fn pose_unless_beyond(&self, idx: &[usize], level: f32) -> Option<(Iso, f32)> {
        match &self.chains {
            Chains::Disjoint {
                stride_a, stride_b, ..
            } => {
                let (ia, ib) = Self::chain_indices(stride_a, stride_b, idx);
                self.pose_ab(ia, ib, level)
            }
            Chains::Composed {
                tables_a,
                tables_b,
                pos_a,
                pos_b,
            } => {
                let (t, slack) = Self::composed_pose(tables_a, tables_b, pos_a, pos_b, idx);
                let lb = query::node_bound(&t, self.ta, self.tb, 0, 0, slack);
                (lb <= level
                    && !capsule::parts_beyond(self.parts_a, self.parts_b, &t, slack, level))
                .then_some((t, slack))
            }
        }
    }

    /// True when root spheres, capsules or part capsules alone prove every sample pair at
    /// `idx` farther than `level` (cheap: no tree is walked).
    pub fn beyond_by_bounds(&self, idx: &[usize], level: f32) -> bool {
        self.pose_unless_beyond(idx, level).is_none()
    }

    /// True when every sample pair at `idx` is proven farther than `level + BAND_MM` (bounds,
    /// then the threshold query).
    pub fn beyond(&self, idx: &[usize], level: f32, hint: &mut query::Hint) -> bool {
        match self.pose_unless_beyond(idx, level) {
            None => true,
            Some((t, slack)) => {
                query::threshold(self.ta, self.tb, &t, slack, level, hint) == Contact::Free
            }
        }
    }

    /// True when some sample pair at `idx` is proven closer than `level − BAND_MM` (the
    /// threshold query; `level ≤ BAND_MM` never).
    pub fn within(&self, idx: &[usize], level: f32, hint: &mut query::Hint) -> bool {
        if level <= BAND_MM {
            return false;
        }
        match self.pose_unless_beyond(idx, level) {
            None => false,
            Some((t, slack)) => {
                query::threshold(self.ta, self.tb, &t, slack, level, hint) == Contact::Hit
            }
        }
    }
}

/// [`eval_pair_per_config`], advancing `progress` by the configurations done.
pub fn eval_pair_progress(
    scene: &Scene,
    prep: &Prepared,
    job: &PairJob,
    cap: Option<f32>,
    progress: &indicatif::ProgressBar,
) -> PairTable {
    let ev = PairEval::new(scene, prep, job, cap);
    let n = job.grid(scene).len();
    let mut codes = vec![0u8; n];
    let mut clr = cap.map(|c| vec![c; n]);
    // Row by row where the table is A's chain by B's (its joints those the chains do not
    // share, as `pairs::jobs` makes them); a table that also has shared joints as axes (a
    // job made by hand) one configuration at a time below: the shared axes change nothing.
    let own = job.joints == job.own_joints(scene);
    match &ev.chains {
        Chains::Disjoint { pa, pb, .. } if own => {
            let (ca, cb) = super::pairs::own_chains(scene, job.a, job.b);
            let off_a = embed_offsets(scene, &ca, &job.joints);
            let off_b = embed_offsets(scene, &cb, &job.joints);
            let nb = pb.len();
            let eval_row = |ia: usize, out_c: &mut [u8], mut out_d: Option<&mut [f32]>| {
                let mut hint = query::NO_HINT;
                let mut cut = query::Cut::default();
                let mut hit = false;
                for ib in 0..nb {
                    // A fresh cut every leaf block's worth of neighbours, as the block stage.
                    if ib % super::block::LEAF_CONFIGS == 0 {
                        cut.reset();
                    }
                    let (c, d) = ev.eval_ab(ia, ib, &mut hint, &mut cut, hit);
                    hit = c & CODE_DEEP != 0;
                    out_c[ib] = c;
                    if let Some(o) = out_d.as_deref_mut() {
                        o[ib] = d;
                    }
                }
                progress.inc(nb as u64);
            };
            let contiguous = off_b.iter().enumerate().all(|(i, &o)| o == i)
                && off_a.iter().enumerate().all(|(i, &o)| o == i * nb);
            if contiguous {
                match clr.as_mut() {
                    Some(cl) => codes
                        .par_chunks_mut(nb)
                        .zip(cl.par_chunks_mut(nb))
                        .enumerate()
                        .for_each(|(ia, (c, d))| eval_row(ia, c, Some(d))),
                    None => codes
                        .par_chunks_mut(nb)
                        .enumerate()
                        .for_each(|(ia, c)| eval_row(ia, c, None)),
                }
            } else {
                let rows: Vec<(Vec<u8>, Vec<f32>)> = (0..pa.len())
                    .into_par_iter()
                    .map(|ia| {
                        let mut c = vec![0u8; nb];
                        let mut d = vec![cap.unwrap_or(0.0); nb];
                        eval_row(ia, &mut c, cap.map(|_| d.as_mut_slice()));
                        (c, d)
                    })
                    .collect();
                for (ia, (c, d)) in rows.iter().enumerate() {
                    for ib in 0..nb {
                        let k = off_a[ia] + off_b[ib];
                        codes[k] = c[ib];
                        if let Some(cl) = clr.as_mut() {
                            cl[k] = d[ib];
                        }
                    }
                }
            }
        }
        _ => {
            let g = job.grid(scene);
            let results: Vec<(u8, f32)> = (0..n)
                .into_par_iter()
                .map_init(|| query::NO_HINT, |hint, i| ev.eval(&g.unindex(i), hint))
                .collect();
            for (i, (c, d)) in results.into_iter().enumerate() {
                codes[i] = c;
                if let Some(cl) = clr.as_mut() {
                    cl[i] = d;
                }
            }
        }
    }
    PairTable {
        joints: job.joints.clone(),
        codes,
        clearance: clr,
        pair: Some((job.a, job.b)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every way to ask for a chain's poses gives the bits of composing that one pose in f64
    /// root first and rounding it once: tabulated, per row, whole.
    #[test]
    fn row_poses_equal_poses_composed_one_at_a_time() {
        let scene =
            Scene::load(std::path::Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
        let prep = Prepared::new(&scene);
        for body in 0..scene.bodies.len() {
            let chain = scene.chain(body);
            let g = super::super::pairs::sub_grid(&scene, &chain);
            let rows = prep.row_poses(&scene, &chain);
            let table = prep.chain_poses(&scene, &chain);
            assert!(matches!(rows, Poses::Rows { .. }));
            assert_eq!((rows.len(), table.len()), (g.len(), g.len()));
            for i in (0..g.len()).step_by(7) {
                let idx = g.unindex(i);
                let mut t = DIso::IDENTITY;
                for (k, &j) in chain.iter().enumerate() {
                    t *= prep.tables[j][idx[k]];
                }
                let want = to_f32(&t);
                assert_eq!(rows.get(i), want, "body {body}, pose {i} per row");
                assert_eq!(table[i], want, "body {body}, pose {i} tabulated");
            }
        }
    }
}
