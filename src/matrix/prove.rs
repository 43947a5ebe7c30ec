//! One pair's class over the whole joint box, by adaptive subdivision with the block bound.
//!
//! **The box.** Only the joints between the two links move one against the other (the
//! relative chain): the chains' common prefix `P` is a rigid motion of both
//! (`block`'s module comment), so its joints are pinned at one value and the proof covers
//! every value of them at once. Each relative joint spans its whole range `[lo, hi]` on a fine
//! grid of half the matrix step `s`; a box is a *closed* index range `[l_k, h_k]` per joint,
//! i.e. the continuous angles `[θ(l_k), θ(h_k)]`, so boxes that share a face cover the range
//! with no gap between grid values.
//!
//! **The bound.** At the box's middle grid configuration `c₀` the pair distance over the
//! sample points is queried, and `D` = [`BlockGeometry::representative`] bounds how far any
//! sample point of A moves relative to B between `c₀` and *any* continuous configuration of
//! the box: its proof (chord ≤ reach·angle, telescoping over the joints) holds for every
//! angle up to the largest distance `h_k` from `c₀` to the box's ends, which is what it is
//! given (exclusive end `h_k + 1`).
//!
//! **The rules**, `m` = [`SETTLE_MARGIN`] (each query exact within the band):
//! - free: every sample pair at `c₀` is farther than `δ + 2r + m + D`, `r` the sampling's
//!   covering radius `√3/4·d_m` (contract §1): every sample pair stays farther than `δ + 2r`
//!   over the box, so the sampled surfaces (every surface point within `r` of a sample) stay
//!   farther than `δ` apart — the meshes never come within δ anywhere in the box;
//! - colliding: some sample pair at `c₀` is closer than `δ − m − D`: it stays closer than δ
//!   over the box, and samples lie on the surfaces, so the meshes are within δ everywhere;
//! - otherwise the box is halved across the joint that contributes most to `D`, down to one
//!   matrix step per joint (`D` = the half-step cell margin of `certify`), largest `D` first,
//!   within a budget of box queries. A box that neither rule settles is *unsettled*: its
//!   middle is queried as a configuration (collides iff the sample distance is ≤ δ, the
//!   build's rule) for the estimate and the example, and the pair cannot be `Never` or
//!   `Always`.
//!
//! Volumes are in grid steps (uniform per joint), so fractions are fractions of the joint
//! box's volume; a colliding window wider than two matrix steps along one joint always holds
//! a whole leaf, so it is always seen.

use std::collections::BinaryHeap;

use crate::engine::block::{BlockGeometry, SETTLE_MARGIN, TREE_REACH};
use crate::engine::cpu::{PairEval, Prepared};
use crate::engine::pairs::PairJob;
use crate::engine::query;
use crate::engine::CODE_COLLIDE;
use crate::scene::Scene;

/// What the subdivision proved about one pair.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Proof {
    /// Volume fractions of the joint box: settled free, settled colliding, and unsettled
    /// boxes whose middle collides (the rest of the unsettled volume's middles are free).
    pub free: f64,
    pub colliding: f64,
    pub unsettled_colliding: f64,
    pub unsettled: f64,
    /// A colliding configuration: per relative joint (scene index), degrees.
    #[serde(skip)]
    pub example: Option<Vec<(usize, f64)>>,
    /// Some configuration is known free (sample distance > δ).
    pub seen_free: bool,
    pub boxes: BoxCounts,
    /// The relative chain (scene joint indices).
    #[serde(skip)]
    pub joints: Vec<usize>,
}

/// Box counts of one pair's subdivision.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BoxCounts {
    /// Middles queried by the two rules.
    pub tested: u64,
    pub free: u64,
    pub colliding: u64,
    /// Leaves (one step per joint) neither rule settled.
    pub unsettled: u64,
    /// Boxes left when the budget ran out.
    pub left_by_budget: u64,
}

/// A box and its bound, ordered by the bound (largest first).
struct Boxed {
    d: f32,
    lo: Vec<usize>,
    hi: Vec<usize>,
}

impl PartialEq for Boxed {
    fn eq(&self, o: &Self) -> bool {
        self.d.total_cmp(&o.d).is_eq()
    }
}
impl Eq for Boxed {}
impl PartialOrd for Boxed {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Boxed {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.d.total_cmp(&o.d)
    }
}

/// The chains' common prefix (joints that move both links alike) of `job`'s two bodies.
pub fn shared_prefix(scene: &Scene, a: usize, b: usize) -> Vec<usize> {
    let (ca, cb) = (scene.chain(a), scene.chain(b));
    ca.iter()
        .zip(&cb)
        .take_while(|(x, y)| x == y)
        .map(|(x, _)| *x)
        .collect()
}

/// Classify pair `job` (threshold `job.thr` = δ) over its relative chain's whole box.
/// `cover` is the sampling's covering radius `r` [mm]; `max_boxes` the budget of box queries.
pub fn prove(scene: &Scene, prep: &Prepared, job: &PairJob, cover: f64, max_boxes: u64) -> Proof {
    let ev = PairEval::composed(scene, prep, job, None);
    let geo = BlockGeometry::bounds_only(scene, prep, job);
    let shared = shared_prefix(scene, job.a, job.b);
    let k = job.joints.len();
    // Pinned joints (the common prefix, and single-value ranges) have lo = hi = 0.
    let lo = vec![0usize; k];
    let hi: Vec<usize> = (0..k)
        .map(|i| {
            if shared.contains(&job.joints[i]) {
                0
            } else {
                geo.dims[i] - 1
            }
        })
        .collect();
    let relative: Vec<usize> = (0..k).filter(|&i| hi[i] > 0).collect();
    let volume = |lo: &[usize], hi: &[usize]| -> f64 {
        relative.iter().map(|&i| (hi[i] - lo[i]) as f64).product()
    };
    let total = volume(&lo, &hi);
    let free_at = (job.thr as f64 + 2.0 * cover) as f32 + SETTLE_MARGIN;
    let hit_at = job.thr - SETTLE_MARGIN;
    let mut p = Proof {
        joints: relative.iter().map(|&i| job.joints[i]).collect(),
        ..Proof::default()
    };
    let mut hint = query::NO_HINT;
    let mut rep = vec![0usize; k];
    let mut excl = vec![0usize; k];
    let mut heap = BinaryHeap::new();
    heap.push(Boxed {
        d: f32::INFINITY,
        lo,
        hi,
    });
    let angles = |rep: &[usize]| -> Vec<(usize, f64)> {
        relative
            .iter()
            .map(|&i| {
                (
                    job.joints[i],
                    scene.joints[job.joints[i]].axis.value(rep[i]),
                )
            })
            .collect()
    };
    while let Some(Boxed { lo, hi, .. }) = heap.pop() {
        for i in 0..k {
            excl[i] = hi[i] + 1;
        }
        let d = geo.representative(&lo, &excl, &mut rep);
        let vol = volume(&lo, &hi) / total.max(f64::MIN_POSITIVE);
        let vol = if total == 0.0 { 1.0 } else { vol };
        if p.boxes.tested >= max_boxes {
            p.boxes.left_by_budget += 1;
            unsettled(&ev, &rep, vol, &mut p, &mut hint, &angles);
            continue;
        }
        p.boxes.tested += 1;
        let level = free_at + d;
        let leaf = split_axis(&geo, &lo, &hi).is_none();
        // Root spheres first; a tree query only where it can pay for itself (block.rs).
        let free = ev.beyond_by_bounds(&rep, level)
            || ((leaf || d <= TREE_REACH * free_at) && ev.beyond(&rep, level, &mut hint));
        if free {
            p.boxes.free += 1;
            p.free += vol;
            p.seen_free = true;
            continue;
        }
        if ev.within(&rep, hit_at - d, &mut hint) {
            p.boxes.colliding += 1;
            p.colliding += vol;
            p.example.get_or_insert_with(|| angles(&rep));
            continue;
        }
        match split_axis(&geo, &lo, &hi) {
            Some(a) => {
                let mid = (lo[a] + hi[a]) / 2;
                let (mut hi1, mut lo2) = (hi.clone(), lo.clone());
                hi1[a] = mid;
                lo2[a] = mid;
                for (l, h) in [(lo, hi1), (lo2, hi)] {
                    for i in 0..k {
                        excl[i] = h[i] + 1;
                    }
                    let d = geo.representative(&l, &excl, &mut rep);
                    heap.push(Boxed { d, lo: l, hi: h });
                }
            }
            None => {
                p.boxes.unsettled += 1;
                unsettled(&ev, &rep, vol, &mut p, &mut hint, &angles);
            }
        }
    }
    p
}

/// Account an unsettled box by its middle's own query (the build's per-configuration rule).
fn unsettled(
    ev: &PairEval,
    rep: &[usize],
    vol: f64,
    p: &mut Proof,
    hint: &mut query::Hint,
    angles: &impl Fn(&[usize]) -> Vec<(usize, f64)>,
) {
    p.unsettled += vol;
    let (code, _) = ev.eval(rep, hint);
    if code & CODE_COLLIDE != 0 {
        p.unsettled_colliding += vol;
        p.example.get_or_insert_with(|| angles(rep));
    } else {
        p.seen_free = true;
    }
}

/// The joint to halve: the largest contribution to `D` among joints at least three fine
/// steps wide (a box of two fine steps, one matrix step, is a leaf: halving it would not
/// bring its middle closer to its ends on the grid).
fn split_axis(geo: &BlockGeometry, lo: &[usize], hi: &[usize]) -> Option<usize> {
    (0..lo.len())
        .filter(|&k| hi[k] - lo[k] >= 3)
        .max_by(|&a, &b| {
            let ka = geo.per_step[a] * (hi[a] - lo[a]) as f64;
            let kb = geo.per_step[b] * (hi[b] - lo[b]) as f64;
            ka.total_cmp(&kb)
        })
}
