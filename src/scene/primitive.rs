//! URDF primitives (contract §7) sampled analytically with the mesh guarantee of contract §1:
//! every point of the surface lies within `r = √3/4·d_m` of a sample.
//!
//! Each surface is covered by a lattice whose worst cell is bounded in closed form (the bound
//! is written beside each shape), so no tessellation error enters. Samples lie on the surface.
//! Shapes are in their own frame, centred at the origin, as URDF defines them: a box of
//! `size`, a cylinder along z of `radius` and `length`, a sphere of `radius` [mm].

use std::f64::consts::PI;

use crate::math::DVec3;

/// Margin on the covering radius for the f32 rounding of the transformed samples
/// (a few ulp of coordinates below 1e4 mm, far below 0.1 % of any usable radius).
const MARGIN: f64 = 0.999;

/// Largest ring or lattice side; a shape needing more is refused by [`Primitive::estimate`].
const MAX_SIDE: f64 = 1e7;

/// A collision primitive of URDF `<geometry>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    Box { size: DVec3 },
    Cylinder { radius: f64, length: f64 },
    Sphere { radius: f64 },
}

impl Primitive {
    /// Surface area [mm²].
    pub fn area(&self) -> f64 {
        match *self {
            Primitive::Box { size: s } => 2.0 * (s.x * s.y + s.y * s.z + s.z * s.x),
            Primitive::Cylinder { radius, length } => 2.0 * PI * radius * (radius + length),
            Primitive::Sphere { radius } => 4.0 * PI * radius * radius,
        }
    }

    /// Upper bound on the number of samples [`Primitive::sample`] returns for covering radius
    /// `r`, computed without sampling (for the memory budget). `None` when a lattice side
    /// would exceed 10⁷, which no memory holds anyway.
    pub fn estimate(&self, r: f64) -> Option<f64> {
        let r = r * MARGIN;
        let side = |l: f64| (l / (r * 2f64.sqrt())).ceil().max(1.0) + 1.0;
        let ring = |rad: f64| (2f64.sqrt() * PI * rad / r).ceil() + 2.0;
        let (a, b) = match *self {
            Primitive::Box { size: s } => {
                let (x, y, z) = (side(s.x), side(s.y), side(s.z));
                (x.max(y).max(z), 2.0 * (x * y + y * z + z * x))
            }
            Primitive::Cylinder { radius, length } => {
                let (m, nz, nr) = (ring(radius), side(length), side(radius));
                (m.max(nz), m * nz + 2.0 * m * nr)
            }
            Primitive::Sphere { radius } => {
                let (m, n) = (ring(radius), ring(radius));
                (m, m * n)
            }
        };
        (a <= MAX_SIDE).then_some(b)
    }

    /// Samples on the surface such that every surface point lies within `r` of one.
    /// The caller checks [`Primitive::estimate`] against the memory budget first.
    pub fn sample(&self, r: f64) -> Vec<DVec3> {
        let r = r * MARGIN;
        match *self {
            Primitive::Box { size } => sample_box(size * 0.5, r),
            Primitive::Cylinder { radius, length } => sample_cylinder(radius, length * 0.5, r),
            Primitive::Sphere { radius } => sample_sphere(radius, r),
        }
    }

    /// The surface point for three uniforms in [0, 1): area-uniform (for tests and probes).
    pub fn surface_point(&self, u: f64, v: f64, w: f64) -> DVec3 {
        match *self {
            Primitive::Box { size: s } => {
                let h = s * 0.5;
                let faces = [s.y * s.z, s.z * s.x, s.x * s.y];
                let mut t = u * (faces[0] + faces[1] + faces[2]);
                let mut f = 0;
                while f < 2 && t >= faces[f] {
                    t -= faces[f];
                    f += 1;
                }
                let sign = if t < faces[f] * 0.5 { -1.0 } else { 1.0 };
                let (a, b) = ((2.0 * v - 1.0), (2.0 * w - 1.0));
                match f {
                    0 => DVec3::new(sign * h.x, a * h.y, b * h.z),
                    1 => DVec3::new(a * h.x, sign * h.y, b * h.z),
                    _ => DVec3::new(a * h.x, b * h.y, sign * h.z),
                }
            }
            Primitive::Cylinder { radius, length } => {
                let side = 2.0 * PI * radius * length;
                let cap = PI * radius * radius;
                let t = u * (side + 2.0 * cap);
                let th = 2.0 * PI * v;
                if t < side {
                    let z = (w - 0.5) * length;
                    DVec3::new(radius * th.cos(), radius * th.sin(), z)
                } else {
                    let z = if t < side + cap { -0.5 } else { 0.5 } * length;
                    let rho = radius * w.sqrt();
                    DVec3::new(rho * th.cos(), rho * th.sin(), z)
                }
            }
            Primitive::Sphere { radius } => {
                let z = 2.0 * u - 1.0;
                let th = 2.0 * PI * v;
                let s = (1.0 - z * z).max(0.0).sqrt();
                DVec3::new(radius * s * th.cos(), radius * s * th.sin(), radius * z)
            }
        }
    }
}

/// `n + 1` values from `-h` to `h`, the same floats wherever an edge is shared.
fn ticks(h: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| -h + 2.0 * h * (i as f64 / n as f64))
        .collect()
}

/// Box `[-h, h]`: each face a lattice of rectangles of sides ≤ `r√2`, so a point of a cell is
/// within half its diagonal (≤ r) of a corner. The edge ticks are shared by adjacent faces.
fn sample_box(h: DVec3, r: f64) -> Vec<DVec3> {
    let n = |l: f64| ((2.0 * l) / (r * 2f64.sqrt())).ceil().max(1.0) as usize;
    let (xs, ys, zs) = (ticks(h.x, n(h.x)), ticks(h.y, n(h.y)), ticks(h.z, n(h.z)));
    let mut out = Vec::new();
    for &x in &[xs[0], xs[xs.len() - 1]] {
        for &y in &ys {
            for &z in &zs {
                out.push(DVec3::new(x, y, z));
            }
        }
    }
    for &y in &[ys[0], ys[ys.len() - 1]] {
        for &x in &xs[1..xs.len() - 1] {
            for &z in &zs {
                out.push(DVec3::new(x, y, z));
            }
        }
    }
    for &z in &[zs[0], zs[zs.len() - 1]] {
        for &x in &xs[1..xs.len() - 1] {
            for &y in &ys[1..ys.len() - 1] {
                out.push(DVec3::new(x, y, z));
            }
        }
    }
    out
}

/// Smallest `m ≥ 1` with `f(m) ≤ budget`, `f` decreasing in `m` (doubling, then bisection).
fn smallest(budget: f64, f: impl Fn(usize) -> f64) -> usize {
    if f(1) <= budget {
        return 1;
    }
    let mut hi = 2;
    while f(hi) > budget {
        hi *= 2;
    }
    let mut lo = hi / 2; // f(lo) > budget ≥ f(hi)
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if f(mid) > budget {
            lo = mid
        } else {
            hi = mid
        }
    }
    hi
}

fn ring(rad: f64, z: f64, m: usize, out: &mut Vec<DVec3>) {
    for k in 0..m {
        let t = 2.0 * PI * (k as f64 / m as f64);
        out.push(DVec3::new(rad * t.cos(), rad * t.sin(), z));
    }
}

/// Cylinder of radius `a`, `z ∈ [-h, h]`.
///
/// Side: rings `Δz` apart with `m` samples. A side point is `|z − z_j| ≤ Δz/2` (vertical)
/// from the point above it on the nearest ring and then a chord `2a·sin(π/2m)` (horizontal)
/// from a sample: orthogonal, so `d² ≤ (Δz/2)² + (2a·sin(π/2m))²`.
///
/// Caps: rings at radii `ρ_k` (`Δρ` apart, the centre included) with `m_k` samples. For a cap
/// point at radius `ρ`, `|ρ − ρ_k| ≤ Δρ/2`, and azimuth offset `δ ≤ π/m_k`:
/// `d² = (ρ − ρ_k)² + 2ρρ_k(1 − cos δ) ≤ (Δρ/2)² + 2·min(a, ρ_k + Δρ/2)·ρ_k·(1 − cos(π/m_k))`.
fn sample_cylinder(a: f64, h: f64, r: f64) -> Vec<DVec3> {
    let r2 = r * r;
    let mut out = Vec::new();
    // Half the budget along z (side) and ρ (caps), the rest around.
    let nz = smallest(r2 / 2.0, |n| (h / n as f64).powi(2)); // (Δz/2)² with Δz = 2h/n
    let dz2 = (h / nz as f64).powi(2);
    let nr = smallest(r2 / 2.0, |n| (a / (2.0 * n as f64)).powi(2)); // Δρ = a/n
    let dr = a / nr as f64;
    // The side's end rings are the caps' rims too: their `m` must meet both bounds
    // (2a²(1 − cos(π/m)) = (2a·sin(π/2m))²).
    let m = smallest(r2 - dz2.max((dr * 0.5).powi(2)), |m| {
        (2.0 * a * (PI / (2.0 * m as f64)).sin()).powi(2)
    });
    for z in ticks(h, nz) {
        ring(a, z, m, &mut out);
    }
    for z in [-h, h] {
        out.push(DVec3::new(0.0, 0.0, z));
        // The rim ring k = nr is the side's end ring already; inner rings k = 1..nr.
        for k in 1..nr {
            let rk = dr * k as f64;
            let rmax = a.min(rk + dr * 0.5);
            let mk = smallest(r2 - (dr * 0.5).powi(2), |m| {
                2.0 * rmax * rk * (1.0 - (PI / m as f64).cos())
            });
            ring(rk, z, mk, &mut out);
        }
    }
    out
}

/// Sphere of radius `R`: rings at polar angles `φ_i = iπ/n` (the poles single points), ring
/// `i` with `m_i` samples. For a point at `(φ, λ)` with `|φ − φ_i| ≤ Δφ/2` and azimuth offset
/// `δ ≤ π/m_i`: `cos γ = cos(φ − φ_i) − sin φ·sin φ_i·(1 − cos δ)`, so
/// `d² = 2R²(1 − cos γ) ≤ 2R²[(1 − cos(Δφ/2)) + s_max·sin φ_i·(1 − cos(π/m_i))]`
/// with `s_max` the largest `sin φ` over the half-bands around `φ_i`.
fn sample_sphere(rad: f64, r: f64) -> Vec<DVec3> {
    let r2 = r * r;
    let k = 2.0 * rad * rad;
    let n = smallest(r2 / 2.0, |n| k * (1.0 - (PI / (2.0 * n as f64)).cos())).max(2);
    let half = PI / (2.0 * n as f64);
    let merid = k * (1.0 - half.cos());
    let mut out = Vec::new();
    for i in 0..=n {
        let phi = PI * (i as f64 / n as f64);
        let (lo, hi) = ((phi - half).max(0.0), (phi + half).min(PI));
        let smax = if lo <= PI / 2.0 && hi >= PI / 2.0 {
            1.0
        } else {
            lo.sin().max(hi.sin())
        };
        let sp = phi.sin();
        let z = rad * phi.cos();
        if i == 0 || i == n {
            out.push(DVec3::new(0.0, 0.0, z));
            continue;
        }
        let m = smallest(r2 - merid, |m| {
            k * smax * sp * (1.0 - (PI / m as f64).cos())
        });
        ring(rad * sp, z, m, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_lattice_counts_and_corners() {
        let b = Primitive::Box {
            size: DVec3::new(10.0, 20.0, 30.0),
        };
        let s = b.sample(2.0);
        assert!(s.len() as f64 <= b.estimate(2.0).unwrap());
        assert!(s.iter().any(|p| *p == DVec3::new(-5.0, -10.0, -15.0)));
        // No duplicates along shared edges.
        let mut keys: Vec<_> = s.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), s.len());
    }

    #[test]
    fn samples_lie_on_the_surface() {
        let c = Primitive::Cylinder {
            radius: 7.0,
            length: 11.0,
        };
        for p in c.sample(1.5) {
            let rho = (p.x * p.x + p.y * p.y).sqrt();
            assert!((rho - 7.0).abs() < 1e-9 || (p.z.abs() - 5.5).abs() < 1e-9);
        }
        let s = Primitive::Sphere { radius: 9.0 };
        let pts = s.sample(1.5);
        assert!(pts.len() as f64 <= s.estimate(1.5).unwrap());
        for p in pts {
            assert!((p.length() - 9.0).abs() < 1e-9);
        }
    }
}
