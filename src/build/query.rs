//! Exact proximity queries between two sphere trees under a rigid transform `T` (A's frame →
//! B's frame): "is any pair within a threshold?" and "minimum distance, capped".
//!
//! Both are the CPU twins of `shaders/pair_query.wgsl` (same stack, same descent rule, same
//! leaf loop). They implement the collision rule of thesis Eq. 2.16 exactly over the sample
//! points: spheres only prune pairs that are provably farther than the threshold.

use super::sphere_tree::{Node, SphereTree};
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

#[inline]
fn lower_bound(t: &Iso, na: &Node, nb: &Node) -> f32 {
    let ca = t.transform_point3a(Vec3A::from_array(na.center));
    (ca - Vec3A::from_array(nb.center)).length() - na.radius - nb.radius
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

/// Threshold query: is any pair `|T·p − q| ≤ thr`? Reports pairs within the band as `Near`.
pub fn threshold(a: &SphereTree, b: &SphereTree, t: &Iso, thr: f32, hint: &mut Hint) -> Contact {
    let hi = thr + BAND_MM;
    let lo2 = (thr - BAND_MM).max(0.0).powi(2);
    let hi2 = hi * hi;
    if hint_d2(a, b, t, hint) < lo2 {
        return Contact::Hit;
    }
    let mut near = f32::INFINITY;
    let mut stack = [(0u32, 0u32); STACK];
    let mut sp = 1usize;
    let mut pa = [Vec3A::ZERO; super::sphere_tree::LEAF_SIZE];
    while sp > 0 {
        sp -= 1;
        let (ia, ib) = stack[sp];
        let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
        if lower_bound(t, na, nb) > hi {
            continue;
        }
        if na.is_leaf() && nb.is_leaf() {
            let (fa, fb) = (na.right_or_first as usize, nb.right_or_first as usize);
            for (k, p) in a.points[fa..fa + na.count as usize].iter().enumerate() {
                pa[k] = t.transform_point3a(Vec3A::from(*p));
            }
            for (jq, q) in b.points[fb..fb + nb.count as usize].iter().enumerate() {
                let q = Vec3A::from(*q);
                for (jp, p) in pa[..na.count as usize].iter().enumerate() {
                    let d2 = (*p - q).length_squared();
                    if d2 <= hi2 {
                        if d2 < lo2 {
                            *hint = [(fa + jp) as u32, (fb + jq) as u32];
                            return Contact::Hit;
                        }
                        near = near.min(d2);
                    }
                }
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
pub fn min_distance(a: &SphereTree, b: &SphereTree, t: &Iso, cap: f32, hint: &mut Hint) -> f32 {
    let mut best2 = (cap * cap).min(hint_d2(a, b, t, hint));
    let mut best = best2.sqrt();
    let mut stack = [(0u32, 0u32); STACK];
    let mut sp = 1usize;
    let mut pa = [Vec3A::ZERO; super::sphere_tree::LEAF_SIZE];
    while sp > 0 {
        sp -= 1;
        let (ia, ib) = stack[sp];
        let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
        if lower_bound(t, na, nb) >= best {
            continue;
        }
        if na.is_leaf() && nb.is_leaf() {
            let (fa, fb) = (na.right_or_first as usize, nb.right_or_first as usize);
            for (k, p) in a.points[fa..fa + na.count as usize].iter().enumerate() {
                pa[k] = t.transform_point3a(Vec3A::from(*p));
            }
            for (jq, q) in b.points[fb..fb + nb.count as usize].iter().enumerate() {
                let q = Vec3A::from(*q);
                for (jp, p) in pa[..na.count as usize].iter().enumerate() {
                    let d2 = (*p - q).length_squared();
                    if d2 < best2 {
                        best2 = d2;
                        *hint = [(fa + jp) as u32, (fb + jq) as u32];
                    }
                }
            }
            best = best2.sqrt();
            continue;
        }
        // Visit the nearer child pair first so the bound tightens early.
        let (c0, c1) = if split_a(na, nb) {
            ((ia + 1, ib), (na.right_or_first, ib))
        } else {
            ((ia, ib + 1), (ia, nb.right_or_first))
        };
        let d0 = lower_bound(t, &a.nodes[c0.0 as usize], &b.nodes[c0.1 as usize]);
        let d1 = lower_bound(t, &a.nodes[c1.0 as usize], &b.nodes[c1.1 as usize]);
        if d0 <= d1 {
            stack[sp] = c1;
            stack[sp + 1] = c0;
        } else {
            stack[sp] = c0;
            stack[sp + 1] = c1;
        }
        sp += 2;
    }
    best
}
