//! Configuration blocks (issue 19): the displacement bound against f64 brute force, and the
//! block stage against the per-configuration path on whole grids (every configuration of
//! every pair table compared; differences are classified by distance, never by counts).

#[path = "common/adversarial.rs"]
mod adversarial;
mod common;

use std::path::Path;

use confmap::engine::block::{self, BlockGeometry, BlockStats};
use confmap::engine::cpu::{self, Prepared};
use confmap::engine::query::BAND_MM;
use confmap::engine::{self, BuildOptions, CODE_BAND, CODE_COLLIDE};
use confmap::math::{DIso, DVec3};
use confmap::scene::Scene;
use rand::{Rng, SeedableRng};

/// f64 world points (engine's shifted frame) of `body` at table multi-index `idx`; a joint of
/// its chain that is not a table axis (one both chains share) at index `shared[j]`.
fn world_points(
    scene: &Scene,
    prep: &Prepared,
    body: usize,
    joints: &[usize],
    idx: &[usize],
    shared: &[usize],
    pick: &[usize],
) -> Vec<DVec3> {
    let mut t = DIso::IDENTITY;
    for j in scene.chain(body) {
        let i = joints
            .iter()
            .position(|x| *x == j)
            .map_or(shared[j], |k| idx[k]);
        t *= prep.tables[j][i];
    }
    pick.iter()
        .map(|&i| t.transform_point3(prep.trees[body].points[i].as_dvec3()))
        .collect()
}

#[test]
fn block_bound_holds_against_brute_force() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let (mut checked, mut worst_ratio) = (0usize, 0.0f64);
    for seed in 0..common::cases(24) as u64 {
        let dir = tempfile::tempdir().unwrap();
        let steps: &[f64] = if seed % 2 == 0 {
            &[1.0, 2.0, 3.0, 5.0]
        } else {
            &[20.0, 30.0, 45.0]
        };
        let path = common::random_scene_steps(dir.path(), seed, steps, 8);
        let scene = Scene::load(&path).unwrap();
        let prep = Prepared::new(&scene);
        for job in engine::jobs_for(&scene, &BuildOptions::default()) {
            if job.joints.is_empty() {
                continue;
            }
            let geo = BlockGeometry::new(&scene, &prep, &job);
            let pick = |b: usize, rng: &mut rand_chacha::ChaCha8Rng| -> Vec<usize> {
                let n = prep.trees[b].points.len();
                if n <= 60 {
                    (0..n).collect()
                } else {
                    (0..60).map(|_| rng.random_range(0..n)).collect()
                }
            };
            for _ in 0..8 {
                let (pa, pb) = (pick(job.a, &mut rng), pick(job.b, &mut rng));
                let (mut lo, mut hi) = (vec![], vec![]);
                for &n in &geo.dims {
                    let a = rng.random_range(0..n);
                    let b = rng.random_range(a..n) + 1;
                    lo.push(a);
                    hi.push(b);
                }
                let mut rep = vec![0; lo.len()];
                let d_block = geo.representative(&lo, &hi, &mut rep) as f64;
                // The joints both chains share are not table axes (they move both bodies
                // alike): each configuration below gets its own random values of them, so the
                // bound is checked against that claim too.
                let at = |idx: &[usize], rng: &mut rand_chacha::ChaCha8Rng| {
                    let sh: Vec<usize> = scene
                        .joints
                        .iter()
                        .map(|j| rng.random_range(0..j.axis.count))
                        .collect();
                    (
                        world_points(&scene, &prep, job.a, &job.joints, idx, &sh, &pa),
                        world_points(&scene, &prep, job.b, &job.joints, idx, &sh, &pb),
                    )
                };
                let (a0, b0) = at(&rep, &mut rng);
                let min_of = |a: &[DVec3], b: &[DVec3]| {
                    a.iter()
                        .flat_map(|p| b.iter().map(move |q| (*p - *q).length()))
                        .fold(f64::INFINITY, f64::min)
                };
                let m0 = min_of(&a0, &b0);
                // Corners and interior samples.
                let k = lo.len();
                let mut configs: Vec<Vec<usize>> = (0..1usize << k.min(6))
                    .map(|bits| {
                        (0..k)
                            .map(|a| if bits >> a & 1 == 1 { hi[a] - 1 } else { lo[a] })
                            .collect()
                    })
                    .collect();
                for _ in 0..6 {
                    configs.push((0..k).map(|a| rng.random_range(lo[a]..hi[a])).collect());
                }
                for c in configs {
                    let (a1, b1) = at(&c, &mut rng);
                    let mut worst = 0.0f64;
                    for (i, p) in a1.iter().enumerate() {
                        for (j, q) in b1.iter().enumerate() {
                            let moved = ((*p - *q).length() - (a0[i] - b0[j]).length()).abs();
                            worst = worst.max(moved);
                        }
                    }
                    let dm = (min_of(&a1, &b1) - m0).abs();
                    assert!(
                        worst <= d_block + 1e-9 && dm <= d_block + 1e-9,
                        "{}: pair {}-{} block {lo:?}..{hi:?} at {c:?}: a sample pair's distance changed by {worst} mm (minimum by {dm}), bound D = {d_block}",
                        scene.name, scene.bodies[job.a].name, scene.bodies[job.b].name
                    );
                    if d_block > 0.0 {
                        worst_ratio = worst_ratio.max(worst / d_block);
                    }
                    checked += 1;
                }
            }
        }
    }
    eprintln!("block bound: {checked} block configurations checked; largest true change / D = {worst_ratio:.3}");
    assert!(checked > 500, "only {checked} checks");
}

/// Every pair table of `scene` by blocks and by the per-configuration path; returns the
/// configurations compared, those in the band, and the block stage's figures.
fn compare_whole(scene: &Scene, opts: &BuildOptions) -> (usize, usize, BlockStats) {
    let prep = Prepared::new(scene);
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let (mut total, mut band) = (0, 0);
    let mut stats = BlockStats::default();
    for job in engine::jobs_for(scene, opts) {
        let want = cpu::eval_pair_per_config(scene, &prep, &job, cap);
        let (got, st) =
            block::eval_pair(scene, &prep, &job, cap, &indicatif::ProgressBar::hidden());
        assert_eq!(
            st.configs() as usize,
            want.codes.len(),
            "every configuration accounted for"
        );
        stats.merge(&st);
        let g = job.grid(scene);
        for i in 0..want.codes.len() {
            let (w, b) = (want.codes[i], got.codes[i]);
            total += 1;
            if (w | b) & CODE_BAND != 0 {
                band += 1;
                continue;
            }
            let (dw, db) = match (&want.clearance, &got.clearance) {
                (Some(x), Some(y)) => (x[i], y[i]),
                _ => (f32::NAN, f32::NAN),
            };
            assert!(
                w == b && (dw == db || dw.is_nan()),
                "{} ({}{}): pair {}-{} config {:?}: per-configuration code {w} clearance {dw}, blocks code {b} clearance {db}",
                scene.name,
                if opts.clearance { "clearance" } else { "occupancy" },
                if opts.certified { ", certified" } else { "" },
                scene.bodies[job.a].name,
                scene.bodies[job.b].name,
                g.unindex(i)
            );
        }
    }
    (total, band, stats)
}

/// `clearance`: also certified and clearance builds (W1 is compared on occupancy only: its
/// per-configuration oracle is most of this file's time).
fn compare_all_modes(scene: &Scene, clearance: bool) -> (usize, usize, BlockStats) {
    let mut modes = vec![BuildOptions::default()];
    if clearance {
        modes.push(BuildOptions {
            certified: true,
            ..Default::default()
        });
        modes.push(BuildOptions {
            clearance: true,
            ..Default::default()
        });
    }
    let (mut t, mut b, mut s) = (0, 0, BlockStats::default());
    for o in &modes {
        let (t1, b1, s1) = compare_whole(scene, o);
        t += t1;
        b += b1;
        s.merge(&s1);
    }
    (t, b, s)
}

#[test]
fn blocks_equal_per_configuration_on_bundled_scenes() {
    for (path, clearance) in [
        ("meshes/double_turret/scene.toml", false),
        ("meshes/double_turret/scene_5deg.toml", true),
        ("meshes/double_turret/scene_urdf_5deg.toml", true),
        ("meshes/dual_arm_scara/scene.toml", true),
        ("meshes/dual_arm_cell/scene.toml", true),
        ("meshes/triple_turret/scene.toml", true),
    ] {
        let scene = Scene::load(Path::new(path)).unwrap();
        let (total, band, st) = compare_all_modes(&scene, clearance);
        eprintln!(
            "{path}: {total} configurations compared, {band} in the ±{BAND_MM} mm band; blocks: {} tested, {} configs settled free, {} colliding, {} queried one by one",
            st.blocks_tested, st.free_configs, st.hit_configs, st.exact_configs
        );
    }
}

#[test]
fn blocks_equal_per_configuration_on_adversarial_scenes() {
    for kind in ["turrets", "far", "plates", "scan", "coaxial"] {
        for seed in 0..2 {
            let dir = tempfile::tempdir().unwrap();
            let scene = Scene::load(&adversarial::scene(dir.path(), kind, seed)).unwrap();
            let (total, band, st) = compare_all_modes(&scene, true);
            eprintln!(
                "{}: {total} compared, {band} in the band; {} settled free, {} colliding, {} one by one",
                scene.name, st.free_configs, st.hit_configs, st.exact_configs
            );
        }
    }
}

#[test]
fn blocks_equal_per_configuration_on_random_scenes() {
    let (mut total, mut band, mut st) = (0, 0, BlockStats::default());
    for seed in 0..common::cases(30) as u64 {
        let dir = tempfile::tempdir().unwrap();
        let scene = common::random_block_scene(dir.path(), seed);
        let (t, b, s) = compare_all_modes(&scene, true);
        total += t;
        band += b;
        st.merge(&s);
    }
    eprintln!(
        "random scenes: {total} configurations compared, {band} in the band; {} settled free, {} colliding, {} one by one",
        st.free_configs, st.hit_configs, st.exact_configs
    );
    assert!(
        st.free_configs > 0 && st.hit_configs > 0,
        "both rules must fire: {st:?}"
    );
}

#[test]
fn build_by_blocks_equals_build_per_configuration() {
    // Through the whole build (fold and packing): bits and clearance.
    let scene = Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    for clearance in [false, true] {
        let opts = BuildOptions {
            clearance,
            ..Default::default()
        };
        let (a, st) = engine::build_cpu_with(&scene, &opts, engine::CpuMethod::Blocks);
        let b = engine::build_cpu_per_config(&scene, &opts);
        assert_eq!(a.band, b.band);
        assert_eq!(a.occupancy, b.occupancy);
        assert_eq!(a.clearance, b.clearance);
        assert!(st.free_configs + st.hit_configs > 0);
        assert!(a.occupancy.count_ones() > 0 && a.occupancy.count_ones() < a.occupancy.len());
        let _ = CODE_COLLIDE;
    }
}

/// A pair's table lives on the joints its chains do not share (`pairs::own_chains`); a job
/// made by hand with the shared joints as axes too gets the same values at every value of
/// them, on both paths (the panda collision-matrix test makes such jobs).
#[test]
fn shared_joints_as_axes_change_nothing() {
    let mut checked = 0;
    for seed in [0u64, 2, 4] {
        let dir = tempfile::tempdir().unwrap();
        // Even seeds: pairs with a shared chain prefix (`common::random_scene_steps`).
        let scene = common::random_block_scene(dir.path(), seed);
        let prep = Prepared::new(&scene);
        for job in engine::jobs_for(&scene, &BuildOptions::default()) {
            let mut full = scene.chain(job.a);
            full.extend(scene.chain(job.b));
            full.sort();
            full.dedup();
            if full == job.joints {
                continue;
            }
            let wide = engine::pairs::PairJob {
                joints: full.clone(),
                ..job.clone()
            };
            let own = cpu::eval_pair_per_config(&scene, &prep, &job, None);
            let og = job.grid(&scene);
            let wg = wide.grid(&scene);
            for table in [
                cpu::eval_pair_per_config(&scene, &prep, &wide, None),
                block::eval_pair(
                    &scene,
                    &prep,
                    &wide,
                    None,
                    &indicatif::ProgressBar::hidden(),
                )
                .0,
            ] {
                assert_eq!(table.codes.len(), wg.len());
                for i in 0..wg.len() {
                    let w = wg.unindex(i);
                    let o: Vec<usize> = job
                        .joints
                        .iter()
                        .map(|j| w[full.iter().position(|x| x == j).unwrap()])
                        .collect();
                    assert_eq!(
                        table.codes[i],
                        own.codes[og.index(&o)],
                        "{}: pair {}-{} at {w:?}",
                        scene.name,
                        job.a,
                        job.b
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(
        checked > 1000,
        "only {checked} configurations with shared axes checked"
    );
}

#[test]
fn a_neighbours_witness_checked_before_the_bounds_changes_no_result() {
    // `PairEval::eval_after_hit` checks the witness leaf pair before the bounds (both paths
    // use it after a hit): at every configuration of every occupancy pair table it must give
    // what `eval_from` gives from the same witness, bounds first.
    let dir = tempfile::tempdir().unwrap();
    let mut scenes = vec![Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap()];
    for kind in ["turrets", "plates", "coaxial"] {
        scenes.push(Scene::load(&adversarial::scene(dir.path(), kind, 1)).unwrap());
    }
    for seed in 0..common::cases(10) as u64 {
        let d = dir.path().join(format!("r{seed}"));
        std::fs::create_dir_all(&d).unwrap();
        scenes.push(common::random_block_scene(&d, seed));
    }
    let (mut compared, mut early) = (0u64, 0u64);
    for scene in &scenes {
        let prep = Prepared::new(scene);
        for job in engine::jobs_for(scene, &BuildOptions::default()) {
            let ev = cpu::PairEval::new(scene, &prep, &job, None);
            let g = job.grid(scene);
            let mut hint = confmap::engine::query::NO_HINT;
            let mut hit = false;
            for i in 0..g.len() {
                let idx = g.unindex(i);
                let (mut h1, mut h2) = (hint, hint);
                let want = ev.eval_from(&idx, &mut h1, None);
                let got = ev.eval_after_hit(&idx, &mut h2, None);
                assert_eq!(
                    (want.0, want.1.to_bits()),
                    (got.0, got.1.to_bits()),
                    "{}: pair {}-{} at {idx:?}",
                    scene.name,
                    job.a,
                    job.b
                );
                compared += 1;
                early += (hit && h2 == hint && want.0 & engine::CODE_DEEP != 0) as u64;
                hint = h1;
                hit = want.0 & engine::CODE_DEEP != 0;
            }
        }
    }
    eprintln!("{compared} configurations compared, {early} hits after a hit with the same witness");
    assert!(early > 0, "the witness settles some hit after a hit");
}
