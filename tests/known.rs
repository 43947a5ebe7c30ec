//! Configurations settled by another pair (`engine::known`): occupancy builds skip, in each
//! pair table, the configurations an earlier table on a subset of its joints says deep. The
//! whole build must not change: bits, band count and the "collides everywhere" pairs equal
//! the per-configuration path's (which skips nothing) on whole grids, on both backends.

#[path = "common/adversarial.rs"]
mod adversarial;
mod common;

use std::path::Path;

use confmap::engine::known::{self, CODE_KNOWN};
use confmap::engine::pairs::PairJob;
use confmap::engine::{self, BuildOptions, BuildOutput, PairTable, CODE_COLLIDE, CODE_DEEP};
use confmap::scene::Scene;

fn same_build(what: &str, a: &BuildOutput, b: &BuildOutput) {
    assert_eq!(a.occupancy, b.occupancy, "{what}: bits");
    assert_eq!(a.band, b.band, "{what}: band count");
    assert_eq!(
        a.always_colliding, b.always_colliding,
        "{what}: colliding everywhere"
    );
}

/// Occupancy and certified builds of `scene` by blocks (skipping) and per configuration;
/// returns the configurations skipped.
fn compare(scene: &Scene) -> u64 {
    let mut known = 0;
    for certified in [false, true] {
        let opts = BuildOptions {
            certified,
            ..Default::default()
        };
        let (a, st) = engine::build_cpu_with(scene, &opts, engine::CpuMethod::Blocks);
        let b = engine::build_cpu_per_config(scene, &opts);
        same_build(&format!("{} (certified {certified})", scene.name), &a, &b);
        known += st.known_configs;
    }
    known
}

#[test]
fn clearance_builds_skip_nothing() {
    // Every configuration stores the minimum over the pairs: no pair may be left out.
    let scene = Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    let opts = BuildOptions {
        clearance: true,
        ..Default::default()
    };
    let (_, st) = engine::build_cpu_with(&scene, &opts, engine::CpuMethod::Blocks);
    assert_eq!(st.known_configs, 0, "clearance skipped");
    assert!(compare(&scene) > 0, "occupancy skips on the same scene");
}

#[test]
fn builds_that_skip_settled_configurations_equal_per_configuration_builds() {
    let mut total = 0;
    for path in [
        "meshes/double_turret/scene_5deg.toml",
        "meshes/double_turret/scene_urdf_5deg.toml",
        "meshes/dual_arm_scara/scene.toml",
        "meshes/dual_arm_cell/scene.toml",
        "meshes/triple_turret/scene.toml",
    ] {
        let scene = Scene::load(Path::new(path)).unwrap();
        let t0 = std::time::Instant::now();
        let k = compare(&scene);
        eprintln!(
            "{path} ({:.1} s): {k} pair-table configurations settled by earlier pairs",
            t0.elapsed().as_secs_f64()
        );
        total += k;
    }
    for kind in ["turrets", "far", "plates", "scan", "coaxial"] {
        for seed in 0..2 {
            let dir = tempfile::tempdir().unwrap();
            let scene = Scene::load(&adversarial::scene(dir.path(), kind, seed)).unwrap();
            total += compare(&scene);
        }
    }
    let mut random = 0;
    for seed in 0..common::cases(30) as u64 {
        let dir = tempfile::tempdir().unwrap();
        let scene = common::random_block_scene(dir.path(), seed);
        random += compare(&scene);
    }
    eprintln!("random scenes: {random} configurations settled by earlier pairs");
    assert!(
        total > 0 && random > 0,
        "the skip must fire: bundled and adversarial {total}, random {random}"
    );
}

/// The driver on synthetic tables: a pair on joints {0, 1} deep at some configurations, then
/// pairs on {0, 1, 2, 3} (a superset) and {2, 3} (not one). The superset pair is offered exactly
/// the configurations over deep ones; the other is offered nothing; a pair that collides
/// wherever it looked is evaluated again without skipping, so its own table says so.
#[test]
fn the_driver_offers_exactly_the_settled_configurations() {
    let scene = Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    let job = |joints: Vec<usize>, a: usize| PairJob {
        a,
        b: a + 1,
        joints,
        thr: 5.0,
    };
    let jobs = vec![
        job(vec![0, 1, 2, 3], 0), // evaluated last: the largest
        job(vec![0, 1], 2),
        job(vec![2, 3], 4),
    ];
    let dims =
        |j: &[usize]| -> Vec<usize> { j.iter().map(|&k| scene.joints[k].axis.count).collect() };
    let small = dims(&[0, 1]);
    let deep_small = |i0: usize, i1: usize| (i0 * 7 + i1 * 3).is_multiple_of(11);
    for collide_elsewhere in [false, true] {
        let mut calls: Vec<(Vec<usize>, bool)> = Vec::new();
        let Ok(tables) = known::eval_tables(&scene, &jobs, &[], true, &[], |j, kn| {
            calls.push((j.joints.clone(), kn.is_some()));
            let d = dims(&j.joints);
            let n: usize = d.iter().product();
            let mut idx = vec![0; d.len()];
            let codes: Vec<u8> = (0..n)
                .map(|i| {
                    if j.joints == [0, 1] {
                        let (i0, i1) = (i / small[1], i % small[1]);
                        return if deep_small(i0, i1) {
                            CODE_COLLIDE | CODE_DEEP
                        } else {
                            0
                        };
                    }
                    match kn {
                        Some(k) if k.deep_at(i, &d, &mut idx) => {
                            // Offered: it must lie over a deep configuration of {0, 1}.
                            assert!(deep_small(idx[0], idx[1]), "{:?} offered wrongly", idx);
                            CODE_KNOWN
                        }
                        _ => {
                            if j.joints == [0, 1, 2, 3] && kn.is_some() {
                                // Not offered: no deep configuration under it.
                                let mut ix = vec![0; 4];
                                let mut r = i;
                                for (x, &dd) in ix.iter_mut().zip(&d).rev() {
                                    *x = r % dd;
                                    r /= dd;
                                }
                                assert!(!deep_small(ix[0], ix[1]), "{ix:?} not offered");
                            }
                            if collide_elsewhere {
                                CODE_COLLIDE
                            } else {
                                0
                            }
                        }
                    }
                })
                .collect();
            let skipped = codes.iter().filter(|&&c| c == CODE_KNOWN).count() as u64;
            let t = PairTable {
                joints: j.joints.clone(),
                codes,
                clearance: None,
                pair: Some((j.a, j.b)),
            };
            Ok::<_, std::convert::Infallible>((t, skipped))
        });
        // Order: smallest first; only the superset pair is offered anything.
        let offered: Vec<(Vec<usize>, bool)> = calls.clone();
        assert_eq!(offered[0], (vec![0, 1], false));
        assert_eq!(offered[1], (vec![2, 3], false));
        assert_eq!(offered[2], (vec![0, 1, 2, 3], true));
        let big = &tables[0];
        let skipped = big.codes.iter().filter(|&&c| c == CODE_KNOWN).count();
        if collide_elsewhere {
            // Collides wherever it looked: evaluated again, nothing skipped in its table.
            assert_eq!(offered.len(), 4, "{offered:?}");
            assert_eq!(offered[3], (vec![0, 1, 2, 3], false));
            assert_eq!(skipped, 0);
            assert_eq!(
                engine::always_colliding(&tables),
                Some(vec![(0, 1), (4, 5)])
            );
        } else {
            assert_eq!(offered.len(), 3);
            let deep: usize = (0..small[0])
                .flat_map(|a| (0..small[1]).map(move |b| (a, b)))
                .filter(|&(a, b)| deep_small(a, b))
                .count();
            assert_eq!(skipped, deep * big.codes.len() / (small[0] * small[1]));
        }
        // Tables come back in the jobs' order.
        let order: Vec<Vec<usize>> = tables.iter().map(|t| t.joints.clone()).collect();
        assert_eq!(order, vec![vec![0, 1, 2, 3], vec![0, 1], vec![2, 3]]);
    }
}

/// The gpu backend skips the same way (survivors the block stage leaves that an earlier table
/// settled are not sent) and its bits equal the cpu backend's.
#[cfg(feature = "gpu")]
#[test]
fn gpu_builds_that_skip_equal_cpu_builds() {
    let mut ran = 0;
    for &(name, backends) in common::BACKENDS {
        let Some(ctx) = common::context(name, backends) else {
            continue;
        };
        let mut known = 0;
        for path in [
            "meshes/double_turret/scene_5deg.toml",
            "meshes/dual_arm_scara/scene.toml",
        ] {
            let scene = Scene::load(Path::new(path)).unwrap();
            let opts = BuildOptions::default();
            let (g, st) = confmap::gpu::build::build_gpu_stats(&scene, &opts, &ctx, false).unwrap();
            let c = engine::build_cpu_per_config(&scene, &opts);
            same_build(&format!("{path} on {name}"), &g, &c);
            known += st.blocks.known_configs;
        }
        eprintln!("gpu {name}: {known} configurations settled by earlier pairs");
        assert!(known > 0, "{name}: the skip must fire");
        ran += 1;
    }
    if common::require_gpu() {
        assert_eq!(ran, 2, "CONFMAP_REQUIRE_GPU=1 needs both software adapters");
    }
}

#[test]
fn every_order_of_tables_on_the_same_joints_gives_the_same_build() {
    // `probe_rank` only reorders the tables on the same joints; what each skips changes, the
    // fold may not: probe order, its reverse and seeded shuffles against the per-configuration
    // build.
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let scene = Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    let opts = BuildOptions::default();
    let want = engine::build_cpu_per_config(&scene, &opts);
    let prep = engine::cpu::Prepared::for_build(&scene, false);
    let jobs = engine::jobs_for(&scene, &opts);
    let probe = known::probe_rank_from(&scene, &prep, &jobs, 0);
    assert!(probe.iter().any(|&r| r > 0), "the probe ranks the groups");
    assert_eq!(
        known::probe_rank(&scene, &prep, &jobs),
        vec![0; jobs.len()],
        "groups this small keep scene order"
    );
    let mut group_sizes = std::collections::HashMap::new();
    for j in &jobs {
        *group_sizes.entry(j.joints.clone()).or_insert(0) += 1;
    }
    assert!(
        group_sizes.values().any(|&n| n > 2),
        "a group of tables on the same joints to reorder"
    );
    let mut ranks = vec![
        probe.clone(),
        probe.iter().map(|r| jobs.len() - r).collect(),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    for _ in 0..3 {
        let mut r: Vec<usize> = (0..jobs.len()).collect();
        r.shuffle(&mut rng);
        ranks.push(r);
    }
    let mut skipped = Vec::new();
    let fold = |tables: known::Merged| {
        let t0 = std::time::Instant::now();
        engine::finish(&scene, tables, None, t0, "cpu", None, false)
    };
    for rank in &ranks {
        let mut n = 0;
        let mut eval = |j: &engine::pairs::PairJob, kn: Option<&known::Known>| {
            let hidden = indicatif::ProgressBar::hidden();
            let (t, st) = engine::block::eval_pair_known(&scene, &prep, j, None, kn, &hidden);
            n += st.known_configs;
            Ok::<_, std::convert::Infallible>((t, st.known_configs))
        };
        // Each pair's own table, and the tables merged per joint set as they come.
        let Ok(tables) = known::eval_tables(&scene, &jobs, &[], true, rank, &mut eval);
        let got = fold(known::Merged::of(tables));
        same_build(&format!("rank {rank:?}"), &got, &want);
        let Ok(merged) = known::eval_tables_merged(&scene, &jobs, &[], true, rank, &mut eval);
        assert!(
            merged.tables.len() < jobs.len(),
            "tables on the same joints merged"
        );
        same_build(&format!("rank {rank:?}, merged"), &fold(merged), &want);
        skipped.push(n / 2);
    }
    eprintln!("configurations skipped per order (probe, reverse, shuffles): {skipped:?}");
    assert!(skipped.iter().all(|&n| n > 0), "every order skips some");
}
