//! Issue 9, item 4: on adversarial scenes (`common/adversarial.rs`: axis-aligned boxes and
//! cylinders, parallel plates grazing at δ, coaxial shafts, far-from-origin copies, dense
//! noisy scans with duplicates, δ = d_m), WHOLE grids of every backend — `cpu`, and `gpu` on
//! both software adapters with both kernels (threshold for occupancy, min-distance for
//! clearance) — against `reference` (thesis Alg. 2.1/2.2 in f64). Every bit that differs from
//! the reference is classified by the reference's own distance: inside the ±BAND_MM band
//! around δ it is allowed (and counted), anywhere else it is a missed or a false collision,
//! and there must be none. Never a comparison of colliding counts.
#![cfg(feature = "gpu")]

#[path = "common/adversarial.rs"]
mod adversarial;
mod common;

use confmap::cspace::Grid;
use confmap::engine::{self, query::BAND_MM, reference, BuildOptions, BuildOutput};
use confmap::scene::Scene;

#[derive(Default, Debug, Clone, Copy)]
struct Tally {
    configs: usize,
    colliding: usize,
    band: usize,
    missed: usize,
    false_hits: usize,
}

/// Classify `out`'s bits against the reference's (bit, distance) per configuration.
fn classify(scene: &Scene, what: &str, out: &BuildOutput, refs: &[(bool, f64)], t: &mut Tally) {
    let delta = scene.safe_distance;
    let g = Grid::new(scene.axes());
    for (i, &(rbit, d)) in refs.iter().enumerate() {
        let bit = out.occupancy.get(i);
        t.configs += 1;
        t.colliding += bit as usize;
        if bit == rbit {
            continue;
        }
        if (d - delta).abs() <= BAND_MM as f64 {
            t.band += 1;
            continue;
        }
        if rbit {
            t.missed += 1;
        } else {
            t.false_hits += 1;
        }
        eprintln!(
            "VIOLATION {}: {what}: config {:?}: bit {bit}, reference {rbit} at distance {d:.6} (δ = {delta})",
            scene.name,
            g.unindex(i)
        );
    }
    if let Some(c) = &out.clearance {
        // Clearance: the stored f16 within its rounding (and the band) of the reference.
        for (i, &(_, d)) in refs.iter().enumerate() {
            let want = d.min(scene.clearance_cap) as f32;
            let got = c[i].to_f32();
            let tol = want.abs() * 2f32.powi(-10) + 2.0 * BAND_MM;
            assert!(
                (got - want).abs() <= tol,
                "{}: {what}: config {:?}: clearance {got}, reference {want}",
                scene.name,
                g.unindex(i)
            );
        }
    }
}

#[test]
fn every_backend_matches_the_reference_on_whole_adversarial_grids() {
    common::ensure_runtime_dir();
    let dir = tempfile::tempdir().unwrap();
    let seeds = common::cases(1) as u64;
    let ctxs: Vec<(&str, confmap::gpu::GpuContext)> = common::BACKENDS
        .iter()
        .filter_map(|&(n, b)| common::context(n, b).map(|c| (n, c)))
        .collect();
    let mut rows = Vec::new();
    let mut total = Tally::default();
    for kind in adversarial::KINDS {
        for seed in 0..seeds {
            let t0 = std::time::Instant::now();
            let path = adversarial::scene(dir.path(), kind, 900 + seed);
            let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{kind}/{seed}: {e}"));
            let n = Grid::new(scene.axes()).len();
            let occ = BuildOptions {
                clearance: false,
                certified: false,
                progress: false,
            };
            let clr = BuildOptions {
                clearance: true,
                ..occ
            };
            // The reference's exact distance (capped well above δ) for every configuration.
            let jobs = engine::jobs_for(&scene, &occ);
            let all: Vec<usize> = (0..n).collect();
            let cap = scene.clearance_cap.max(scene.safe_distance + 10.0);
            let refs: Vec<(bool, f64)> = reference::eval_many(&scene, &jobs, &all, Some(cap))
                .into_iter()
                .map(|(code, d)| (code & engine::CODE_COLLIDE != 0, d))
                .collect();
            let t_ref = t0.elapsed().as_secs_f64();
            let near = refs
                .iter()
                .filter(|r| (r.1 - scene.safe_distance).abs() <= 0.05)
                .count();
            let mut runs: Vec<(String, BuildOutput)> = vec![
                ("cpu".into(), engine::build_cpu(&scene, &occ)),
                ("cpu+clearance".into(), engine::build_cpu(&scene, &clr)),
            ];
            for (name, ctx) in &ctxs {
                for (o, tag) in [(occ, "threshold"), (clr, "min-distance")] {
                    let out = confmap::gpu::build::build_gpu(&scene, &o, ctx)
                        .unwrap_or_else(|e| panic!("{}: gpu {name} {tag}: {e}", scene.name));
                    runs.push((format!("gpu-{name} {tag}"), out));
                }
            }
            let mut t = Tally::default();
            for (what, out) in &runs {
                let mut one = Tally::default();
                classify(&scene, what, out, &refs, &mut one);
                t.configs += one.configs;
                t.colliding += one.colliding;
                t.band += one.band;
                t.missed += one.missed;
                t.false_hits += one.false_hits;
            }
            let ref_coll = refs.iter().filter(|r| r.0).count();
            rows.push(format!(
                "{:<22} {:>6} configs, {:>6} points, {:>6} colliding (reference), {:>5} within 0.05 mm of δ, {} runs: band {}, missed {}, false {} (reference {:.1} s, all {:.1} s)",
                scene.name, n, scene.point_count(), ref_coll, near, runs.len(), t.band, t.missed, t.false_hits, t_ref, t0.elapsed().as_secs_f64()
            ));
            eprintln!("{}", rows.last().unwrap());
            // Not vacuous: some collisions, and either some free configurations or many near δ.
            assert!(
                ref_coll > 0 && (ref_coll < n || near > 0),
                "{}: scene too tame ({ref_coll} of {n} colliding, {near} near δ)",
                scene.name
            );
            total.configs += t.configs;
            total.band += t.band;
            total.missed += t.missed;
            total.false_hits += t.false_hits;
        }
    }
    eprintln!("\nadversarial suite ({} GPU adapters):", ctxs.len());
    for r in &rows {
        eprintln!("  {r}");
    }
    eprintln!(
        "  total: {} configuration results compared, band {}, missed {}, false {}",
        total.configs, total.band, total.missed, total.false_hits
    );
    assert_eq!(total.missed, 0, "missed collisions");
    assert_eq!(total.false_hits, 0, "false collisions");
    if common::require_gpu() {
        assert_eq!(
            ctxs.len(),
            2,
            "CONFMAP_REQUIRE_GPU=1 needs both software adapters"
        );
    }
}
