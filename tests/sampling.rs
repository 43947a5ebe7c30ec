//! The sampling guarantee of contract §1: every surface point lies within √3/4·d_m of a
//! sample. Measured on random surface points of the bundled meshes and of random triangle
//! soups with slivers and huge triangles.

use std::path::Path;

use confmap::math::Vec3;
use confmap::scene::{mesh, sample};
use rand::{Rng, SeedableRng};

fn cases(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Largest distance from `probes` random surface points to their nearest sample.
fn covering(tris: &[[Vec3; 3]], samples: &[Vec3], probes: usize, rng: &mut impl Rng) -> f32 {
    // Uniform grid of the samples for nearest queries.
    let cell = 4.0f32;
    let mut grid: std::collections::HashMap<(i32, i32, i32), Vec<Vec3>> = Default::default();
    let key = |p: Vec3| {
        (
            (p.x / cell).floor() as i32,
            (p.y / cell).floor() as i32,
            (p.z / cell).floor() as i32,
        )
    };
    for &s in samples {
        grid.entry(key(s)).or_default().push(s);
    }
    let areas: Vec<f32> = tris
        .iter()
        .map(|t| (t[1] - t[0]).cross(t[2] - t[0]).length() * 0.5)
        .collect();
    let total: f32 = areas.iter().sum();
    let mut worst = 0.0f32;
    for _ in 0..probes {
        // Area-weighted triangle, uniform point in it.
        let mut x = rng.random::<f32>() * total;
        let mut k = 0;
        while k + 1 < tris.len() && x > areas[k] {
            x -= areas[k];
            k += 1;
        }
        let t = tris[k];
        let (mut u, mut v): (f32, f32) = (rng.random(), rng.random());
        if u + v > 1.0 {
            u = 1.0 - u;
            v = 1.0 - v;
        }
        let p = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v;
        let (cx, cy, cz) = key(p);
        let mut best = f32::INFINITY;
        for dx in -2..=2 {
            for dy in -2..=2 {
                for dz in -2..=2 {
                    if let Some(v) = grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        for s in v {
                            best = best.min((*s - p).length());
                        }
                    }
                }
            }
        }
        worst = worst.max(best);
    }
    worst
}

#[test]
fn bundled_meshes_meet_the_covering_radius() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let r = sample::covering_radius(5.0);
    for m in [
        "meshes/parts/hull.stl",
        "meshes/parts/gun.stl",
        "meshes/parts/pole350.obj",
        "meshes/parts/wall485.ply",
        "meshes/dual_arm_scara/link.stl",
    ] {
        let tris = mesh::load_mesh(Path::new(m)).unwrap();
        let s = sample::sample_surface(&tris, r);
        let w = covering(&tris, &s, cases(20_000), &mut rng);
        eprintln!(
            "{m}: {} samples, measured covering radius {w:.4} mm (guarantee {r:.4})",
            s.len()
        );
        assert!(w <= r, "{m}: covering radius {w} > {r}");
    }
}

#[test]
fn random_soups_with_slivers_meet_the_covering_radius() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for trial in 0..cases(40).max(1) {
        let d_m = rng.random_range(1.0..8.0f64);
        let r = sample::covering_radius(d_m);
        let mut tris = Vec::new();
        for _ in 0..rng.random_range(1..6) {
            let a = Vec3::new(
                rng.random_range(-60.0..60.0),
                rng.random_range(-60.0..60.0),
                rng.random_range(-60.0..60.0),
            );
            let kind = rng.random_range(0..3);
            let (b, c) = match kind {
                // Sliver: long and very thin.
                0 => {
                    let dir = Vec3::new(rng.random(), rng.random(), rng.random())
                        .normalize_or(Vec3::X)
                        * rng.random_range(20.0..150.0);
                    let off = Vec3::new(rng.random(), rng.random(), rng.random())
                        * rng.random_range(0.0..0.5);
                    (a + dir, a + dir * rng.random_range(0.1..0.9) + off)
                }
                // Needle: two vertices almost coincide.
                1 => {
                    let dir = Vec3::new(rng.random(), rng.random(), rng.random()) * 80.0;
                    (
                        a + dir,
                        a + Vec3::new(rng.random(), rng.random(), rng.random()) * 0.01,
                    )
                }
                _ => (
                    a + Vec3::new(rng.random(), rng.random(), rng.random()) * 90.0,
                    a + Vec3::new(rng.random(), rng.random(), rng.random()) * 90.0,
                ),
            };
            tris.push([a, b, c]);
        }
        let s = sample::sample_surface(&tris, r);
        let w = covering(&tris, &s, 3000, &mut rng);
        assert!(
            w <= r,
            "trial {trial}: covering radius {w} > {r} (d_m {d_m})"
        );
    }
}

/// URDF primitives (contract §7) sampled analytically meet the same radius, measured like the
/// meshes: random surface points (area-uniform, with edges, rims and poles over-weighted), the
/// samples placed by a random rigid transform and rounded to f32 as the loader does.
#[test]
fn primitives_meet_the_covering_radius() {
    use confmap::math::{DIso, DMat3, DVec3};
    use confmap::scene::primitive::Primitive;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let mut worst_ratio = 0.0f64;
    for trial in 0..cases(60).max(3) {
        let d_m = [1.0, 5.0, rng.random_range(0.5..12.0)][trial % 3];
        let r = sample::covering_radius(d_m) as f64;
        let len = |rng: &mut rand_chacha::ChaCha8Rng| {
            // Thin, comparable or large against the radius.
            r * [0.05, 1.0, rng.random_range(0.1..60.0)][rng.random_range(0..3)]
        };
        let p = match trial % 3 {
            0 => Primitive::Box {
                size: DVec3::new(len(&mut rng), len(&mut rng), len(&mut rng)),
            },
            1 => Primitive::Cylinder {
                radius: len(&mut rng),
                length: len(&mut rng),
            },
            _ => Primitive::Sphere {
                radius: len(&mut rng),
            },
        };
        let axis = DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
        let t = DIso::from_mat3_translation(
            DMat3::from_axis_angle(axis.normalize_or(DVec3::X), rng.random_range(0.0..6.3)),
            DVec3::new(rng.random(), rng.random(), rng.random()) * 900.0,
        );
        let samples: Vec<DVec3> = p
            .sample(r)
            .into_iter()
            .map(|s| t.transform_point3(s).as_vec3().as_dvec3())
            .collect();
        assert!(samples.len() as f64 <= p.estimate(r).unwrap(), "{p:?}");
        let cell = r;
        let key = |q: DVec3| {
            (
                (q.x / cell).floor() as i64,
                (q.y / cell).floor() as i64,
                (q.z / cell).floor() as i64,
            )
        };
        let mut grid: std::collections::HashMap<_, Vec<DVec3>> = Default::default();
        for &s in &samples {
            grid.entry(key(s)).or_default().push(s);
        }
        let edge = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 {
            match rng.random_range(0..5) {
                0 => 0.0,
                1 => 1.0 - 1e-12,
                _ => rng.random(),
            }
        };
        let mut worst = 0.0f64;
        for _ in 0..cases(4000) {
            let q =
                t.transform_point3(p.surface_point(rng.random(), edge(&mut rng), edge(&mut rng)));
            let (cx, cy, cz) = key(q);
            let mut best = f64::INFINITY;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for s in grid.get(&(cx + dx, cy + dy, cz + dz)).into_iter().flatten() {
                            best = best.min((*s - q).length());
                        }
                    }
                }
            }
            worst = worst.max(best);
        }
        worst_ratio = worst_ratio.max(worst / r);
        assert!(
            worst <= r,
            "trial {trial}: {p:?} at d_m {d_m}: covering radius {worst} > {r}"
        );
    }
    eprintln!("primitives: worst measured covering radius {worst_ratio:.4} × the guarantee");
}

#[test]
fn primitive_sample_counts_stay_near_the_area_bound() {
    use confmap::math::DVec3;
    use confmap::scene::primitive::Primitive;
    // A square lattice of half-diagonal r holds area 2r² a sample: counts within 2.5× of that
    // for shapes much larger than r (caps, poles and edges cost the rest).
    let r = sample::covering_radius(5.0) as f64;
    for p in [
        Primitive::Box {
            size: DVec3::new(300.0, 200.0, 100.0),
        },
        Primitive::Cylinder {
            radius: 60.0,
            length: 400.0,
        },
        Primitive::Sphere { radius: 150.0 },
    ] {
        let n = p.sample(r).len() as f64;
        let ideal = p.area() / (2.0 * r * r);
        eprintln!("{p:?}: {n} samples, {:.2} × area/(2r²)", n / ideal);
        assert!(n < 2.5 * ideal && n > ideal * 0.9, "{p:?}: {n} vs {ideal}");
    }
}
