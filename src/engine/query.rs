//! Exact proximity queries between two sphere trees under a rigid transform `T` (A's frame →
//! B's frame): "is any pair within a threshold?" and "minimum distance, capped".
//!
//! Both are the CPU twins of `shaders/pair_query.wgsl` (same bounds, same pruning, the same
//! minimum over each leaf pair's points). They implement the collision rule of thesis
//! Eq. 2.16 exactly over the sample points: spheres only prune pairs that are provably farther
//! than the threshold. What the CPU does beyond the kernel only changes the order of the work
//! or skips work whose result it proves: the witness leaf pair, the threshold walk's nearer
//! child first, the per-point skip in a leaf pair (made on A's unmoved points), clearance
//! queries started from the previous configuration's cut ([`Cut`]). Node pairs are bounded by
//! spheres and B's node boxes ([`node_bound`]; the kernels read the boxes rounded up to f16).

use super::sphere_tree::{Node, SphereTree, LEAF_OCCUPANCY, LEAF_SIZE};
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

/// Relative margin of [`node_bound`]'s box distance for its own f32 evaluation: about 17u
/// (u = 2⁻²⁴) of the coordinates it is formed from, where the evaluation errs by at most 7u.
pub const BOX_REL: f32 = 1e-6;

/// The node-pair bound of the traversals (the kernels' twin: `child_bound`, with the boxes
/// rounded up to f16): [`lower_bound`], raised to the distance from A's sphere to the box of
/// B's points ([`SphereTree::half`], axis-aligned in B's frame) where that is larger. A sphere
/// of a flat or thin part (a table top, a deck, a plate) is as wide as the part, so a node
/// above it is proven far only where the box sees its height (the panda over a table at 2.5°:
/// 0.885 → 0.706 s, README changelog).
///
/// Proof. Every point of A's node, moved exactly, lies within `ra + slack` of the f32 moved
/// centre `q` (the argument of [`lower_bound`]), and every point of B's node in the box of
/// centre `c` and half extents `h` (inflated in `sphere_tree` as the radius is). So every
/// point pair is at least `dist(q, box) − ra − slack` apart, with
/// `dist(q, box) = |max(|q − c| − h, 0)|` taken per axis. Its f32 evaluation: the difference
/// `q − c` errs by `u·|q − c|` per axis, the rest (less `h`, the clamp, the length) by at most
/// `6u` of `|q − c|₁` more, so `BOX_REL · (|q − c|₁ + |h|₁)` covers it and the final
/// subtractions' rounding. Tested against f64 in `tests/bounds_f64.rs`.
#[inline]
pub fn node_bound(t: &Iso, a: &SphereTree, b: &SphereTree, ia: u32, ib: u32, slack: f32) -> f32 {
    let na = &a.nodes[ia as usize];
    let ca = t.transform_point3a(Vec3A::from_array(na.center));
    moved_bound(ca, na.radius, b, ib, slack)
}

/// [`node_bound`] of A's node with its centre already moved (`ca`, radius `ra`).
#[inline(always)]
fn moved_bound(ca: Vec3A, ra: f32, b: &SphereTree, ib: u32, slack: f32) -> f32 {
    let nb = &b.nodes[ib as usize];
    let d = ca - Vec3A::from_array(nb.center);
    let sphere = d.length() - ra - nb.radius - slack;
    let (ad, h) = (d.abs(), b.half[ib as usize]);
    let boxed = (ad - h).max(Vec3A::ZERO).length() - BOX_REL * (ad + h).element_sum() - ra - slack;
    sphere.max(boxed)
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

/// A witness leaf pair `[node of a, node of b]` from a neighbouring configuration: the leaf
/// pair that held its hit or its minimum. Its leaf-pair minimum is checked first; it settles
/// many colliding configurations at once (the 0.5° shard 7/40 of the double turret: 1.78 M of
/// 1.97 M hits, against 0.91 M for the single point pair it replaced) and tightens the bound of
/// [`min_distance`]; it never changes a result, only how fast it is found.
pub type Hint = [u32; 2];

/// No witness yet (any node pair that is not two leaves is ignored as well).
pub const NO_HINT: Hint = [u32::MAX; 2];

/// The witness leaf pair's smallest squared distance under `t` (exact below `bound`; infinite
/// without a witness). It is the distance of a real point pair, so an upper bound of the
/// minimum: a threshold query below it has a hit, a branch and bound starts from it.
#[inline]
#[allow(clippy::too_many_arguments)]
fn hint_d2(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    t_inv: &Iso,
    h: &Hint,
    bound: f32,
    slack: f32,
) -> f32 {
    let leaf = |tree: &SphereTree, i: u32| tree.nodes.get(i as usize).is_some_and(Node::is_leaf);
    if leaf(a, h[0]) && leaf(b, h[1]) {
        leaf_pair_min(a, b, t, t_inv, h[0], h[1], bound, slack)
    } else {
        f32::INFINITY
    }
}

/// Relative margin of [`leaf_skip_radius`]: the rounding of `t⁻¹`, of moving B's leaf centre
/// by it and of moving A's points by `t`, and `t`'s distance from a rigid motion (its rotation is
/// a product of f32 rotations), each a few tens of u = 2⁻²⁴ of the coordinates' size; 1e-5 is
/// about 170u.
pub const SKIP_REL: f32 = 1e-5;

/// The radius around B's leaf centre `c_in_a` (moved into A's frame by `t⁻¹`) outside which an
/// A point of leaf `na`, once moved by `t`, is farther than `bound + slack` from B's leaf
/// sphere `nb`: the test of [`leaf_pair_min`]'s per-point skip, made before A's points are
/// moved.
///
/// Proof. Let `T = (R, τ)` be the f32 pose as an exact affine map and `c* = T⁻¹·c_b` exactly, so
/// `|R·p + τ − c_b| = |R·(p − c*)| ≥ σ_min(R)·|p − c*|`. The moved point `p'` differs from
/// `R·p + τ` by ≤ 4u·(|p| + |τ|), the computed `c_in_a` from `c*` by ≤ 12u·(|c_b| + |τ|), and
/// `1 − σ_min(R) ≤ 32u` for a product of a few f32 rotations. With `|p| ≤ |c_a| + r_a` and
/// `|p − c*| ≤ |p| + |c_in_a| + 12u·(…)`, all three are below `SKIP_REL·S`, where
/// `S = |c_a| + r_a + |c_in_a| + |c_b| + |τ|`. So `|p − c_in_a| ≥ bound + r_b + slack + SKIP_REL·S`
/// gives `|p' − c_b| − r_b − slack ≥ bound`: the per-point test would skip `p` too. Checked
/// against f64 in `tests/bounds_f64.rs`.
#[inline]
pub fn leaf_skip_radius(
    t: &Iso,
    na: &Node,
    nb: &Node,
    c_in_a: Vec3A,
    bound: f32,
    slack: f32,
) -> f32 {
    let s = Vec3A::from_array(na.center).length()
        + na.radius
        + c_in_a.length()
        + Vec3A::from_array(nb.center).length()
        + t.translation.length();
    bound + nb.radius + slack + SKIP_REL * s
}

/// Smallest squared distance between the points of leaves `ia` (of A, moved by `t`) and `ib`
/// (of B). Loops over B's lanes are fixed-length so they vectorise; padding lanes never win.
///
/// A point of A whose distance to B's leaf sphere is at least `bound` cannot give a distance
/// below `bound`, so its lane loop is skipped (the result is then exact below `bound`). Most
/// points are skipped (W1's gun–gun table with clearance: 84 % of them), so the test is made
/// first on A's unmoved points against B's leaf centre moved into A's frame by `t_inv`
/// ([`leaf_skip_radius`], one pass over A's lanes), and only the points it keeps are moved.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn leaf_pair_min(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    t_inv: &Iso,
    ia: u32,
    ib: u32,
    bound: f32,
    slack: f32,
) -> f32 {
    // Loops as long as the trees' leaves (occupancy builds: 16 points, clearance: 32).
    if a.leaf.max(b.leaf) <= LEAF_OCCUPANCY {
        leaf_pair_min_n::<LEAF_OCCUPANCY>(a, b, (t, t_inv), [ia, ib], bound, slack)
    } else {
        leaf_pair_min_n::<LEAF_SIZE>(a, b, (t, t_inv), [ia, ib], bound, slack)
    }
}

/// [`leaf_pair_min`] over the first `N` lanes of each leaf (`N` at least both trees' leaf
/// size: the other lanes are padding).
#[inline(never)]
fn leaf_pair_min_n<const N: usize>(
    a: &SphereTree,
    b: &SphereTree,
    (t, t_inv): (&Iso, &Iso),
    [ia, ib]: [u32; 2],
    bound: f32,
    slack: f32,
) -> f32 {
    let na = &a.nodes[ia as usize];
    let nb = &b.nodes[ib as usize];
    let (cb, rb) = (Vec3A::from_array(nb.center), nb.radius);
    fn lanes<const N: usize>(l: &[f32; LEAF_SIZE]) -> &[f32; N] {
        l.first_chunk::<N>().expect("N ≤ LEAF_SIZE")
    }
    let lb = &b.lanes[b.leaf_slot[ib as usize] as usize];
    let la = &a.lanes[a.leaf_slot[ia as usize] as usize];
    let (lbx, lby, lbz) = (lanes::<N>(&lb.x), lanes::<N>(&lb.y), lanes::<N>(&lb.z));
    let (lax, lay, laz) = (lanes::<N>(&la.x), lanes::<N>(&la.y), lanes::<N>(&la.z));
    let c = t_inv.transform_point3a(cb);
    let r = leaf_skip_radius(t, na, nb, c, bound, slack);
    let r2 = r * r;
    // Which of A's points are near enough to B's leaf to look at (padding lanes never are).
    let mut keep = [false; N];
    #[allow(clippy::needless_range_loop)] // fixed trip count: vectorises
    for k in 0..N {
        let (dx, dy, dz) = (lax[k] - c.x, lay[k] - c.y, laz[k] - c.z);
        keep[k] = dx * dx + dy * dy + dz * dz < r2;
    }
    // Lane-wise running minimum over A's kept points (vectorises to packed min).
    let first = na.right_or_first as usize;
    let pts = &a.points[first..first + na.count as usize];
    let mut m = [f32::INFINITY; N];
    for (jp, p) in pts.iter().enumerate() {
        if !keep[jp] {
            continue;
        }
        let p = t.transform_point3a(Vec3A::from(*p));
        if (p - cb).length() - rb - slack >= bound {
            continue;
        }
        let (px, py, pz) = (p.x, p.y, p.z);
        #[allow(clippy::needless_range_loop)] // fixed trip count: vectorises
        for k in 0..N {
            let (dx, dy, dz) = (lbx[k] - px, lby[k] - py, lbz[k] - pz);
            let d2 = dx * dx + dy * dy + dz * dz;
            m[k] = if d2 < m[k] { d2 } else { m[k] };
        }
    }
    m.iter()
        .fold(f32::INFINITY, |x, &v| if v < x { v } else { x })
}

/// Whether the witness leaf pair `hint` has a point pair closer than `thr − band` under `t`:
/// the first test of [`threshold`], which then says [`Contact::Hit`].
#[inline]
pub fn hint_hits(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    slack: f32,
    thr: f32,
    hint: &Hint,
) -> bool {
    let lo = (thr - BAND_MM).max(0.0);
    hint_d2(a, b, t, &t.inverse(), hint, lo, slack) < lo * lo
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
    let lo = (thr - BAND_MM).max(0.0);
    let (lo2, hi2) = (lo * lo, hi * hi);
    let t_inv = t.inverse();
    if hint_d2(a, b, t, &t_inv, hint, lo, slack) < lo2 {
        return Contact::Hit;
    }
    if node_bound(t, a, b, 0, 0, slack) > hi {
        return Contact::Free;
    }
    // Depth first, the nearer child first (a hit is found sooner: the 0.5° shard of the double
    // turret took 24 node pairs a hit against 69 in tree order), pruned when pushed.
    let mut near = f32::INFINITY;
    let mut stack = [(0u32, 0u32); STACK];
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let (ia, ib) = stack[sp];
        let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
        if na.is_leaf() && nb.is_leaf() {
            let d2 = leaf_pair_min(a, b, t, &t_inv, ia, ib, hi, slack);
            if d2 <= hi2 {
                if d2 < lo2 {
                    *hint = [ia, ib];
                    return Contact::Hit;
                }
                near = near.min(d2);
            }
            continue;
        }
        let [(nc, dn), (fc, df)] = children(t, a, b, ia, ib, slack);
        if df <= hi {
            stack[sp] = fc;
            sp += 1;
        }
        if dn <= hi {
            stack[sp] = nc;
            sp += 1;
        }
    }
    if near.is_finite() {
        Contact::Near(near.sqrt())
    } else {
        Contact::Free
    }
}

/// The two child pairs of node pair `(ia, ib)` (split as [`split_a`] says) with their lower
/// bounds, the nearer first, so a traversal visits it first and its bound tightens early.
/// Splitting B keeps A's node, so its moved centre is computed once for both children.
#[inline(always)]
fn children(
    t: &Iso,
    a: &SphereTree,
    b: &SphereTree,
    ia: u32,
    ib: u32,
    slack: f32,
) -> [((u32, u32), f32); 2] {
    let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
    let (c0, c1, d0, d1) = if split_a(na, nb) {
        let (c0, c1) = ((ia + 1, ib), (na.right_or_first, ib));
        let d0 = node_bound(t, a, b, c0.0, ib, slack);
        let d1 = node_bound(t, a, b, c1.0, ib, slack);
        (c0, c1, d0, d1)
    } else {
        let (c0, c1) = ((ia, ib + 1), (ia, nb.right_or_first));
        let ca = t.transform_point3a(Vec3A::from_array(na.center));
        let bound = |i: u32| moved_bound(ca, na.radius, b, i, slack);
        (c0, c1, bound(c0.1), bound(c1.1))
    };
    if d0 <= d1 {
        [(c0, d0), (c1, d1)]
    } else {
        [(c1, d1), (c0, d0)]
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
    let mut q = MinQuery::new(a, b, t, slack, cap, hint);
    let root = node_bound(t, a, b, 0, 0, slack);
    q.descend((0, 0, root), hint, |_| {});
    q.best
}

/// The state of one branch and bound of [`min_distance`]: the best squared distance so far
/// (and its square root), the pose and its inverse, the stack.
struct MinQuery<'t> {
    a: &'t SphereTree,
    b: &'t SphereTree,
    t: &'t Iso,
    t_inv: Iso,
    slack: f32,
    best2: f32,
    best: f32,
    /// Entries carry their bound, computed once when pushed (one stack per query: a cut
    /// descends from each of its node pairs).
    stack: [(u32, u32, f32); STACK],
}

impl<'t> MinQuery<'t> {
    fn new(
        a: &'t SphereTree,
        b: &'t SphereTree,
        t: &'t Iso,
        slack: f32,
        cap: f32,
        hint: &Hint,
    ) -> Self {
        let t_inv = t.inverse();
        let best2 = (cap * cap).min(hint_d2(a, b, t, &t_inv, hint, cap, slack));
        MinQuery {
            a,
            b,
            t,
            t_inv,
            slack,
            best2,
            best: best2.sqrt(),
            stack: [(0, 0, 0.0); STACK],
        }
    }

    /// Branch and bound below one node pair (with its bound), tightening the best distance
    /// and `hint`; `left` gets every node pair it leaves unexpanded (pruned, or a leaf pair
    /// evaluated): together they cover the pair's point pairs.
    #[inline(always)]
    fn descend(
        &mut self,
        root: (u32, u32, f32),
        hint: &mut Hint,
        mut left: impl FnMut((u32, u32)),
    ) {
        let (a, b, t, t_inv, slack) = (self.a, self.b, self.t, &self.t_inv, self.slack);
        // In locals for the loop (kept in registers), written back at the end.
        let (mut best2, mut best) = (self.best2, self.best);
        let stack = &mut self.stack;
        stack[0] = root;
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let (ia, ib, lb) = stack[sp];
            if lb >= best {
                left((ia, ib));
                continue;
            }
            let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
            if na.is_leaf() && nb.is_leaf() {
                left((ia, ib));
                let d2 = leaf_pair_min(a, b, t, t_inv, ia, ib, best, slack);
                if d2 < best2 {
                    best2 = d2;
                    *hint = [ia, ib];
                    best = best2.sqrt();
                }
                continue;
            }
            // The farther child below, so the nearer is visited first.
            let [(near, dn), (far, df)] = children(t, a, b, ia, ib, slack);
            if df < best {
                stack[sp] = (far.0, far.1, df);
                sp += 1;
            } else {
                left(far);
            }
            if dn < best {
                stack[sp] = (near.0, near.1, dn);
                sp += 1;
            } else {
                left(near);
            }
        }
        (self.best2, self.best) = (best2, best);
    }
}

/// A cut of the node-pair tree of A × B: node pairs whose point pairs together are every point
/// pair exactly once (the root pair is one). [`min_distance_cut`] starts from the cut its
/// previous query ended on instead of the root, so a query for a configuration next to the
/// last one does not descend again through the node pairs above it: any cut is a valid start
/// whatever the pose, only its bounds are computed again. (Skipping those whose bound less the
/// motion since the last query still prunes saved one in ten and measured no faster at 2°.)
#[derive(Default)]
pub struct Cut {
    pairs: Vec<(u32, u32)>,
    next: Vec<(u32, u32)>,
}

/// A cut past this many node pairs is dropped for the root (it only grows: refining where
/// the previous configurations needed it). W1's gun–gun table with clearance: 168 node pairs
/// a query on average, dropped 4 940 times in 1.19 M queries.
pub const CUT_MAX: usize = 1024;

impl Cut {
    /// Start the next query from the root pair (keeping the buffers).
    pub fn reset(&mut self) {
        self.pairs.clear();
    }
}

/// [`min_distance`] started from `cut` (the root when empty), leaving in it the cut this
/// query ended on: every node pair it pruned and every leaf pair it evaluated. The result is
/// the same f32 value as [`min_distance`]'s: the minimum over every point pair (each pruned
/// node pair is provably no nearer than the best found), whatever the order of the pairs.
pub fn min_distance_cut(
    a: &SphereTree,
    b: &SphereTree,
    t: &Iso,
    slack: f32,
    cap: f32,
    hint: &mut Hint,
    cut: &mut Cut,
) -> f32 {
    let mut q = MinQuery::new(a, b, t, slack, cap, hint);
    if cut.pairs.is_empty() {
        cut.pairs.push((0, 0));
    }
    let mut next = std::mem::take(&mut cut.next);
    next.clear();
    for &(ia, ib) in &cut.pairs {
        let lb = node_bound(t, a, b, ia, ib, slack);
        q.descend((ia, ib, lb), hint, |p| next.push(p));
    }
    if next.len() > CUT_MAX {
        next.clear();
    }
    cut.next = std::mem::replace(&mut cut.pairs, next);
    q.best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use glam::{Mat3, Quat};
    use rand::{Rng, SeedableRng};

    fn cloud(rng: &mut rand_chacha::ChaCha8Rng, n: usize, scale: f32) -> Vec<Vec3> {
        // Barrel-like: points near a segment, so many leaf pairs lie near the minimum.
        (0..n)
            .map(|_| {
                Vec3::new(
                    rng.random_range(0.0..400.0),
                    rng.random_range(-15.0..15.0),
                    rng.random_range(-15.0..15.0),
                ) * scale
            })
            .collect()
    }

    fn brute(a: &SphereTree, b: &SphereTree, t: &Iso) -> f32 {
        let mut m = f32::INFINITY;
        for p in &a.points {
            let p = t.transform_point3a(Vec3A::from(*p));
            for q in &b.points {
                m = m.min((p - Vec3A::from(*q)).length());
            }
        }
        m
    }

    /// The cut-started query gives exactly `min_distance`'s value along walks of nearby poses
    /// with jumps (the cut then no longer fits the pose), for every cap, and both agree with
    /// brute force up to f32 rounding.
    #[test]
    fn min_distance_from_a_cut_equals_from_the_root() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
        let mut reused = 0usize;
        for case in 0..40 {
            let (na, nb) = (rng.random_range(1..600), rng.random_range(1..600));
            // Fine clouds too (leaves of a few tenths of a mm), where a pruning error of
            // a fraction of a millimetre changes the minimum.
            let sc = [1.0, 0.05][(case / 4) % 2];
            let a = SphereTree::build(&cloud(&mut rng, na, sc));
            let b = SphereTree::build(&cloud(&mut rng, nb, sc));
            let cap = [5.0, 30.0, 100.0, 1e4][case % 4] * sc;
            let (mut ang, mut off) = (rng.random_range(-0.5..0.5f32), 40.0f32);
            let mut cut = Cut::default();
            let (mut h1, mut h2) = (NO_HINT, NO_HINT);
            for step in 0..60 {
                if step % 17 == 16 {
                    ang = rng.random_range(-3.0..3.0);
                    off = rng.random_range(0.0..120.0);
                } else {
                    ang += rng.random_range(-0.03..0.03);
                    off += rng.random_range(-3.0..3.0);
                }
                let r = Mat3::from_quat(Quat::from_rotation_z(ang) * Quat::from_rotation_x(0.2));
                let t = Iso::from_mat3_translation(r, Vec3::new(0.0, off, 5.0) * sc);
                let slack = pose_slack(t.translation, Vec3A::ZERO);
                let plain = min_distance(&a, &b, &t, slack, cap, &mut h1);
                reused += (!cut.pairs.is_empty()) as usize;
                // Every other query without the neighbour's witness, so the cut's own pruning
                // must find the minimum (the witness alone often settles it).
                if step % 2 == 0 {
                    h2 = NO_HINT;
                }
                let from_cut = min_distance_cut(&a, &b, &t, slack, cap, &mut h2, &mut cut);
                assert_eq!(
                    plain.to_bits(),
                    from_cut.to_bits(),
                    "case {case} step {step}: {plain} from the root, {from_cut} from the cut"
                );
                let exact = brute(&a, &b, &t).min(cap);
                assert!(
                    (plain - exact).abs() <= 1e-4 * (1.0 + exact),
                    "case {case} step {step}: {plain} against brute force {exact}"
                );
            }
        }
        assert!(reused > 1000, "the cut was hardly ever reused ({reused})");
    }
}
