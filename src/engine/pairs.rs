//! Pair decomposition (issue 2 item 4a): each checked body pair depends only on the joints of
//! its two chains, so its table lives on that sub-grid (hull-vs-obstacle on one axis, gun-vs-gun
//! on four) and is computed once, then folded into the full C-space (see `combine`).
//!
//! Less the joints both chains share (issue 19): in a kinematic tree they are the chains'
//! common prefix `P`, and `|P·A'(c)p − P·B'(c)q| = |A'(c)p − B'(c)q|` (rigid motions keep
//! distances), so the pair's distance depends on the rest alone: an arm's link against a link
//! further out is a table over the joints between them (the panda's link 2 against link 4: one
//! axis of 73 values at 2.5°, not three axes of 743 337 configurations), broadcast by the fold
//! over the prefix. Every backend forms the relative pose from those joints alone
//! ([`own_chains`]).

use crate::cspace::{Axis, Grid};
use crate::scene::Scene;

/// One checked pair and the sub-grid it lives on.
#[derive(Clone, Debug)]
pub struct PairJob {
    /// Body indices into `Scene::bodies`.
    pub a: usize,
    pub b: usize,
    /// Sorted union of both chains less the joints both share ([`own_chains`]): full-grid
    /// axis indices of the pair's sub-grid.
    pub joints: Vec<usize>,
    /// Collision threshold [mm]: δ, plus the cell margin when certified.
    pub thr: f32,
}

impl PairJob {
    /// The pair's sub-grid.
    pub fn grid(&self, scene: &Scene) -> Grid {
        sub_grid(scene, &self.joints)
    }

    /// The joints of chain A and of chain B less those both chains share, sorted: the pair's
    /// table lives on them ([`jobs`] sets [`Self::joints`] so).
    pub fn own_joints(&self, scene: &Scene) -> Vec<usize> {
        let (ca, cb) = own_chains(scene, self.a, self.b);
        let mut j: Vec<usize> = ca.into_iter().chain(cb).collect();
        j.sort();
        j
    }

    /// Configurations of chain A and of chain B less the joints both chains share (the gpu
    /// backend's `PairPlan::na`, `nb`; their product is its table's length). Saturating: the
    /// memory estimate calls it on grids too large to build, which it must refuse, not wrap.
    pub fn own_lens(&self, scene: &Scene) -> (usize, usize) {
        let (ca, cb) = (scene.chain(self.a), scene.chain(self.b));
        let own = |c: &[usize], other: &[usize]| -> usize {
            c.iter()
                .filter(|j| !other.contains(j))
                .fold(1usize, |p, &j| p.saturating_mul(scene.joints[j].axis.count))
        };
        (own(&ca, &cb), own(&cb, &ca))
    }
}

/// Jobs for every checked pair of `scene`, with thresholds `δ + margin(a) + margin(b)`.
pub fn jobs(scene: &Scene, margins: Option<&[f64]>) -> Vec<PairJob> {
    scene
        .pairs
        .iter()
        .map(|&(a, b)| {
            let m = margins.map_or(0.0, |m| m[a] + m[b]);
            let mut job = PairJob {
                a,
                b,
                joints: Vec::new(),
                thr: (scene.safe_distance + m) as f32,
            };
            job.joints = job.own_joints(scene);
            job
        })
        .collect()
}

/// The chains of bodies `a` and `b` (root first) less the joints both share: their common
/// prefix in a kinematic tree, which moves both bodies alike (see the module comment).
pub fn own_chains(scene: &Scene, a: usize, b: usize) -> (Vec<usize>, Vec<usize>) {
    let (ca, cb) = (scene.chain(a), scene.chain(b));
    let own = |c: &[usize], other: &[usize]| -> Vec<usize> {
        c.iter().copied().filter(|j| !other.contains(j)).collect()
    };
    (own(&ca, &cb), own(&cb, &ca))
}

/// Sub-grid axes of a joint list.
pub fn sub_axes(scene: &Scene, joints: &[usize]) -> Vec<Axis> {
    joints
        .iter()
        .map(|&j| scene.joints[j].axis.clone())
        .collect()
}

/// The sub-grid over a joint list (row-major in the list's order).
pub fn sub_grid(scene: &Scene, joints: &[usize]) -> Grid {
    Grid::new(sub_axes(scene, joints))
}

/// For each configuration of the sub-grid over `of` (sorted joints), its linear index in the
/// sub-grid over `within` (a sorted superset), row-major in `of`'s order.
pub fn embed_offsets(scene: &Scene, of: &[usize], within: &[usize]) -> Vec<usize> {
    let w = sub_grid(scene, within);
    let strides: Vec<usize> = of
        .iter()
        .map(|j| w.stride(within.iter().position(|x| x == j).expect("superset")))
        .collect();
    let g = sub_grid(scene, of);
    (0..g.len())
        .map(|i| g.unindex(i).iter().zip(&strides).map(|(a, s)| a * s).sum())
        .collect()
}
