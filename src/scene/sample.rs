//! Surface sampling with a covering guarantee (contract §1): every point of the surface lies
//! within `√3/4·d_m` of a sample, so two touching surfaces always have a sample pair within
//! `√3/2·d_m ≤ δ` (thesis Eq. 2.17).
//!
//! Each triangle is split into `n²` similar sub-triangles; the lattice of their vertices
//! covers the triangle with radius `ρ(T)/n`, where `ρ(T)` is the exact covering radius of a
//! triangle by its own vertices ([`vertex_covering_radius`]). Slivers are first cut by
//! cut into strips so their sample count grows with length, not with length².

use std::collections::HashSet;

use crate::math::Vec3;

/// The guaranteed covering radius for spacing `d_m`: `√3/4·d_m`.
pub fn covering_radius(point_spacing: f64) -> f32 {
    (3f64.sqrt() / 4.0 * point_spacing) as f32
}

/// Share of the radius reserved for merging duplicate samples on shared edges.
const MERGE_SHARE: f32 = 0.03;

/// Sample a triangle soup so every surface point is within `radius` of a sample.
pub fn sample_surface(tris: &[[Vec3; 3]], radius: f32) -> Vec<Vec3> {
    let q = radius * MERGE_SHARE / 3f32.sqrt(); // a q-cell has diagonal radius·MERGE_SHARE
    let r = radius * (1.0 - MERGE_SHARE) * 0.999;
    let mut seen: HashSet<(i64, i64, i64)> = HashSet::new();
    let mut out = Vec::new();
    let mut emit = |p: Vec3| {
        let key = (
            (p.x / q).floor() as i64,
            (p.y / q).floor() as i64,
            (p.z / q).floor() as i64,
        );
        if seen.insert(key) {
            out.push(p);
        }
    };
    for t in tris {
        sample_triangle(*t, r, 0, &mut emit);
    }
    out
}

/// Upper bound of the points [`sample_surface`] emits for `tris` at `radius` (before the
/// de-duplication, which only removes points), computed without sampling so a huge sampling is
/// refused before it allocates. Mirrors [`sample_triangle`] branch for branch; stops counting
/// once the total exceeds `stop` (so hostile slivers cannot make the count itself slow) and
/// returns a value `> stop` then.
pub fn sample_count(tris: &[[Vec3; 3]], radius: f32, stop: f64) -> f64 {
    let r = radius * (1.0 - MERGE_SHARE) * 0.999;
    let mut total = 0.0;
    for t in tris {
        total += count_triangle(*t, r, 0, stop - total);
        if total.is_nan() || total > stop {
            return f64::INFINITY;
        }
    }
    total
}

fn count_triangle(t: [Vec3; 3], r: f32, depth: u32, stop: f64) -> f64 {
    let [a, b, c] = t;
    let rho = vertex_covering_radius(a, b, c);
    if rho <= r || depth > 48 {
        return 3.0;
    }
    let edges = [(b - a).length(), (c - b).length(), (a - c).length()];
    let shortest = edges.iter().copied().fold(f32::INFINITY, f32::min);
    let longest = edges.iter().copied().fold(0.0f32, f32::max);
    if longest > 2.0 * shortest.max(r) {
        let (v, x, y) = match edges.iter().position(|&e| e == shortest) {
            Some(0) => (c, a, b),
            Some(1) => (a, b, c),
            _ => (b, c, a),
        };
        let k = (longest / shortest.max(r)).ceil().min(4096.0) as u32;
        let at = |e: Vec3, i: u32| v + (e - v) * (i as f32 / k as f32);
        let mut n = 0.0;
        for i in 0..k {
            let (p0, q0, p1, q1) = (at(x, i), at(y, i), at(x, i + 1), at(y, i + 1));
            n += count_triangle([p0, q0, p1], r, depth + 1, stop - n);
            n += count_triangle([q0, q1, p1], r, depth + 1, stop - n);
            if n.is_nan() || n > stop {
                return f64::INFINITY;
            }
        }
        return n;
    }
    // The lattice of `sample_triangle`: (n + 1)(n + 2)/2 points; NaN/inf (overflowing
    // coordinates, zero radius) count as infinitely many, so they are refused, not looped over.
    let n = (rho as f64 / r as f64).ceil();
    let count = (n + 1.0) * (n + 2.0) / 2.0;
    if count.is_finite() {
        count
    } else {
        f64::INFINITY
    }
}

fn sample_triangle(t: [Vec3; 3], r: f32, depth: u32, emit: &mut impl FnMut(Vec3)) {
    let [a, b, c] = t;
    let rho = vertex_covering_radius(a, b, c);
    if rho <= r || depth > 48 {
        emit(a);
        emit(b);
        emit(c);
        return;
    }
    // Sliver: cut it into strips across its length, so the sample count grows with its
    // length rather than its length² (a similar lattice would be as dense across as along).
    let edges = [(b - a).length(), (c - b).length(), (a - c).length()];
    let shortest = edges.iter().copied().fold(f32::INFINITY, f32::min);
    let longest = edges.iter().copied().fold(0.0f32, f32::max);
    if longest > 2.0 * shortest.max(r) {
        // V is opposite the shortest edge XY; P_i on VX and Q_i on VY.
        let (v, x, y) = match edges.iter().position(|&e| e == shortest) {
            Some(0) => (c, a, b),
            Some(1) => (a, b, c),
            _ => (b, c, a),
        };
        let k = (longest / shortest.max(r)).ceil().min(4096.0) as u32;
        let at = |e: Vec3, i: u32| v + (e - v) * (i as f32 / k as f32);
        for i in 0..k {
            let (p0, q0, p1, q1) = (at(x, i), at(y, i), at(x, i + 1), at(y, i + 1));
            sample_triangle([p0, q0, p1], r, depth + 1, emit);
            sample_triangle([q0, q1, p1], r, depth + 1, emit);
        }
        return;
    }
    let n = (rho / r).ceil() as u32;
    let (u, v) = (b - a, c - a);
    for i in 0..=n {
        for j in 0..=(n - i) {
            emit(a + u * (i as f32 / n as f32) + v * (j as f32 / n as f32));
        }
    }
}

/// Exact covering radius of triangle `abc` by its vertices: `max_{x∈T} min_i |x − v_i|`.
/// The maximum lies at a vertex of a Voronoi cell ∩ T: the circumcentre (when inside) or a
/// point where a perpendicular bisector of two vertices crosses an edge.
pub fn vertex_covering_radius(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let v = [a, b, c];
    let near = |x: glam::DVec3| {
        v.iter()
            .map(|p| (x - *p).length())
            .fold(f64::INFINITY, f64::min)
    };
    let mut best: f64 = 0.0;
    // Bisector of (v_i, v_j) against each edge segment.
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        let m = (v[i] + v[j]) * 0.5;
        let d = v[j] - v[i];
        for (s, e) in [(0, 1), (1, 2), (2, 0)] {
            let den = (v[e] - v[s]).dot(d);
            if den.abs() < 1e-300 {
                continue;
            }
            let t = (m - v[s]).dot(d) / den;
            if (-1e-12..=1.0 + 1e-12).contains(&t) {
                best = best.max(near(v[s] + (v[e] - v[s]) * t.clamp(0.0, 1.0)));
            }
        }
    }
    // Circumcentre, if inside.
    let (ab, ac) = (b - a, c - a);
    let n = ab.cross(ac);
    let nn = n.length_squared();
    if nn > 1e-300 {
        let cc = a
            + (n.cross(ab) * ac.length_squared() + ac.cross(n) * ab.length_squared()) / (2.0 * nn);
        // Barycentric inside test.
        let w = cc - a;
        let (d00, d01, d11) = (ab.dot(ab), ab.dot(ac), ac.dot(ac));
        let (d20, d21) = (w.dot(ab), w.dot(ac));
        let den = d00 * d11 - d01 * d01;
        let s = (d11 * d20 - d01 * d21) / den;
        let t = (d00 * d21 - d01 * d20) / den;
        if s >= -1e-12 && t >= -1e-12 && s + t <= 1.0 + 1e-12 {
            best = best.max(near(cc));
        }
    }
    best as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn equilateral_radius_is_circumradius() {
        let r = vertex_covering_radius(Vec3::ZERO, Vec3::X, Vec3::new(0.5, 3f32.sqrt() / 2.0, 0.0));
        assert!((r - 1.0 / 3f32.sqrt()).abs() < 1e-6);
    }
    #[test]
    fn obtuse_radius_below_half_longest() {
        let r = vertex_covering_radius(
            Vec3::ZERO,
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(5.0, 1.0, 0.0),
        );
        assert!(r <= 5.0 && r > 2.0, "{r}");
    }
}
