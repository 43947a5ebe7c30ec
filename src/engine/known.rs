//! Configurations settled by another pair (issue 19, occupancy builds): the full grid's code is
//! the OR of the pairs' codes, and a pair's deep code (closer than `thr − band`) overrides
//! every band ([`super::CODE_DEEP`]). So where one pair's table already says deep, the
//! full-grid configuration collides, deep, whatever any other pair says there, and the other
//! pairs need not query it.
//!
//! **Which configurations.** A table on joints `T` says deep at a configuration `y` of its
//! sub-grid; every configuration of the full grid whose projection onto `T` is `y` then
//! collides deep. A later pair on joints `J ⊇ T` (its chains move at least `T`'s joints) may
//! skip each of its configurations whose projection onto `T` is deep in that table: every
//! full-grid configuration over it projects onto such a `y`. (A pair on joints that are not a
//! superset of `T` cannot: some of its configurations extend to full-grid ones where `T` is
//! not deep.)
//!
//! **Order.** Pairs are evaluated smallest sub-grid first, so the cheap tables (a gun against
//! the obstacles, on two joints) settle configurations of the large ones (gun against gun, on
//! four) before those run; tables on the same joints settle each other in the order
//! [`probe_rank`] gives (a 7-axis arm's links against the table: the one that hits most goes
//! first), else in scene order. The result is the same set of tables in scene order, and the
//! same fold in any order.
//!
//! **What a skipped configuration holds.** Code [`CODE_KNOWN`] alone: not evaluated, no
//! collide, band or deep bit, so the fold (OR) gives the deep code the other pair provides,
//! and the band count is unchanged. A table is one pair's only where nothing was skipped;
//! [`eval_tables`] re-evaluates a pair whose every evaluated configuration collides (the
//! "collides everywhere" diagnostic, [`super::always_colliding`], must see the pair's own
//! codes), which a real scene meets about never.
//!
//! **Clearance builds** skip no configuration (each stores the minimum over all pairs), but
//! the earlier tables bound it: where a table on `T ⊆ J` stores `c₁` (its distance, or the
//! cap), the full-grid clearance is at most `c₁`, so a later pair on `J` need only prove its
//! own distance `c₂` up to `level = max(min(cap, c₁'), thr + 2·band)` (`c₁'`: the minimum of
//! those tables, rounded up to f16 to hold it in 2 B) instead of up to the cap. Below `level`
//! the query returns the exact minimum, the same f32 value as with the cap (branch and bound
//! prunes only what is proven farther than the best so far, and the best is the minimum over
//! the same point pairs); at or above it, a value `r` with `level ≤ r ≤ cap`. The fold stores
//! `min(c₁, c₂, cap)`: where `c₂ ≥ level ≥ min(cap, c₁)`, that is `min(c₁, cap)` and
//! `min(c₁, r, cap)` is the same. Codes stay exact: `level ≥ thr + 2·band` decides them.

use half::f16;

use super::pairs::PairJob;
use super::{PairTable, CODE_COLLIDE, CODE_DEEP};
use crate::scene::Scene;

/// Code of a configuration a pair did not evaluate: another pair's table is deep there.
pub const CODE_KNOWN: u8 = 8;

/// What the tables on one joint set settled: occupancy, one bit per configuration of its
/// sub-grid, set where some table is deep (the OR); clearance, the least stored clearance,
/// rounded up to f16.
struct Settled {
    joints: Vec<usize>,
    deep: Vec<u64>,
    ceiling: Vec<f16>,
}

/// One joint set as a later pair's table sees it: for each of the set's joints, its position
/// among the pair's joints and its stride in the set's sub-grid.
struct Lookup<'a> {
    set: &'a Settled,
    axes: Vec<(usize, usize)>,
}

impl Lookup<'_> {
    #[inline]
    fn at(&self, idx: &[usize]) -> usize {
        self.axes.iter().map(|&(p, st)| idx[p] * st).sum()
    }
}

/// What a pair may skip or need not prove: the earlier tables on subsets of its joints (see
/// the module comment).
pub struct Known<'a> {
    sets: Vec<Lookup<'a>>,
}

impl Known<'_> {
    /// Whether the pair's configuration `idx` (indices along its joints) is deep in some
    /// earlier table (occupancy builds).
    #[inline]
    pub fn deep(&self, idx: &[usize]) -> bool {
        self.sets.iter().any(|s| {
            let i = s.at(idx);
            s.set.deep[i / 64] >> (i % 64) & 1 != 0
        })
    }

    /// At least the least clearance an earlier table stores over configuration `idx`
    /// (clearance builds; infinite where none): the full-grid clearance there is at most it.
    #[inline]
    pub fn ceiling(&self, idx: &[usize]) -> f32 {
        self.sets
            .iter()
            .map(|s| s.set.ceiling[s.at(idx)].to_f32())
            .fold(f32::INFINITY, f32::min)
    }

    /// [`Self::deep`] at the linear index `i` of the pair's table, whose axes have `dims`
    /// values (row-major).
    pub fn deep_at(&self, mut i: usize, dims: &[usize], idx: &mut [usize]) -> bool {
        for (x, &d) in idx.iter_mut().zip(dims).rev() {
            *x = i % d;
            i /= d;
        }
        self.deep(idx)
    }

    /// [`Self::ceiling`] at the linear index `i` of the pair's table, whose axes have `dims`
    /// values (row-major); no multi-index buffer, so any thread may call it.
    pub fn ceiling_at(&self, i: usize, dims: &[usize]) -> f32 {
        let coord = |p: usize| (i / dims[p + 1..].iter().product::<usize>()) % dims[p];
        self.sets
            .iter()
            .map(|s| {
                let at: usize = s.axes.iter().map(|&(p, st)| coord(p) * st).sum();
                s.set.ceiling[at].to_f32()
            })
            .fold(f32::INFINITY, f32::min)
    }
}

/// `x` rounded up to f16 (never below `x`; infinite past f16's range).
pub(crate) fn f16_up(x: f32) -> f16 {
    let h = f16::from_f32(x);
    if h.to_f32() < x {
        f16::from_bits(h.to_bits() + 1) // positive: the next f16 up
    } else {
        h
    }
}

/// Evaluate every job, smallest sub-grid first, each given what the earlier tables settled
/// (when `skip`: the cpu backend), by `eval(job, known)`, which returns the table and how
/// many configurations it skipped; the tables come back in `jobs`' order. `seed`: tables
/// evaluated before (a slab's pairs without the first joint), which settle configurations too.
/// A table whose every evaluated configuration collides, some skipped, is evaluated again with
/// nothing known (see the module comment).
///
/// `rank`: per job, its place among the jobs on the same joints ([`probe_rank`]); empty for
/// scene order.
pub fn eval_tables<E>(
    scene: &Scene,
    jobs: &[PairJob],
    seed: &[PairTable],
    skip: bool,
    rank: &[usize],
    eval: impl FnMut(&PairJob, Option<&Known>) -> Result<(PairTable, u64), E>,
) -> Result<Vec<PairTable>, E> {
    eval_tables_on(scene, jobs, seed, skip, rank, |j| j.joints.clone(), eval)
}

/// Configurations each table is queried at by [`probe_rank`].
pub const PROBE_SAMPLES: usize = 256;

/// Tables on smaller sub-grids keep scene order: the probe would cost more than it saves
/// (the double turret's gun against each obstacle on 10 800 configurations: W1 2 % slower).
pub const PROBE_MIN_CONFIGS: usize = 1 << 16;

/// Per job, its place among the jobs on the same joints, for [`eval_tables`]' order when
/// skipping: each of them is queried at the same [`PROBE_SAMPLES`] configurations of the
/// joints' sub-grid (of at least [`PROBE_MIN_CONFIGS`]), spread evenly (`PairEval::composed`,
/// nothing tabulated), and they go greedily by how many samples a job finds deep that no job
/// before it did (ties: more deep samples, then scene order). A table that settles many
/// configurations first spares the later ones their queries: the arm's links against the
/// table and the block at 2.5°, 7 % less time than in scene order, probe included. A
/// heuristic only: the fold is the same in any order.
pub fn probe_rank(scene: &Scene, prep: &super::cpu::Prepared, jobs: &[PairJob]) -> Vec<usize> {
    probe_rank_from(scene, prep, jobs, PROBE_MIN_CONFIGS)
}

/// [`probe_rank`] over the groups of at least `min_configs` configurations (the tests probe
/// small scenes).
pub fn probe_rank_from(
    scene: &Scene,
    prep: &super::cpu::Prepared,
    jobs: &[PairJob],
    min_configs: usize,
) -> Vec<usize> {
    use rayon::prelude::*;
    let mut rank = vec![0; jobs.len()];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (k, j) in jobs.iter().enumerate() {
        match groups.iter_mut().find(|g| jobs[g[0]].joints == j.joints) {
            Some(g) => g.push(k),
            None => groups.push(vec![k]),
        }
    }
    for g in groups.iter().filter(|g| g.len() > 1) {
        let grid = jobs[g[0]].grid(scene);
        let n = grid.len();
        if n < min_configs {
            continue;
        }
        let m = n.min(PROBE_SAMPLES);
        let samples: Vec<Vec<usize>> = (0..m)
            .map(|s| grid.unindex(s * n / m + n / m / 2))
            .collect();
        let deep: Vec<Vec<bool>> = g
            .par_iter()
            .map(|&k| {
                let ev = super::cpu::PairEval::composed(scene, prep, &jobs[k], None);
                let mut hint = super::query::NO_HINT;
                samples
                    .iter()
                    .map(|idx| ev.eval(idx, &mut hint).0 & CODE_DEEP != 0)
                    .collect()
            })
            .collect();
        let mut covered = vec![false; m];
        let mut left: Vec<usize> = (0..g.len()).collect();
        for place in 0..g.len() {
            let score = |i: usize| {
                let new = (0..m).filter(|&s| deep[i][s] && !covered[s]).count();
                (new, deep[i].iter().filter(|&&d| d).count())
            };
            // The best score, the earliest job among equals.
            let (at, &best) = left
                .iter()
                .enumerate()
                .rev()
                .max_by_key(|&(_, &i)| score(i))
                .expect("a job left");
            left.remove(at);
            for s in 0..m {
                covered[s] |= deep[best][s];
            }
            rank[g[best]] = place;
        }
    }
    rank
}

/// [`eval_tables`] for tables on `joints_of(job)` (the gpu backend's: [`PairJob::own_joints`]),
/// which `known` is over.
pub fn eval_tables_on<E>(
    scene: &Scene,
    jobs: &[PairJob],
    seed: &[PairTable],
    skip: bool,
    rank: &[usize],
    joints_of: impl Fn(&PairJob) -> Vec<usize>,
    eval: impl FnMut(&PairJob, Option<&Known>) -> Result<(PairTable, u64), E>,
) -> Result<Vec<PairTable>, E> {
    let mut out: Vec<Option<PairTable>> = vec![None; jobs.len()];
    eval_tables_into(scene, jobs, seed, skip, rank, joints_of, eval, |k, t| {
        out[k] = Some(t)
    })?;
    Ok(out.into_iter().map(|t| t.expect("every job")).collect())
}

/// The tables of [`eval_tables`] folded per joint set as each one is done: what a build folds
/// into its bits, without holding every pair's table until then.
pub struct Merged {
    /// One table per joint set (`pair`: that pair's while the set has one table, else
    /// `None`), with the codes OR-ed and the clearance the least: the fold's own rule, which
    /// is associative and commutative, so the bits and clearance are the fold of the pairs'
    /// tables.
    pub tables: Vec<PairTable>,
    /// The pairs whose own table collides at every configuration ([`super::always_colliding`]
    /// of the pairs' tables), in `jobs`' order; `None` where no table is one pair's (the
    /// reference backend's).
    pub always: Option<Vec<(usize, usize)>>,
}

impl Merged {
    /// The pairs' own tables as they are (none merged).
    pub fn of(tables: Vec<PairTable>) -> Self {
        Merged {
            always: super::always_colliding(&tables),
            tables,
        }
    }
}

/// [`eval_tables`], each table merged into the one on its joints as soon as it is done
/// ([`Merged`]): a build holds one table per joint set, not one per pair (the panda's 33
/// tables over its whole 3-axis grid: a byte a configuration each until the fold).
pub fn eval_tables_merged<E>(
    scene: &Scene,
    jobs: &[PairJob],
    seed: &[PairTable],
    skip: bool,
    rank: &[usize],
    eval: impl FnMut(&PairJob, Option<&Known>) -> Result<(PairTable, u64), E>,
) -> Result<Merged, E> {
    let joints_of = |j: &PairJob| j.joints.clone();
    eval_tables_merged_on(scene, jobs, seed, skip, rank, joints_of, eval)
}

/// [`eval_tables_merged`] for tables on `joints_of(job)`, as [`eval_tables_on`] (the gpu
/// backend's tables are on each pair's own joints).
pub fn eval_tables_merged_on<E>(
    scene: &Scene,
    jobs: &[PairJob],
    seed: &[PairTable],
    skip: bool,
    rank: &[usize],
    joints_of: impl Fn(&PairJob) -> Vec<usize>,
    eval: impl FnMut(&PairJob, Option<&Known>) -> Result<(PairTable, u64), E>,
) -> Result<Merged, E> {
    let mut tables: Vec<PairTable> = Vec::new();
    let mut always: Vec<(usize, (usize, usize))> = Vec::new();
    eval_tables_into(scene, jobs, seed, skip, rank, joints_of, eval, |k, t| {
        if let Some(p) = super::always_colliding(std::slice::from_ref(&t)) {
            always.extend(p.into_iter().map(|p| (k, p)));
        }
        match tables.iter_mut().find(|m| m.joints == t.joints) {
            Some(m) => merge_into(m, &t),
            None => tables.push(t),
        }
    })?;
    always.sort_by_key(|&(k, _)| k);
    Ok(Merged {
        tables,
        always: Some(always.into_iter().map(|(_, p)| p).collect()),
    })
}

/// OR `t`'s codes into `m`'s and take the least clearance (tables on the same joints). Only
/// the runs where `t` has a code are written: `m`'s pages that no table wrote stay untouched
/// (zero, never resident), as the block stage leaves a free block's.
fn merge_into(m: &mut PairTable, t: &PairTable) {
    use rayon::prelude::*;
    const RUN: usize = 64;
    debug_assert_eq!(m.joints, t.joints);
    m.pair = None;
    m.codes
        .par_chunks_mut(1 << 16)
        .zip(t.codes.par_chunks(1 << 16))
        .for_each(|(a, b)| {
            for (a, b) in a.chunks_mut(RUN).zip(b.chunks(RUN)) {
                if b.iter().any(|&x| x != 0) {
                    a.iter_mut().zip(b).for_each(|(x, y)| *x |= *y);
                }
            }
        });
    if let (Some(a), Some(b)) = (m.clearance.as_mut(), t.clearance.as_ref()) {
        a.par_iter_mut().zip(b).for_each(|(x, y)| *x = x.min(*y));
    }
}

/// The loop of [`eval_tables_on`]: each job's final table goes to `done(job index, table)`.
#[allow(clippy::too_many_arguments)]
fn eval_tables_into<E>(
    scene: &Scene,
    jobs: &[PairJob],
    seed: &[PairTable],
    skip: bool,
    rank: &[usize],
    joints_of: impl Fn(&PairJob) -> Vec<usize>,
    mut eval: impl FnMut(&PairJob, Option<&Known>) -> Result<(PairTable, u64), E>,
    mut done: impl FnMut(usize, PairTable),
) -> Result<(), E> {
    let len = |j: &PairJob| j.grid(scene).len();
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    // Stable: scene order among equals.
    order.sort_by_key(|&k| (len(&jobs[k]), rank.get(k).copied().unwrap_or(0)));
    let mut sets: Vec<Settled> = Vec::new();
    if skip {
        for t in seed {
            add_deep(scene, &mut sets, t, jobs.iter());
        }
    }
    for (n, &k) in order.iter().enumerate() {
        let job = &jobs[k];
        let known = skip.then(|| known_for(scene, &sets, &joints_of(job)));
        let known = known.filter(|k| !k.sets.is_empty());
        let (mut t, skipped) = eval(job, known.as_ref())?;
        // (`all` stops at the first free configuration: early in a real table.)
        if skipped > 0 && t.codes.iter().all(|c| c & (CODE_COLLIDE | CODE_KNOWN) != 0) {
            drop(t); // not two of this pair's tables at once (the memory estimate)
            t = eval(job, None)?.0;
        }
        if skip {
            add_deep(
                scene,
                &mut sets,
                &t,
                order[n + 1..].iter().map(|&k| &jobs[k]),
            );
        }
        done(k, t);
    }
    Ok(())
}

/// Add what `t` settled to the set on its joints, if some job of `later` has a superset of
/// them (else nothing will look): its deep configurations (occupancy) or its clearance.
fn add_deep<'a>(
    scene: &Scene,
    sets: &mut Vec<Settled>,
    t: &PairTable,
    mut later: impl Iterator<Item = &'a PairJob>,
) {
    let subset = |j: &PairJob| t.joints.iter().all(|x| j.joints.contains(x));
    if !later.any(subset) {
        return; // before any pass over the table: the largest one is last
    }
    if t.clearance.is_none() && !t.codes.iter().any(|c| c & CODE_DEEP != 0) {
        return; // nothing deep: nothing to look up
    }
    debug_assert_eq!(
        t.codes.len(),
        super::pairs::sub_grid(scene, &t.joints).len()
    );
    let s = match sets.iter().position(|s| s.joints == t.joints) {
        Some(p) => &mut sets[p],
        None => {
            sets.push(Settled {
                joints: t.joints.clone(),
                deep: match t.clearance {
                    Some(_) => Vec::new(),
                    None => vec![0; t.codes.len().div_ceil(64)],
                },
                ceiling: match t.clearance {
                    Some(_) => vec![f16::INFINITY; t.codes.len()],
                    None => Vec::new(),
                },
            });
            sets.last_mut().expect("pushed")
        }
    };
    match &t.clearance {
        Some(cl) => {
            for (h, &d) in s.ceiling.iter_mut().zip(cl) {
                if d < h.to_f32() {
                    *h = f16_up(d);
                }
            }
        }
        None => {
            for (w, c) in s.deep.iter_mut().zip(t.codes.chunks(64)) {
                for (b, &x) in c.iter().enumerate() {
                    *w |= ((x & CODE_DEEP != 0) as u64) << b;
                }
            }
        }
    }
}

/// The sets a pair on `joints` may use: those on subsets of them.
fn known_for<'a>(scene: &Scene, sets: &'a [Settled], joints: &[usize]) -> Known<'a> {
    let sets = sets
        .iter()
        .filter(|s| s.joints.iter().all(|x| joints.contains(x)))
        .map(|s| {
            let g = super::pairs::sub_grid(scene, &s.joints);
            let axes = s
                .joints
                .iter()
                .enumerate()
                .map(|(k, j)| {
                    (
                        joints.iter().position(|x| x == j).expect("subset"),
                        g.stride(k),
                    )
                })
                .collect();
            Lookup { set: s, axes }
        })
        .collect();
    Known { sets }
}
