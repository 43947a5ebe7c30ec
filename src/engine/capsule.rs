//! A bounding capsule per body: a segment along the cloud's principal axis and the largest
//! point distance to it. For long bodies (barrels, links) it bounds the pair distance far
//! better than a sphere, so most far-apart poses are settled by one segment–segment test
//! before any tree is walked.

use bytemuck::{Pod, Zeroable};

use crate::math::{Iso, Vec3, Vec3A};

/// Keep in sync with `struct Capsule` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Capsule {
    pub p0: [f32; 3],
    pub radius: f32,
    pub p1: [f32; 3],
    pub _pad: f32,
}

impl Capsule {
    /// Fit: principal axis by power iteration on the covariance, segment spanning the points'
    /// projections, radius = max distance to the segment (inflated for rounding).
    pub fn fit(points: &[Vec3]) -> Capsule {
        let n = points.len() as f32;
        let c = points.iter().fold(Vec3::ZERO, |s, p| s + *p) / n;
        let mut cov = [[0f32; 3]; 3];
        for p in points {
            let d = *p - c;
            for i in 0..3 {
                for j in 0..3 {
                    cov[i][j] += d[i] * d[j];
                }
            }
        }
        let mut axis = Vec3::new(1.0, 0.7, 0.3).normalize();
        for _ in 0..64 {
            let v = Vec3::new(
                cov[0][0] * axis.x + cov[0][1] * axis.y + cov[0][2] * axis.z,
                cov[1][0] * axis.x + cov[1][1] * axis.y + cov[1][2] * axis.z,
                cov[2][0] * axis.x + cov[2][1] * axis.y + cov[2][2] * axis.z,
            );
            if v.length() < 1e-20 {
                break;
            }
            axis = v.normalize();
        }
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for p in points {
            let t = (*p - c).dot(axis);
            lo = lo.min(t);
            hi = hi.max(t);
        }
        let (p0, p1) = (c + axis * lo, c + axis * hi);
        let r = points
            .iter()
            .map(|p| seg_point_dist(Vec3A::from(p0), Vec3A::from(p1), Vec3A::from(*p)))
            .fold(0.0f32, f32::max);
        let scale = 1.0 + p0.abs().max_element().max(p1.abs().max_element());
        Capsule {
            p0: p0.to_array(),
            radius: r * (1.0 + 1e-5) + 1e-4 * scale,
            p1: p1.to_array(),
            _pad: 0.0,
        }
    }

    /// The segment in another frame.
    pub fn transformed(&self, t: &Iso) -> (Vec3A, Vec3A) {
        (
            t.transform_point3a(Vec3A::from_array(self.p0)),
            t.transform_point3a(Vec3A::from_array(self.p1)),
        )
    }
}

fn seg_point_dist(a: Vec3A, b: Vec3A, p: Vec3A) -> f32 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length()
}

/// Distance between segments `p1q1` and `p2q2` (Ericson, Real-Time Collision Detection §5.1.9):
/// the distance at Ericson's closest parameters. In floating point this is **not** a lower
/// bound: for near-parallel segments `a·e − b²` cancels, the parameters are noise and the
/// distance at them can exceed the true minimum by millimetres (issue 9; see
/// [`seg_seg_lower_bound`]). Kept for the parameters and for tests.
pub fn seg_seg_dist(p1: Vec3A, q1: Vec3A, p2: Vec3A, q2: Vec3A) -> f32 {
    let (s, t) = closest_params(q1 - p1, q2 - p2, p1 - p2);
    ((p1 + (q1 - p1) * s) - (p2 + (q2 - p2) * t)).length()
}

/// Ericson's closest-point parameters `(s, t) ∈ [0, 1]²` of segments `p1 + s·d1` and
/// `p2 + t·d2` with `r = p1 − p2`. Any values in the square are safe for
/// [`seg_seg_lower_bound`]; accurate ones make it tight.
#[inline]
fn closest_params(d1: Vec3A, d2: Vec3A, r: Vec3A) -> (f32, f32) {
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    let eps = 1e-12;
    if a <= eps && e <= eps {
        return (0.0, 0.0);
    }
    if a <= eps {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(r);
    if e <= eps {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    let mut s0 = if denom > eps * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t0 = (b * s0 + f) / e;
    if t0 < 0.0 {
        t0 = 0.0;
        s0 = (-c / a).clamp(0.0, 1.0);
    } else if t0 > 1.0 {
        t0 = 1.0;
        s0 = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s0, t0)
}

/// Relative and absolute (per mm of input magnitude) slack of [`seg_seg_lower_bound`]; the
/// kernel (`shaders/common.wgsl`) uses the same constants.
pub const SEG_REL_SLACK: f32 = 1e-5;
pub const SEG_ABS_SLACK: f32 = 1e-6;

/// A lower bound on the distance between segments `p1q1` and `p2q2` that holds in f32.
///
/// # Why it is a bound (exact arithmetic)
/// For any vector `v ≠ 0` and any `s, t ∈ [0, 1]`, Cauchy–Schwarz gives
/// `|r + s·d1 − t·d2| ≥ v·(r + s·d1 − t·d2)/|v| ≥ (v·r + min(0, v·d1) − max(0, v·d2))/|v|`,
/// the minimum of a linear function over the unit square. This holds for *every* `v`; taking
/// `v` = the separation at Ericson's parameters makes it tight at the true minimum (there the
/// separation is normal to both segments or the clamped parameter is optimal, so the two
/// linear terms vanish). Bad parameters (near-parallel segments) only make it looser, never
/// wrong.
///
/// # f32 error
/// With `u = 2⁻²⁴`: each difference `r, d1, d2` carries one rounding (≤ u·|x|); each 3-term dot
/// product errs by ≤ γ₃·|v|·|x| (Cauchy–Schwarz on absolute values); the two sums add γ₂ of the
/// sum of magnitudes; so the numerator errs by ≤ (u + γ₃ + γ₂)·|v|·(|r| + |d1| + |d2|) ≈
/// 6u·|v|·S. Division by the computed `|v|` (sqrt and divide, a few ulp also on GPUs) is a
/// relative error ≤ 8u. `SEG_ABS_SLACK·S = 1e-6·S ≥ 16u·S` and `SEG_REL_SLACK = 1e-5 ≥ 160u`
/// cover both with margin, also for GPUs that round sqrt/divide to 3 ulp.
/// Tested against an f64 brute force on millions of random and adversarial segment pairs
/// (`tests/bounds_f64.rs`).
pub fn seg_seg_lower_bound(p1: Vec3A, q1: Vec3A, p2: Vec3A, q2: Vec3A) -> f32 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (s, t) = closest_params(d1, d2, r);
    let v = r + d1 * s - d2 * t;
    let n = v.length();
    let mag = r.length() + d1.length() + d2.length();
    if n.is_nan() || n <= 0.0 {
        // Touching (or NaN): no separation to certify.
        return -SEG_ABS_SLACK * mag;
    }
    let lb = (v.dot(r) + v.dot(d1).min(0.0) - v.dot(d2).max(0.0)) / n;
    lb - SEG_REL_SLACK * lb.abs() - SEG_ABS_SLACK * mag
}

/// Lower bound on the distance between any point of capsule A (segment `a`, radius `ra`) and
/// any of capsule B, both moved by f32 poses.
///
/// Besides [`seg_seg_lower_bound`]'s own error, the moved endpoints differ from their exact
/// images by ≤ ~8u·(|p| + |t|) (pose entries rounded to f32, then a 3-term product and a sum):
/// the `|p|` part is in the capsule's radius inflation (`fit`: 1e-4 per mm), the translation
/// part is bounded by `|t| ≤ |moved endpoint| + |p|` and removed here as `SEG_ABS_SLACK` per mm
/// of the moved endpoints' magnitude. The 1e-3 mm is the band margin kept from the first version.
#[inline]
pub fn lower_bound(a: (Vec3A, Vec3A), ra: f32, b: (Vec3A, Vec3A), rb: f32) -> f32 {
    let d = seg_seg_lower_bound(a.0, a.1, b.0, b.1);
    let moved = a.0.length().max(a.1.length()) + b.0.length().max(b.1.length());
    d - SEG_ABS_SLACK * moved - 1e-3 - ra - rb
}

/// Lower bound on the distance between the points of two spheres (centres already moved by f32
/// poses, radii inflated for their own centres' rounding as in `sphere_tree`): the centre
/// distance minus the radii, less `SEG_ABS_SLACK` per mm of the moved centres' magnitude (the
/// translation part of the pose rounding, as in [`lower_bound`]) and a relative 1e-6 for the
/// length itself. Used for the world root-sphere culls of every backend.
#[inline]
pub fn sphere_lower_bound(ca: Vec3A, ra: f32, cb: Vec3A, rb: f32) -> f32 {
    let d = (ca - cb).length();
    d * (1.0 - SEG_ABS_SLACK) - SEG_ABS_SLACK * (ca.length() + cb.length()) - ra - rb
}

/// Depth of the sphere-tree nodes that are a body's parts (up to 2^depth of them). One level
/// (the root's two halves) measured best: W1 occupancy 0.18–0.20 s against 0.20–0.23 s without
/// parts, the 0.5° gun–gun slab 2.18 s against 2.46 s; depth 2 settled 16 % more
/// configurations there but cost more than it saved (2.78 s), depth 3 6.4 s.
pub const PART_DEPTH: usize = 1;

/// Capsules of the point sets of `tree`'s nodes at depth [`PART_DEPTH`] (a leaf above it is a
/// part of its own), each fitted as the body's capsule is ([`Capsule::fit`]). A subtree's
/// points are contiguous in `tree.points` (the build splits in place), so the parts partition
/// the cloud: two bodies whose every part pair is farther than a level are farther than it.
pub fn parts(tree: &super::sphere_tree::SphereTree) -> Vec<Capsule> {
    let mut out = Vec::new();
    let mut stack = vec![(0u32, 0usize)];
    while let Some((i, depth)) = stack.pop() {
        let n = &tree.nodes[i as usize];
        if n.is_leaf() || depth == PART_DEPTH {
            // From the subtree's first leaf (left links) to its last (right links).
            let (mut lo, mut hi) = (i as usize, i as usize);
            while !tree.nodes[lo].is_leaf() {
                lo += 1;
            }
            while !tree.nodes[hi].is_leaf() {
                hi = tree.nodes[hi].right_or_first as usize;
            }
            let first = tree.nodes[lo].right_or_first as usize;
            let end = tree.nodes[hi].right_or_first as usize + tree.nodes[hi].count as usize;
            out.push(Capsule::fit(&tree.points[first..end]));
        } else {
            stack.push((n.right_or_first, depth + 1));
            stack.push((i + 1, depth + 1));
        }
    }
    out
}

/// True when every pair of parts is proven farther than `level`: A's parts moved by `t` (A's
/// frame → B's, composed in f32 with rounding slack `slack` as for `query::lower_bound`), B's
/// where they are. [`lower_bound`] covers the move by `t` and the segments' own rounding; the
/// composition's rounding is `slack`, as in the trees' node bounds.
#[inline]
pub fn parts_beyond(pa: &[Capsule], pb: &[Capsule], t: &Iso, slack: f32, level: f32) -> bool {
    pa.iter().all(|ca| {
        let a = ca.transformed(t);
        pb.iter().all(|cb| {
            let b = (Vec3A::from_array(cb.p0), Vec3A::from_array(cb.p1));
            lower_bound(a, ca.radius, b, cb.radius) - slack > level
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    #[test]
    fn capsule_contains_points_and_bounds_distance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let pts: Vec<Vec3> = (0..50)
                .map(|_| {
                    Vec3::new(
                        rng.random_range(-200.0..200.0),
                        rng.random_range(-10.0..10.0),
                        rng.random_range(-20.0..20.0),
                    )
                })
                .collect();
            let c = Capsule::fit(&pts);
            for p in &pts {
                assert!(seg_point_dist(c.p0.into(), c.p1.into(), (*p).into()) <= c.radius);
            }
            // Random segment pairs: seg_seg_dist ≤ distance of random points on them.
            let s: Vec<Vec3A> = (0..4)
                .map(|_| Vec3A::new(rng.random(), rng.random(), rng.random()) * 100.0)
                .collect();
            let d = seg_seg_dist(s[0], s[1], s[2], s[3]);
            for _ in 0..50 {
                let (u, v): (f32, f32) = (rng.random(), rng.random());
                let pd = ((s[0] + (s[1] - s[0]) * u) - (s[2] + (s[3] - s[2]) * v)).length();
                assert!(d <= pd + 1e-3, "{d} > {pd}");
            }
        }
    }
}
