//! Configuration blocks (issue 19): a pair table's cost follows the boundary of the
//! C-obstacle, not the volume of the grid.
//!
//! A block is a box of configurations of the pair's sub-grid (index ranges on each of its
//! joints). At the block's representative configuration `c₀` (its middle) the pair distance
//! `d(c₀)` over the sample points is queried once, and `D` bounds how far any sample point of
//! A can move relative to B over the block:
//!
//! **The bound.** Let the chains be `P·A'` and `P·B'` with `P` their common prefix. Rigid
//! motions keep distances, so `|P·A'(c)p − P·B'(c)q| = |A'(c)p − B'(c)q|`: the shared joints
//! do not move one body against the other. Turning joint `i` of `A'` by `φ` moves a point by
//! a chord `2ρ·sin(φ/2) ≤ ρ·|φ|`, where `ρ` is its distance to joint `i`'s line, and `ρ_i`
//! bounds that for every point of the body in every pose ([`reaches`]: the last joint's from
//! the points, each one before from the next pivot's distance to its line plus the pivot
//! reach beyond; proof in `certify::reaches_of`). Changing the joints one at a time from `c₀`
//! to `c` (a telescoping sum) moves `A'(c)p` by at most `Σ_{i∈A'} ρ_i·h_i`, `h_i` the largest
//! angle between the block's values of joint `i` and `c₀`'s, and likewise `B'(c)q`. So every
//! sample pair's distance, and hence the minimum `d`, changes by at most
//! `D = Σ_{i∈A'} ρA_i·h_i + Σ_{i∈B'} ρB_i·h_i` over the block
//! (`tests/blocks.rs` checks it against f64 brute force on random chains and blocks).
//!
//! **The rules** (`m` = [`SETTLE_MARGIN`]: the representative's query and each
//! configuration's own query are each exact within [`BAND_MM`], contract §3):
//! - every sample pair at `c₀` is proven farther than `free + D` (root spheres, capsules or
//!   part capsules, else the threshold query at that level), `free = thr + m` (occupancy) or
//!   `max(cap, thr + 2·band) + m` (clearance): every configuration's distance is then
//!   `≥ free`, so its own query says free (and saturated at the cap): the block is settled
//!   without a write (the table starts free and saturated);
//! - occupancy only: some sample pair at `c₀` is proven closer than `thr − m − D` (the
//!   threshold query): that pair stays closer than `thr − m` everywhere in the block, so every
//!   configuration collides, deeper than the band (code collide + deep);
//! - otherwise the block is halved along the joint that contributes most to `D`, down to
//!   [`LEAF_CONFIGS`] configurations, which get the per-configuration query
//!   ([`PairEval::eval`]) — the same f32 operations as the path without blocks.
//!
//! A tree query costs about what a few hundred bound checks do, so a block that the bounds do
//! not settle gets one only when it is small ([`TREE_CONFIGS`]) or its `D` is within
//! [`TREE_REACH`] times the level (elsewhere it is split first). Clearance builds settle only
//! saturated blocks: a colliding or near configuration stores its own distance.

use rayon::prelude::*;

use super::cpu::{PairEval, Prepared};
use super::known::{Known, CODE_KNOWN};
use super::pairs::PairJob;
use super::query::{self, BAND_MM};
use super::{PairTable, CODE_COLLIDE, CODE_DEEP};
use crate::scene::Scene;

/// Margin [mm] between a block's bound and the threshold (see the module comment).
pub const SETTLE_MARGIN: f32 = 4.0 * BAND_MM;

/// Blocks of at most this many configurations are queried configuration by configuration
/// (W1 at 2° and 1°, `CONFMAP_TRACE=1`: 16 beat 1, 4, 32, 64 and 256 on the gun–gun table).
pub const LEAF_CONFIGS: usize = 16;

/// A block that the bounds (root spheres, capsules, part capsules) cannot settle gets a tree
/// query when it has at most this many configurations, or when its bound `D` is at most
/// [`TREE_REACH`] times the level it must clear; larger ones are split first (a tree query
/// there rarely settles anything).
pub const TREE_CONFIGS: usize = 16;
pub const TREE_REACH: f32 = 2.0;

/// The gpu backend runs [`bound_survivors`] in pieces of at most `1 / PIECE_OF_TILE` of a
/// batch of survivors in configurations, or one first-axis value (`gpu::build`; the memory
/// estimate, `engine::memory_needed_for`, counts them).
pub const PIECE_OF_TILE: usize = 8;

/// The level a block's bound must clear for the free rule (see the module comment): `thr`
/// (occupancy) or `max(cap, thr + 2·band)` (clearance), plus [`SETTLE_MARGIN`].
pub fn free_level(thr: f32, cap: Option<f32>) -> f32 {
    cap.map_or(thr, |c| c.max(thr + 2.0 * BAND_MM)) + SETTLE_MARGIN
}

/// What the block stage did for one pair table (or a sum of them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct BlockStats {
    /// Representatives queried.
    pub blocks_tested: u64,
    /// Blocks (and their configurations) settled free by the first rule.
    pub free_blocks: u64,
    pub free_configs: u64,
    /// Blocks (and their configurations) settled colliding by the second rule.
    pub hit_blocks: u64,
    pub hit_configs: u64,
    /// Configurations left to the per-configuration query.
    pub exact_configs: u64,
    /// Configurations of leaf blocks not queried: deep in an earlier pair's table
    /// ([`super::known`], occupancy builds).
    pub known_configs: u64,
}

impl BlockStats {
    pub fn merge(&mut self, o: &BlockStats) {
        self.blocks_tested += o.blocks_tested;
        self.free_blocks += o.free_blocks;
        self.free_configs += o.free_configs;
        self.hit_blocks += o.hit_blocks;
        self.hit_configs += o.hit_configs;
        self.exact_configs += o.exact_configs;
        self.known_configs += o.known_configs;
    }

    /// Configurations accounted for.
    pub fn configs(&self) -> u64 {
        self.free_configs + self.hit_configs + self.exact_configs + self.known_configs
    }
}

/// Per joint of `body`'s chain, root first, the bound `ρ_i` [mm] on how far a turn of joint `i`
/// moves any point of the body's sphere tree (the engine's shifted f32 points) per radian, in
/// every pose: their distance to the joint's line (`certify::reaches_of`, with its proof).
pub fn reaches<'p>(scene: &Scene, prep: &'p Prepared, body: usize) -> &'p [(usize, f64)] {
    prep.reaches[body].get_or_init(|| {
        let pts = prep.trees[body].points.iter();
        super::certify::reaches_of(scene, body, pts.map(|p| p.as_dvec3() + prep.origin))
    })
}

/// Per axis of the pair table (`job.joints`), the relative displacement per radian of that
/// joint [mm/rad]: A's reach plus B's reach to it ([`reaches`]), 0 for the chains' common
/// prefix.
pub fn weights(scene: &Scene, prep: &Prepared, job: &PairJob) -> Vec<f64> {
    let (ca, cb) = (scene.chain(job.a), scene.chain(job.b));
    let shared = ca.iter().zip(&cb).take_while(|(x, y)| x == y).count();
    let mut w = vec![0.0; job.joints.len()];
    for body in [job.a, job.b] {
        for &(j, r) in reaches(scene, prep, body) {
            if ca[..shared].contains(&j) {
                continue;
            }
            let k = job
                .joints
                .iter()
                .position(|x| *x == j)
                .expect("chain joint");
            w[k] += r;
        }
    }
    w
}

/// The block stage's geometry for one pair table.
pub struct BlockGeometry {
    /// Values per table axis.
    pub dims: Vec<usize>,
    /// Row-major strides of the table.
    pub strides: Vec<usize>,
    /// [`weights`] times the axis step in radians: mm per grid step.
    pub per_step: Vec<f64>,
    /// Per axis, its [`NextToLast`] refinement, if any (grid blocks only; empty for
    /// [`Self::bounds_only`]).
    pub inner: Vec<Option<NextToLast>>,
}

/// The weight of the next-to-last joint `i` of one chain, per value of its last joint `k`:
/// turning `i` moves `q = R_k(θ_k)(p)` about `L_i`, so at a grid value `θ_k` it moves each point
/// by at most `ρ_i(θ_k)·φ`, `ρ_i(θ_k) = max_p dist(R_k(θ_k)(p), L_i)` (over the sphere tree's
/// leaves: centre distance plus radius). In the telescoping sum of the bound, `k` is at `c₀`'s
/// or `c`'s value while `i` turns, both in the block, so the largest `ρ_i(θ_k)` over the
/// block's values of `k` bounds that step. Grid configurations only: between grid values of
/// `k` the table says nothing (the collision matrix's continuous boxes use the global weight).
/// A turret's traverse weight then follows the barrel's elevation (its horizontal reach).
#[derive(Clone, Debug)]
pub struct NextToLast {
    /// The table axis of the last joint `k`.
    pub outer: usize,
    /// mm per grid step of this axis at each value of `k`: `ρ_i(θ_k)·rad(step_i)`, at most
    /// the axis' `per_step`.
    pub per_step_at: Vec<f64>,
}

/// Per table axis (`axis_of(joint)` gives a joint's axis), the [`NextToLast`] refinements of
/// the pair's two own chains.
pub fn next_to_last(
    scene: &Scene,
    prep: &Prepared,
    job: &PairJob,
    per_step: &[f64],
    axis_of: impl Fn(usize) -> Option<usize>,
) -> Vec<Option<NextToLast>> {
    let mut out = vec![None; per_step.len()];
    let (ca, cb) = super::pairs::own_chains(scene, job.a, job.b);
    for (body, chain) in [(job.a, ca), (job.b, cb)] {
        let [.., i, k] = chain[..] else { continue };
        let (Some(ax_i), Some(ax_k)) = (axis_of(i), axis_of(k)) else {
            continue;
        };
        let lock = || prep.next_to_last.lock().unwrap_or_else(|e| e.into_inner());
        let cached = lock().get(&(body, i, k)).cloned();
        let at = cached.unwrap_or_else(|| {
            let (ji, jk) = (&scene.joints[i], &scene.joints[k]);
            let tree = &prep.trees[body];
            let leaves: Vec<(crate::math::DVec3, f64)> = tree
                .nodes
                .iter()
                .filter(|n| n.is_leaf())
                .map(|n| (n.center().as_dvec3() + prep.origin, n.radius as f64))
                .collect();
            let step_i = ji.axis.step.to_radians();
            let at: std::sync::Arc<Vec<f64>> = std::sync::Arc::new(
                (0..jk.axis.count)
                    .map(|v| {
                        let r = jk.rotation_f64(jk.axis.value(v));
                        let rho = leaves
                            .iter()
                            .map(|&(c, rad)| ji.line_distance(r.transform_point3(c)) + rad)
                            .fold(0.0, f64::max);
                        rho * step_i
                    })
                    .collect(),
            );
            lock().insert((body, i, k), std::sync::Arc::clone(&at));
            at
        });
        let per_step_at = at.iter().map(|w| w.min(per_step[ax_i])).collect();
        out[ax_i] = Some(NextToLast {
            outer: ax_k,
            per_step_at,
        });
    }
    out
}

impl BlockGeometry {
    pub fn new(scene: &Scene, prep: &Prepared, job: &PairJob) -> Self {
        let g = job.grid(scene);
        let base = Self::bounds_only(scene, prep, job);
        let inner = next_to_last(scene, prep, job, &base.per_step, |j| {
            job.joints.iter().position(|x| *x == j)
        });
        BlockGeometry {
            strides: (0..g.dims()).map(|k| g.stride(k)).collect(),
            inner,
            ..base
        }
    }

    /// The bound's geometry without the table layout (`strides` empty): for boxes over a
    /// sub-grid too large to index as one table (the collision matrix's whole joint ranges).
    pub fn bounds_only(scene: &Scene, prep: &Prepared, job: &PairJob) -> Self {
        let w = weights(scene, prep, job);
        let axes = job.joints.iter().map(|&j| &scene.joints[j].axis);
        BlockGeometry {
            dims: axes.clone().map(|a| a.count).collect(),
            strides: Vec::new(),
            per_step: axes.zip(&w).map(|(a, w)| w * a.step.to_radians()).collect(),
            inner: vec![None; job.joints.len()],
        }
    }

    /// The representative (middle) of the block `lo .. hi` (exclusive) and the bound `D` [mm]
    /// on every sample pair's change of distance over the block, rounded up to f32.
    pub fn representative(&self, lo: &[usize], hi: &[usize], rep: &mut [usize]) -> f32 {
        let mut d = 0.0f64;
        for k in 0..lo.len() {
            rep[k] = (lo[k] + hi[k] - 1) / 2;
            let h = (rep[k] - lo[k]).max(hi[k] - 1 - rep[k]);
            let w = match self.inner.get(k) {
                Some(Some(n)) if h > 0 => n.per_step_at[lo[n.outer]..hi[n.outer]]
                    .iter()
                    .fold(0.0, |m: f64, &x| m.max(x)),
                _ => self.per_step[k],
            };
            d += w * h as f64;
        }
        // The f64 sum's own rounding, and the cast to f32, in the safe direction.
        let d = d * (1.0 + 1e-9);
        let f = d as f32;
        if (f as f64) < d {
            f.next_up()
        } else {
            f
        }
    }

    /// The block `lo .. hi` (of more than one configuration) halved along [`Self::split_axis`]:
    /// the upper half first, then the lower (push order: the lower half is popped next).
    pub fn halves(&self, lo: Vec<usize>, hi: Vec<usize>) -> [(Vec<usize>, Vec<usize>); 2] {
        let a = self
            .split_axis(&lo, &hi)
            .expect("a block of > 1 configuration");
        let mid = (lo[a] + hi[a]) / 2;
        let (mut hi1, mut lo2) = (hi.clone(), lo.clone());
        hi1[a] = mid;
        lo2[a] = mid;
        [(lo2, hi), (lo, hi1)]
    }

    /// The axis to halve: the largest contribution to `D` among axes with more than one value.
    fn split_axis(&self, lo: &[usize], hi: &[usize]) -> Option<usize> {
        (0..lo.len())
            .filter(|&k| hi[k] - lo[k] > 1)
            .max_by(|&a, &b| {
                let ka = (self.per_step[a] * (hi[a] - lo[a]) as f64, hi[a] - lo[a]);
                let kb = (self.per_step[b] * (hi[b] - lo[b]) as f64, hi[b] - lo[b]);
                ka.partial_cmp(&kb).unwrap_or(std::cmp::Ordering::Equal)
            })
    }
}

/// Evaluate one pair over its sub-grid with configuration blocks; advances `progress` by the
/// configurations settled. Codes and clearance equal
/// [`super::cpu::eval_pair_per_config`]'s outside the band.
pub fn eval_pair(
    scene: &Scene,
    prep: &Prepared,
    job: &PairJob,
    cap: Option<f32>,
    progress: &indicatif::ProgressBar,
) -> (PairTable, BlockStats) {
    eval_pair_known(scene, prep, job, cap, None, progress)
}

/// [`eval_pair`] given what earlier tables settled ([`super::known`]): occupancy leaves the
/// configurations `known` says deep unqueried, code [`CODE_KNOWN`]; clearance proves each
/// distance only up to the least clearance an earlier table stores there.
pub fn eval_pair_known(
    scene: &Scene,
    prep: &Prepared,
    job: &PairJob,
    cap: Option<f32>,
    known: Option<&Known>,
    progress: &indicatif::ProgressBar,
) -> (PairTable, BlockStats) {
    let ev = PairEval::new(scene, prep, job, cap);
    let geo = BlockGeometry::new(scene, prep, job);
    let n: usize = geo.dims.iter().product();
    let mut codes = vec![0u8; n];
    // Zeroed pages from the allocator, set to the cap by each task on its own slice (in
    // parallel, as they are first touched), not by one thread up front.
    let mut clr = cap.map(|_| vec![0.0f32; n]);
    let mut stats = BlockStats::default();
    if geo.dims.is_empty() {
        // Two fixed bodies: one configuration.
        let (c, d) = ev.eval(&[], &mut { query::NO_HINT });
        codes[0] = c;
        if let Some(cl) = clr.as_mut() {
            cl[0] = d;
        }
        stats.exact_configs = 1;
    } else if n > 0 {
        let free_at = free_level(job.thr, cap);
        let hit_at = cap.is_none().then_some(job.thr - SETTLE_MARGIN);
        // Tasks are runs of first-axis values (contiguous in the table): enough of them to
        // keep every thread busy while blocks can still span several values.
        let n0 = geo.dims[0];
        let rows = (n0 / (8 * rayon::current_num_threads())).max(1);
        let chunk = rows * geo.strides[0];
        let run = |t: usize, out_c: &mut [u8], mut out_d: Option<&mut [f32]>| {
            if let (Some(d), Some(c)) = (out_d.as_deref_mut(), cap) {
                d.fill(c); // free and saturated until a block or a query says otherwise
            }
            let lo0 = t * rows;
            let task = Task {
                ev: &ev,
                geo: &geo,
                base: lo0 * geo.strides[0],
                free_at,
                hit_at,
                known,
            };
            let mut lo = vec![0; geo.dims.len()];
            let mut hi = geo.dims.clone();
            lo[0] = lo0;
            hi[0] = (lo0 + rows).min(n0);

            task.run(lo, hi, out_c, out_d, progress)
        };
        stats = match clr.as_mut() {
            Some(cl) => codes
                .par_chunks_mut(chunk)
                .zip(cl.par_chunks_mut(chunk))
                .enumerate()
                .map(|(t, (c, d))| run(t, c, Some(d)))
                .reduce(BlockStats::default, |mut a, b| {
                    a.merge(&b);
                    a
                }),
            None => codes
                .par_chunks_mut(chunk)
                .enumerate()
                .map(|(t, c)| run(t, c, None))
                .reduce(BlockStats::default, |mut a, b| {
                    a.merge(&b);
                    a
                }),
        };
    }
    (
        PairTable {
            joints: job.joints.clone(),
            codes,
            clearance: clr,
            pair: Some((job.a, job.b)),
        },
        stats,
    )
}

/// One task's blocks: a run of first-axis values, its slice of the table starting at `base`.
struct Task<'a, 'b> {
    ev: &'a PairEval<'b>,
    geo: &'a BlockGeometry,
    base: usize,
    free_at: f32,
    hit_at: Option<f32>,
    known: Option<&'a Known<'a>>,
}

impl Task<'_, '_> {
    fn run(
        &self,
        lo: Vec<usize>,
        hi: Vec<usize>,
        out_c: &mut [u8],
        mut out_d: Option<&mut [f32]>,
        progress: &indicatif::ProgressBar,
    ) -> BlockStats {
        let mut progress = crate::progress::Batched::new(progress);
        let k = lo.len();
        let mut st = BlockStats::default();
        let mut hint = query::NO_HINT;
        let mut cut = query::Cut::default();
        let mut rep = vec![0usize; k];
        let mut stack = vec![(lo, hi)];
        while let Some((lo, hi)) = stack.pop() {
            let len: usize = lo.iter().zip(&hi).map(|(l, h)| h - l).product();
            if len <= LEAF_CONFIGS {
                cut.reset();
                let known = self.exact(&lo, &hi, out_c, out_d.as_deref_mut(), &mut hint, &mut cut);
                st.exact_configs += (len - known) as u64;
                st.known_configs += known as u64;
                progress.inc(len as u64);
                continue;
            }
            let d_block = self.geo.representative(&lo, &hi, &mut rep);
            st.blocks_tested += 1;
            let free_level = self.free_at + d_block;
            // Root spheres, capsules and part capsules first (no tree); a tree query only
            // where it can pay for itself: a small block, or one whose bound is within reach
            // of the threshold (a large far block that the bounds cannot settle is split).
            let settled_free = if self.ev.beyond_by_bounds(&rep, free_level) {
                true
            } else if len <= TREE_CONFIGS || d_block <= TREE_REACH * self.free_at {
                self.ev.beyond(&rep, free_level, &mut hint)
            } else {
                false
            };
            if settled_free {
                // Free and saturated: the table already says so.
                st.free_blocks += 1;
                st.free_configs += len as u64;
                progress.inc(len as u64);
                continue;
            }
            if self
                .hit_at
                .is_some_and(|h| self.ev.within(&rep, h - d_block, &mut hint))
            {
                self.fill(&lo, &hi, out_c, CODE_COLLIDE | CODE_DEEP);
                st.hit_blocks += 1;
                st.hit_configs += len as u64;
                progress.inc(len as u64);
                continue;
            }
            // The far half first on the stack, so the near half (lower indices) runs next and
            // the witness hint follows the table's order.
            stack.extend(self.geo.halves(lo, hi));
        }
        st
    }

    /// Every configuration of the block by the per-configuration query, in table order (the
    /// witness hint then comes from the neighbour just done, and each clearance query starts
    /// from the cut the one before ended on: `cut` comes in reset, as the configurations of
    /// one leaf block are neighbours; a cut kept across blocks only grows, and measured twice
    /// as slow). Occupancy: those an earlier pair settled deep ([`Known`]) are skipped, code
    /// [`CODE_KNOWN`]; returns how many. Clearance: each proven up to what the earlier pairs
    /// store there ([`PairEval::eval_below`]).
    fn exact(
        &self,
        lo: &[usize],
        hi: &[usize],
        out_c: &mut [u8],
        mut out_d: Option<&mut [f32]>,
        hint: &mut query::Hint,
        cut: &mut query::Cut,
    ) -> usize {
        let mut idx = lo.to_vec();
        let mut skipped = 0;
        let mut hit = false; // the configuration just queried: its witness is in `hint`
        loop {
            let i = self.local(&idx);
            match (self.known, out_d.as_deref_mut()) {
                (Some(k), None) if k.deep(&idx) => {
                    out_c[i] = CODE_KNOWN;
                    skipped += 1;
                }
                (_, None) => {
                    out_c[i] = match hit {
                        true => self.ev.eval_after_hit(&idx, hint, Some(cut)).0,
                        false => self.ev.eval_from(&idx, hint, Some(cut)).0,
                    };
                    hit = out_c[i] & CODE_DEEP != 0;
                }
                (k, Some(o)) => {
                    let below = k.map_or(f32::INFINITY, |k| k.ceiling(&idx));
                    (out_c[i], o[i]) = self.ev.eval_below(&idx, below, hint, cut);
                }
            }
            if !odometer(&mut idx, lo, hi) {
                return skipped;
            }
        }
    }

    /// Set every code of the block to `code`, innermost runs at a time.
    fn fill(&self, lo: &[usize], hi: &[usize], out_c: &mut [u8], code: u8) {
        let k = lo.len();
        let run = hi[k - 1] - lo[k - 1];
        let mut idx = lo.to_vec();
        loop {
            let i = self.local(&idx);
            out_c[i..i + run].fill(code);
            // Advance all but the last axis.
            let mut a = k - 1;
            loop {
                if a == 0 {
                    return;
                }
                a -= 1;
                idx[a] += 1;
                if idx[a] < hi[a] {
                    break;
                }
                idx[a] = lo[a];
            }
        }
    }

    #[inline]
    fn local(&self, idx: &[usize]) -> usize {
        idx.iter()
            .zip(&self.geo.strides)
            .map(|(i, s)| i * s)
            .sum::<usize>()
            - self.base
    }
}

/// The gpu backend's block stage (issue 19 item 3) over the first-axis values `rows` (the gpu
/// backend goes through a table in such pieces, so the survivors it holds stay bounded): the
/// same blocks, bound `D` and free rule as [`eval_pair`], by bounds alone (root spheres,
/// capsules and part capsules: `far(k, level)` proves every sample pair of configuration `k`
/// farther than `level`), and the configurations of leaf blocks the rule leaves, each tested
/// by `far` at `reach(k)` (the kernels' cull radius, or in a clearance build the level an
/// earlier pair's table bounds `k`'s clearance by, as `PairEval::eval_below` tests it): those
/// that fail are the survivors, returned sorted, for the traversal kernel. `geo.strides` give each axis' step of the
/// linear index `k`. The survivors' exact queries run on the GPU; the rest are free and
/// saturated (the kernel's table starts so).
///
/// Why on the host: the recursion is adaptive and branchy, and its work follows the boundary
/// of the C-obstacle (W1's gun–gun table: see `docs/gpu.md` for the counts against the
/// one-axis B-blocks of the former `cull.wgsl`), while a GPU pass per level of the recursion
/// would cost a round trip each. The traversals, the expensive part, stay on the GPU. Why
/// bounds alone: on W1 every configuration that fails the per-configuration bounds lies in a
/// block the tree queries do not settle either (179 567 of 179 567, before part capsules),
/// and a tree query on the host is the work the GPU is there for.
pub fn bound_survivors(
    geo: &BlockGeometry,
    rows: std::ops::Range<usize>,
    free_at: f32,
    reach: &(dyn Fn(usize) -> f32 + Sync),
    far: &(dyn Fn(usize, f32) -> bool + Sync),
    progress: &indicatif::ProgressBar,
) -> (Vec<u32>, BlockStats) {
    let k = geo.dims.len();
    if k == 0 {
        // Two fixed bodies: one configuration.
        progress.inc(1);
        let surv = if far(0, reach(0)) { vec![] } else { vec![0] };
        let st = BlockStats {
            exact_configs: surv.len() as u64,
            free_configs: 1 - surv.len() as u64,
            ..Default::default()
        };
        return (surv, st);
    }
    let mut lo = vec![0; k];
    let mut hi = geo.dims.clone();
    (lo[0], hi[0]) = (rows.start, rows.end.min(geo.dims[0]));
    if lo.iter().zip(&hi).any(|(l, h)| l >= h) {
        return (Vec::new(), BlockStats::default());
    }
    // Tasks: slabs along the first axis with enough values to keep every thread busy (the
    // outermost that has, else the longest), so a range of one first-axis value splits too.
    let want = 8 * rayon::current_num_threads();
    let ax = (0..k)
        .find(|&a| hi[a] - lo[a] >= want)
        .unwrap_or_else(|| (0..k).max_by_key(|&a| hi[a] - lo[a]).unwrap_or(0));
    let per = ((hi[ax] - lo[ax]) / want).max(1);
    let parts: Vec<(Vec<u32>, BlockStats)> = (lo[ax]..hi[ax])
        .step_by(per)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|t0| {
            let (mut lo, mut hi) = (lo.clone(), hi.clone());
            lo[ax] = t0;
            hi[ax] = (t0 + per).min(hi[ax]);
            let lin = |idx: &[usize]| idx.iter().zip(&geo.strides).map(|(i, s)| i * s).sum();
            let (mut surv, mut st) = (Vec::new(), BlockStats::default());
            let mut progress = crate::progress::Batched::new(progress);
            let mut rep = vec![0usize; k];
            let mut stack = vec![(lo, hi)];
            while let Some((lo, hi)) = stack.pop() {
                let len: usize = lo.iter().zip(&hi).map(|(l, h)| h - l).product();
                if len <= LEAF_CONFIGS {
                    let mut idx = lo.clone();
                    loop {
                        let c = lin(&idx);
                        if !far(c, reach(c)) {
                            surv.push(c as u32);
                        }
                        if !odometer(&mut idx, &lo, &hi) {
                            break;
                        }
                    }
                    st.exact_configs += len as u64;
                    progress.inc(len as u64);
                    continue;
                }
                let d_block = geo.representative(&lo, &hi, &mut rep);
                st.blocks_tested += 1;
                if far(lin(&rep), free_at + d_block) {
                    st.free_blocks += 1;
                    st.free_configs += len as u64;
                    progress.inc(len as u64);
                    continue;
                }
                stack.extend(geo.halves(lo, hi));
            }
            (surv, st)
        })
        .collect();
    let mut st = BlockStats::default();
    let mut surv = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum());
    for (s, b) in parts {
        surv.extend(s);
        st.merge(&b);
    }
    surv.par_sort_unstable();
    (surv, st)
}

/// Next multi-index of the box `lo .. hi` in row-major order; false after the last.
fn odometer(idx: &mut [usize], lo: &[usize], hi: &[usize]) -> bool {
    for a in (0..idx.len()).rev() {
        idx[a] += 1;
        if idx[a] < hi[a] {
            return true;
        }
        idx[a] = lo[a];
    }
    false
}
