//! Certified cells (issue 2 item 8): a grid sample says nothing about the motion between two
//! samples, so a certified bit covers the whole half-step cell around a configuration.
//!
//! For a body on chain `J_1 … J_k`, `ρ_i` bounds how far a turn of `J_i` moves any of its
//! points per radian, in every pose ([`reaches_of`]: the points' distance to `J_i`'s line).
//! Within a cell (each joint ±step/2) a point then moves at most `Σ_i ρ_i·rad(step_i)/2`. A
//! pair is tested with `δ + margin(A) + margin(B)`: if two adjacent cells are free, the
//! straight move between their centres is collision-free. The same bound gives the block
//! stage's `D` (`block.rs`), `verify`'s motion between path samples and the build's "worst
//! displacement per step".

use crate::scene::Scene;

/// Per body, each joint's reach `ρ` [mm] over the body's points ([`reaches_of`]), root first.
pub fn reaches(scene: &Scene, body: usize) -> Vec<(usize, f64)> {
    reaches_of(
        scene,
        body,
        scene.bodies[body].points.iter().map(|p| p.as_dvec3()),
    )
}

/// Per joint of the chain, root first, a bound on the distance of the points to that joint's
/// pivot in every pose [mm]: `reach_k = max_p |p − pivot_k|`, `reach_i = |pivot_{i+1} − pivot_i|
/// + reach_{i+1}` (distances between consecutive pivots are invariant under the chain's
/// rotations). `points`: carried by `body`'s chain, world zero-pose frame.
pub fn pivot_reaches_of(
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

/// Per joint of `body`'s chain, root first, `ρ_i`: a bound on the distance of the `points`
/// (carried by the chain, world zero-pose frame) to joint `i`'s *line* in every pose [mm], so
/// turning joint `i` by `φ` moves each of them by a chord `2ρ·sin(φ/2) ≤ ρ_i·|φ|`.
///
/// Proof. The pose is `R_1 ∘ … ∘ R_k`, `R_i` a rotation about the zero-pose line `L_i`. Turning
/// joint `i` alone moves the point `q = R_{i+1} ∘ … ∘ R_k (p)` about `L_i` (the joints before
/// `i` move both poses alike, rigidly), and a rotation about `L_i` keeps `q`'s distance to
/// `L_i`. For the last joint `q = p`: `ρ_k = max_p dist(p, L_k)`. Before it, `R_{i+1}` fixes
/// `pivot_{i+1}`, so `|q − pivot_{i+1}| = |R_{i+2} ∘ … (p) − pivot_{i+1}| ≤ reach_{i+1}`
/// ([`pivot_reaches_of`]) and `dist(q, L_i) ≤ reach_{i+1} + dist(pivot_{i+1}, L_i)`. Both are
/// at most the pivot reach `reach_i` (`pivot_i` lies on `L_i`); the smaller is taken. A turret
/// whose elevation pivot sits on its traverse axis (the double turret) moves its barrel by the
/// elevation reach per radian of traverse (450 mm), not by that plus the pivots' distance
/// (720 mm). Checked against f64 brute force in `tests/blocks.rs`.
pub fn reaches_of(
    scene: &Scene,
    body: usize,
    points: impl Iterator<Item = crate::math::DVec3> + Clone,
) -> Vec<(usize, f64)> {
    let piv = pivot_reaches_of(scene, body, points.clone());
    let to_line = |x: crate::math::DVec3, j: usize| scene.joints[j].line_distance(x);
    (0..piv.len())
        .map(|k| {
            let (j, reach) = piv[k];
            let rho = match piv.get(k + 1) {
                Some(&(next, r_next)) => r_next + to_line(scene.joints[next].pivot, j),
                None => points.clone().map(|p| to_line(p, j)).fold(0.0, f64::max),
            };
            (j, rho.min(reach))
        })
        .collect()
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

/// Worst point displacement per grid step of each joint [mm]: the largest `ρ·rad(step)` over
/// the bodies that joint carries.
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
