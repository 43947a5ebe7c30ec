//! `cpu` against `reference` (thesis Alg. 2.1/2.2 as written) on random configurations of the
//! bundled scenes and of randomly generated small scenes: the bits must agree except inside
//! the band of `BAND_MM` around δ, which is counted and reported.

use confmap::build::{
    self, pairs, query::BAND_MM, reference, BuildOptions, CODE_BAND, CODE_COLLIDE, CODE_DEEP,
};
use confmap::cspace::Grid;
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
    let out = build::build_cpu(scene, &opts);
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
    let jobs = build::jobs_for(scene, &opts);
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
