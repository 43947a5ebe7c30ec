//! Exact proximity queries between two sphere trees under a rigid transform `T` (A's frame →
//! B's frame): "is any pair within a threshold?" and "minimum distance, capped".
//!
//! Both are the CPU twins of `shaders/pair_query.wgsl` (same stack, same descent rule, same
//! leaf loop). They implement the collision rule of thesis Eq. 2.16 exactly over the sample
//! points: spheres only prune pairs that are provably farther than the threshold.

use super::sphere_tree::{Node, SphereTree, LEAF_SIZE};
use crate::math::{Iso, Vec3A};

/// Half-width [mm] of the band around δ inside which backends may disagree (contract §3).
pub const BAND_MM: f32 = 1e-3;

/// Traversal stack depth; a binary tree pair needs at most depth(A) + depth(B) + 1.
pub const STACK: usize = 96;

/// Outcome of a threshold query with band detection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Contact {
    /// Every pair is farther than `thr + BAND_MM`.
    Free,
    /// The minimum distance lies within `BAND_MM` of `thr`; carries that minimum.
    Near(f32),
    /// Some pair is closer than `thr − BAND_MM`.
    Hit,
}

impl Contact {
    /// Collision under the rule `min ≤ thr` (Eq. 2.16).
    pub fn collides(self, thr: f32) -> bool {
        match self {
            Contact::Free => false,
            Contact::Near(d) => d <= thr,
            Contact::Hit => true,
        }
    }
}

/// Node-pair lower bound under `t`, less `slack` (see [`pose_slack`]).
///
/// f32 error: the moved centre differs from its exact image by ≤ ~10u·(|c| + |t_a| + |t_b⁻¹|)
/// (u = 2⁻²⁴; `t = t_b⁻¹·t_a` is itself a rounded product). The `|c|` part is inside the node
/// radius (inflated by 1e-4 per mm of centre in `sphere_tree`), the translation part is
/// `slack`, and the length's own rounding (≤ 2u relative) is inside the radius inflation's
/// relative 1e-5. Tested against f64 in `tests/bounds_f64.rs`.
#[inline]
pub fn lower_bound(t: &Iso, na: &Node, nb: &Node, slack: f32) -> f32 {
    let ca = t.transform_point3a(Vec3A::from_array(na.center));
    (ca - Vec3A::from_array(nb.center)).length() - na.radius - nb.radius - slack
}

/// The translation part of the rounding of a relative pose `t_b⁻¹·t_a` composed in f32 from
/// poses with translations `ta` and `tb_inv` (see [`lower_bound`]); pass `t.translation` and
/// zero for a pose composed in f64 and rounded once.
#[inline]
pub fn pose_slack(ta: Vec3A, tb_inv: Vec3A) -> f32 {
    super::capsule::SEG_ABS_SLACK * (ta.length() + tb_inv.length())
}

/// Which child pair to expand: split the larger sphere unless it is a leaf.
#[inline]
fn split_a(na: &Node, nb: &Node) -> bool {
    !na.is_leaf() && (nb.is_leaf() || na.radius >= nb.radius)
}

/// A witness pair `[index in a.points, index in b.points]` from a neighbouring configuration.
/// Checking it first settles most colliding configurations at once and tightens the bound of
/// [`min_distance`]; it never changes a result, only how fast it is found.
pub type Hint = [u32; 2];

#[inline]
fn hint_d2(a: &SphereTree, b: &SphereTree, t: &Iso, h: &Hint) -> f32 {
    let p = t.transform_point3a(Vec3A::from(a.points[h[0] as usize]));
    (p - Vec3A::from(b.points[h[1] as usize])).length_squared()
}

/// Smallest squared distance between the points of leaves `ia` (of A, moved by `t`) and `ib`
/// (of B), with the offsets of that pair inside the two leaves. Loops over B's lanes are
/// fixed-length so they vectorise; padding lanes never win.
#[inline]
///
/// A point of A whose distance to B's leaf sphere is at least `bound` cannot give a distance
/// below `bound`, so its lane loop is skipped (the result is then exact below `bound`).
fn leaf_pair_min(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    ia: u32,
    ib: u32,
    bound: f32,
    slack: f32,
) -> (f32, u32, u32) {
    let na = &a.nodes[ia as usize];
    let nb = &b.nodes[ib as usize];
    let (cb, rb) = (Vec3A::from_array(nb.center), nb.radius);
    let lb = &b.lanes[b.leaf_slot[ib as usize] as usize];
    let first = na.right_or_first as usize;
    // Lane-wise running minimum over A's points (vectorises to packed min), then locate it.
    let pts = &a.points[first..first + na.count as usize];
    let mut m = [f32::INFINITY; LEAF_SIZE];
    let mut moved = [Vec3A::ZERO; LEAF_SIZE];
    for (jp, p) in pts.iter().enumerate() {
        let p = t.transform_point3a(Vec3A::from(*p));
        moved[jp] = p;
        if (p - cb).length() - rb - slack >= bound {
            continue;
        }
        let (px, py, pz) = (p.x, p.y, p.z);
        #[allow(clippy::needless_range_loop)] // fixed trip count: vectorises
        for k in 0..LEAF_SIZE {
            let (dx, dy, dz) = (lb.x[k] - px, lb.y[k] - py, lb.z[k] - pz);
            let d2 = dx * dx + dy * dy + dz * dz;
            m[k] = if d2 < m[k] { d2 } else { m[k] };
        }
    }
    let mut best = m[0];
    let mut jq = 0;
    for (k, &v) in m.iter().enumerate().skip(1) {
        if v < best {
            best = v;
            jq = k;
        }
    }
    let q = Vec3A::new(lb.x[jq], lb.y[jq], lb.z[jq]);
    let jp = moved[..pts.len()]
        .iter()
        .position(|p| (*p - q).length_squared() == best)
        .unwrap_or(0);
    (best, jp as u32, jq as u32)
}

/// Threshold query: is any pair `|T·p − q| ≤ thr`? Reports pairs within the band as `Near`.
pub fn threshold(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    slack: f32,
    thr: f32,
    hint: &mut Hint,
) -> Contact {
    let hi = thr + BAND_MM;
    let lo2 = (thr - BAND_MM).max(0.0).powi(2);
    let hi2 = hi * hi;
    if hint_d2(a, b, t, hint) < lo2 {
        return Contact::Hit;
    }
    let mut near = f32::INFINITY;
    let mut stack = [(0u32, 0u32); STACK];
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let (ia, ib) = stack[sp];
        let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
        if lower_bound(t, na, nb, slack) > hi {
            continue;
        }
        if na.is_leaf() && nb.is_leaf() {
            let (d2, jp, jq) = leaf_pair_min(a, b, t, ia, ib, hi, slack);
            if d2 <= hi2 {
                if d2 < lo2 {
                    *hint = [na.right_or_first + jp, nb.right_or_first + jq];
                    return Contact::Hit;
                }
                near = near.min(d2);
            }
            continue;
        }
        if split_a(na, nb) {
            stack[sp] = (na.right_or_first, ib);
            stack[sp + 1] = (ia + 1, ib);
        } else {
            stack[sp] = (ia, nb.right_or_first);
            stack[sp + 1] = (ia, ib + 1);
        }
        sp += 2;
    }
    if near.is_finite() {
        Contact::Near(near.sqrt())
    } else {
        Contact::Free
    }
}

/// Minimum pair distance, saturated at `cap` (branch and bound).
pub fn min_distance(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    slack: f32,
    cap: f32,
    hint: &mut Hint,
) -> f32 {
    let mut best2 = (cap * cap).min(hint_d2(a, b, t, hint));
    let mut best = best2.sqrt();
    // Entries carry their bound, computed once when pushed.
    let mut stack = [(0u32, 0u32, 0f32); STACK];
    stack[0].2 = lower_bound(t, &a.nodes[0], &b.nodes[0], slack);
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let (ia, ib, lb) = stack[sp];
        if lb >= best {
            continue;
        }
        let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
        if na.is_leaf() && nb.is_leaf() {
            let (d2, jp, jq) = leaf_pair_min(a, b, t, ia, ib, best, slack);
            if d2 < best2 {
                best2 = d2;
                *hint = [na.right_or_first + jp, nb.right_or_first + jq];
                best = best2.sqrt();
            }
            continue;
        }
        // Visit the nearer child pair first so the bound tightens early. Splitting B keeps A's
        // node, so its moved centre is computed once for both children.
        let (c0, c1, d0, d1) = if split_a(na, nb) {
            let (c0, c1) = ((ia + 1, ib), (na.right_or_first, ib));
            let d0 = lower_bound(t, &a.nodes[c0.0 as usize], nb, slack);
            let d1 = lower_bound(t, &a.nodes[c1.0 as usize], nb, slack);
            (c0, c1, d0, d1)
        } else {
            let (c0, c1) = ((ia, ib + 1), (ia, nb.right_or_first));
            let ca = t.transform_point3a(Vec3A::from_array(na.center));
            let bound = |n: &Node| {
                (ca - Vec3A::from_array(n.center)).length() - na.radius - n.radius - slack
            };
            (
                c0,
                c1,
                bound(&b.nodes[c0.1 as usize]),
                bound(&b.nodes[c1.1 as usize]),
            )
        };
        let (near, far) = if d0 <= d1 {
            ((c0, d0), (c1, d1))
        } else {
            ((c1, d1), (c0, d0))
        };
        if far.1 < best {
            stack[sp] = (far.0 .0, far.0 .1, far.1);
            sp += 1;
        }
        if near.1 < best {
            stack[sp] = (near.0 .0, near.0 .1, near.1);
            sp += 1;
        }
    }
    best
}
