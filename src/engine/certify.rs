//! Certified cells (issue 2 item 8): a grid sample says nothing about the motion between two
//! samples, so a certified bit covers the whole half-step cell around a configuration.
//!
//! For a body on chain `J_1 … J_k`, `reach_k = max_p |p − pivot_k|` and
//! `reach_i = |pivot_{i+1} − pivot_i| + reach_{i+1}` bound the distance of any of its points to
//! `pivot_i` in every pose (distances between consecutive pivots are invariant under the
//! chain's rotations). Turning `J_i` by `φ` moves a point by at most `reach_i·φ`, so within a
//! cell (each joint ±step/2) a point moves at most `Σ_i reach_i·rad(step_i)/2`. A pair is then
//! tested with `δ + margin(A) + margin(B)`: if two adjacent cells are free, the straight move
//! between their centres is collision-free.

use crate::scene::Scene;

/// Per-body reach to each joint of its chain [mm], root first.
pub fn reaches(scene: &Scene, body: usize) -> Vec<(usize, f64)> {
    reaches_of(
        scene,
        body,
        scene.bodies[body].points.iter().map(|p| p.as_dvec3()),
    )
}

/// [`reaches`] of any points carried by `body`'s chain (world zero-pose frame): `reach_k` is
/// their largest distance to the last pivot, `reach_i = |pivot_{i+1} − pivot_i| + reach_{i+1}`.
pub fn reaches_of(
    scene: &Scene,
    body: usize,
    points: impl Iterator<Item = crate::math::DVec3>,
) -> Vec<(usize, f64)> {
    let chain = scene.chain(body);
    let Some(&last) = chain.last() else {
        return vec![];
    };
    let piv = |j: usize| scene.joints[j].pivot;
    let mut r = points.map(|p| (p - piv(last)).length()).fold(0.0, f64::max);
    let mut out = vec![(last, r)];
    for w in chain.windows(2).rev() {
        r += (piv(w[1]) - piv(w[0])).length();
        out.push((w[0], r));
    }
    out.reverse();
    out
}

/// Half-cell displacement margin of every body [mm] (0 for fixed bodies).
pub fn margins(scene: &Scene) -> Vec<f64> {
    (0..scene.bodies.len())
        .map(|b| {
            reaches(scene, b)
                .iter()
                .map(|&(j, r)| r * scene.joints[j].axis.step.to_radians() / 2.0)
                .sum()
        })
        .collect()
}

/// Worst point displacement per grid step of each joint [mm]: the largest `reach·rad(step)`
/// over the bodies that joint carries.
pub fn displacement_per_step(scene: &Scene) -> Vec<(String, f64)> {
    let mut worst = vec![0.0f64; scene.joints.len()];
    for b in 0..scene.bodies.len() {
        for (j, r) in reaches(scene, b) {
            worst[j] = worst[j].max(r * scene.joints[j].axis.step.to_radians());
        }
    }
    scene
        .joints
        .iter()
        .zip(worst)
        .map(|(j, w)| (j.name.clone(), w))
        .collect()
}
