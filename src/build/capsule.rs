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

/// Distance between segments `p1q1` and `p2q2` (Ericson, Real-Time Collision Detection §5.1.9).
pub fn seg_seg_dist(p1: Vec3A, q1: Vec3A, p2: Vec3A, q2: Vec3A) -> f32 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    let eps = 1e-12;
    let (s, t);
    if a <= eps && e <= eps {
        return r.length();
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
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
            s = s0;
            t = t0;
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).length()
}

/// Lower bound on the distance between any point of capsule A (segment `a`, radius `ra`) and
/// any of capsule B. Slightly reduced so rounding never makes it exceed the true distance.
#[inline]
pub fn lower_bound(a: (Vec3A, Vec3A), ra: f32, b: (Vec3A, Vec3A), rb: f32) -> f32 {
    let d = seg_seg_dist(a.0, a.1, b.0, b.1);
    d * (1.0 - 1e-5) - 1e-3 - ra - rb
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
