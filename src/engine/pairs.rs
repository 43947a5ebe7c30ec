//! Pair decomposition (issue 2 item 4a): each checked body pair depends only on the joints of
//! its two chains, so its table lives on that sub-grid (hull-vs-obstacle on one axis, gun-vs-gun
//! on four) and is computed once, then folded into the full C-space (see `combine`).

use crate::cspace::{Axis, Grid};
use crate::scene::Scene;

/// One checked pair and the sub-grid it lives on.
#[derive(Clone, Debug)]
pub struct PairJob {
    /// Body indices into `Scene::bodies`.
    pub a: usize,
    pub b: usize,
    /// Sorted union of both chains: full-grid axis indices of the pair's sub-grid.
    pub joints: Vec<usize>,
    /// Collision threshold [mm]: δ, plus the cell margin when certified.
    pub thr: f32,
}

impl PairJob {
    /// The pair's sub-grid.
    pub fn grid(&self, scene: &Scene) -> Grid {
        sub_grid(scene, &self.joints)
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
            let mut joints = scene.chain(a);
            joints.extend(scene.chain(b));
            joints.sort();
            joints.dedup();
            let m = margins.map_or(0.0, |m| m[a] + m[b]);
            PairJob {
                a,
                b,
                joints,
                thr: (scene.safe_distance + m) as f32,
            }
        })
        .collect()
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
