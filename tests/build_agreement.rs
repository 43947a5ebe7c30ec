//! `cpu` against `reference` (thesis Alg. 2.1/2.2 as written) on random configurations of the
//! bundled scenes and of randomly generated small scenes: the bits must agree except inside
//! the band of `BAND_MM` around δ, which is counted and reported.

use confmap::cspace::Grid;
use confmap::engine::{
    self, pairs, query::BAND_MM, reference, BuildOptions, CODE_BAND, CODE_COLLIDE, CODE_DEEP,
};
use confmap::scene::Scene;
use rand::{Rng, SeedableRng};

fn cases(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Compare on `n` random configurations; returns (band count, compared).
fn compare(scene: &Scene, opts: BuildOptions, n: usize, seed: u64) -> (usize, usize) {
    let out = engine::build_cpu(scene, &opts);
    let g = Grid::new(scene.axes());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut picks: Vec<usize> = (0..n).map(|_| rng.random_range(0..g.len())).collect();
    // Also every colliding config near a random one is interesting: add some known collisions.
    let coll: Vec<usize> = (0..g.len())
        .filter(|&i| out.occupancy.get(i))
        .step_by(997)
        .take(n / 2)
        .collect();
    picks.extend(coll);
    let jobs = engine::jobs_for(scene, &opts);
    let cap = opts.clearance.then_some(scene.clearance_cap);
    let refs = reference::eval_many(scene, &jobs, &picks, cap);
    let mut band = 0;
    for (&i, &(code, d)) in picks.iter().zip(&refs) {
        let in_band = code & (CODE_BAND | CODE_DEEP) == CODE_BAND;
        band += in_band as usize;
        let r = code & CODE_COLLIDE != 0;
        if !in_band {
            assert_eq!(
                out.occupancy.get(i),
                r,
                "{}: config {:?}: cpu {} reference {} (d = {d})",
                scene.name,
                g.unindex(i),
                out.occupancy.get(i),
                r
            );
        }
        if let Some(c) = &out.clearance {
            let want = d.min(scene.clearance_cap) as f32;
            let got = c[i].to_f32();
            let tol = half::f16::from_f32(want).to_f32().abs() * 0.0
                + (want * 2f32.powi(-11)).max(1e-3)
                + BAND_MM;
            assert!(
                (got - want).abs() <= tol,
                "{}: config {:?}: clearance cpu {got} reference {want}",
                scene.name,
                g.unindex(i)
            );
        }
    }
    let _ = pairs::jobs;
    (band, picks.len())
}

#[test]
fn cpu_matches_reference_on_bundled_scenes() {
    for (path, n) in [
        ("meshes/double_turret/scene_5deg.toml", cases(150)),
        ("meshes/dual_arm_scara/scene.toml", cases(150)),
    ] {
        let scene = Scene::load(std::path::Path::new(path)).unwrap();
        for (clearance, certified) in [(false, false), (true, false), (false, true)] {
            let (band, total) = compare(
                &scene,
                BuildOptions {
                    clearance,
                    certified,
                    progress: false,
                },
                n,
                11,
            );
            eprintln!("{path} clearance={clearance} certified={certified}: {total} configurations compared, {band} in the ±{BAND_MM} mm band");
        }
    }
}

/// A random small scene: a few revolute joints (some sharing a parent, so pair chains
/// overlap), random boxes on them and fixed ones, coarse grids.
fn random_scene(dir: &std::path::Path, rng: &mut impl Rng, k: usize) -> std::path::PathBuf {
    use std::fmt::Write;
    let mut s = format!(
        "name = \"random{k}\"\nsafe_distance = {:.2}\npoint_spacing = 4.0\nclearance_cap = 40.0\n",
        rng.random_range(3.5..9.0)
    );
    let nj = rng.random_range(1..=3);
    for j in 0..nj {
        let parent = if j == 0 || rng.random_bool(0.3) {
            "world".to_string()
        } else {
            format!("j{}", rng.random_range(0..j))
        };
        let wrap = rng.random_bool(0.5);
        let (min, step, count) = if wrap {
            (0.0, 360.0 / rng.random_range(6..14) as f64, 0)
        } else {
            (
                rng.random_range(-60..0) as f64,
                rng.random_range(5..25) as f64,
                rng.random_range(3..9),
            )
        };
        let max = if wrap {
            360.0 - step
        } else {
            min + step * (count - 1) as f64
        };
        let ax: [f64; 3] = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        let pv: [f64; 3] = [
            rng.random_range(-30.0..30.0),
            rng.random_range(-30.0..30.0),
            rng.random_range(-30.0..30.0),
        ];
        writeln!(s, "[[joint]]\nname = \"j{j}\"\nparent = \"{parent}\"\naxis = {ax:?}\npivot = {pv:?}\nmin = {min}\nmax = {max}\nstep = {step}\nwrap = {wrap}\n").unwrap();
    }
    let nb = rng.random_range(2..=4);
    for b in 0..nb {
        let joint = if b == 0 || rng.random_bool(0.7) {
            format!("j{}", rng.random_range(0..nj))
        } else {
            "world".into()
        };
        let lo: [f32; 3] = [
            rng.random_range(-60.0..30.0),
            rng.random_range(-60.0..30.0),
            rng.random_range(-60.0..30.0),
        ];
        let sz: [f32; 3] = [
            rng.random_range(2.0..50.0),
            rng.random_range(2.0..50.0),
            rng.random_range(2.0..20.0),
        ];
        let mesh = dir.join(format!("b{b}.obj"));
        let mut obj = String::new();
        for i in 0..8 {
            let c = |a: usize| {
                if i & (1 << a) == 0 {
                    lo[a]
                } else {
                    lo[a] + sz[a]
                }
            };
            writeln!(obj, "v {} {} {}", c(0), c(1), c(2)).unwrap();
        }
        for f in [
            "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
        ] {
            writeln!(obj, "f {f}").unwrap();
        }
        std::fs::write(&mesh, obj).unwrap();
        writeln!(
            s,
            "[[body]]\nname = \"B{b}\"\njoint = \"{joint}\"\nmesh = \"b{b}.obj\"\n"
        )
        .unwrap();
    }
    let p = dir.join("scene.toml");
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn cpu_matches_reference_on_random_scenes() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let (mut band, mut total, mut scenes) = (0, 0, 0);
    for k in 0..cases(24) {
        let d = tempfile::tempdir().unwrap();
        let p = random_scene(d.path(), &mut rng, k);
        let scene = Scene::load(&p).unwrap();
        if scene.pairs.is_empty() {
            continue;
        }
        scenes += 1;
        for (clearance, certified) in [(false, false), (true, false), (false, true)] {
            let (b, t) = compare(
                &scene,
                BuildOptions {
                    clearance,
                    certified,
                    progress: false,
                },
                60,
                k as u64,
            );
            band += b;
            total += t;
        }
    }
    eprintln!("random scenes: {scenes} scenes, {total} configurations compared, {band} in the ±{BAND_MM} mm band");
    assert!(scenes > 0);
}

#[test]
fn moves_between_adjacent_free_certified_cells_are_free() {
    // Sample the straight joint-space segment between adjacent free certified cells densely
    // with the reference at off-grid angles: nothing may come within δ.
    let scene = Scene::load(std::path::Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    let out = engine::build_cpu(
        &scene,
        &BuildOptions {
            certified: true,
            ..Default::default()
        },
    );
    let plain = engine::build_cpu(&scene, &BuildOptions::default());
    assert!(out.occupancy.count_ones() >= plain.occupancy.count_ones());
    let g = Grid::new(scene.axes());
    let jobs = engine::jobs_for(&scene, &BuildOptions::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
    let mut checked = 0;
    // Prefer cells next to obstacles: free certified cells with an occupied plain neighbour
    // two steps away are where a grid-only map would be optimistic.
    while checked < cases(40) {
        let i = rng.random_range(0..g.len());
        if out.occupancy.get(i) {
            continue;
        }
        let idx = g.unindex(i);
        let mut nb = idx.clone();
        let mut moved = false;
        for (k, ax) in scene.axes().iter().enumerate() {
            if let Some(j) = ax.offset(idx[k], rng.random_range(-1i64..=1) as isize) {
                moved |= j != idx[k];
                nb[k] = j;
            }
        }
        if !moved || out.occupancy.get(g.index(&nb)) {
            continue;
        }
        let (a0, a1) = (g.angles(&idx), g.angles(&nb));
        for s in 0..=8 {
            let f = s as f64 / 8.0;
            let ang: Vec<f64> = scene
                .axes()
                .iter()
                .enumerate()
                .map(|(k, ax)| {
                    let d = ax.delta(idx[k], nb[k]) as f64 * ax.step;
                    a0[k] + d * f
                })
                .collect();
            let (code, d) = reference::eval_angles(&scene, &jobs, &ang, None);
            assert_eq!(
                code & CODE_COLLIDE,
                0,
                "move {a0:?} → {a1:?} collides at {ang:?} (d = {d})"
            );
        }
        checked += 1;
    }
}
