//! GPU against CPU, on both software backends (Vulkan/lavapipe and GL/llvmpipe) in one run:
//! every bundled scene and seeded random small scenes, occupancy and clearance. Bits must be
//! identical except configurations whose distance lies within `BAND_MM` of the threshold
//! (counted, printed, and below 1e-4 of all configurations); clearance within f16 rounding
//! plus 1e-3 mm. Random scenes run with tiny batches and a tiny dispatch width, so batching and
//! the 2-D dispatch are exercised, and each batch is also checked against the kernel's CPU
//! twin, the block stage's survivors against a brute-force traversal of every configuration.
#![cfg(feature = "gpu")]

#[path = "common/adversarial.rs"]
mod adversarial;
mod common;

use std::path::Path;

use confmap::engine::{
    self, combine, cpu, query::BAND_MM, BuildOptions, PairTable, CODE_BAND, CODE_COLLIDE, CODE_DEEP,
};
use confmap::gpu::pack::{PairPlan, ScenePack};
use confmap::gpu::pair_query::{self, Buffers, Mode, PairKernel};
use confmap::gpu::{twin_pair_query, GpuContext};
use confmap::scene::Scene;

fn in_band(c: u8) -> bool {
    c & (CODE_BAND | CODE_DEEP) == CODE_BAND
}

/// GPU pair tables against the `cpu` backend's, whole tables: codes identical unless either
/// is in the band around δ, clearance within 1e-5 relative plus 1e-3 mm (both f32 here).
/// Returns the configurations in the band.
fn assert_tables_agree(name: &str, got: &[PairTable], want: &[PairTable]) -> usize {
    assert_eq!(got.len(), want.len(), "{name}: pair tables");
    let mut band = 0;
    for (g, c) in got.iter().zip(want) {
        assert_eq!(g.codes.len(), c.codes.len(), "{name}: table length");
        for (i, (&a, &b)) in g.codes.iter().zip(&c.codes).enumerate() {
            if in_band(a) || in_band(b) {
                band += 1;
            } else {
                assert_eq!(a, b, "{name}: config {i}");
            }
        }
        assert_eq!(
            g.clearance.is_some(),
            c.clearance.is_some(),
            "{name}: clearance"
        );
        if let (Some(x), Some(y)) = (g.clearance.as_ref(), c.clearance.as_ref()) {
            for (i, (a, b)) in x.iter().zip(y).enumerate() {
                assert!(
                    (a - b).abs() <= b.abs() * 1e-5 + 1e-3,
                    "{name}: config {i}: clearance {a} vs {b}"
                );
            }
        }
    }
    band
}

/// The build options and the `cpu` backend's pair tables of `scene`, with or without clearance.
fn cpu_tables(
    scene: &Scene,
    prep: &cpu::Prepared,
    clearance: bool,
) -> (BuildOptions, Vec<PairTable>) {
    let opts = BuildOptions {
        clearance,
        certified: false,
        progress: false,
    };
    let cap = clearance.then_some(scene.clearance_cap as f32);
    let want = engine::jobs_for(scene, &opts)
        .iter()
        .map(|j| cpu::eval_pair(scene, prep, j, cap))
        .collect();
    (opts, want)
}

fn full(scene: &Scene, tables: Vec<PairTable>, cap: Option<f32>) -> PairTable {
    let all: Vec<usize> = (0..scene.joints.len()).collect();
    combine::fold(scene, tables, &all, cap)
}

/// Every grid step doubled (where the axis allows): a quarter of the configurations per pair
/// of axes, for the slow clearance runs on software adapters.
fn coarsen(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    for j in &mut s.joints {
        let a = &mut j.axis;
        if a.wrap && a.count % 2 == 0 {
            a.count /= 2;
            a.step *= 2.0;
        } else if !a.wrap && a.count % 2 == 1 && a.count > 1 {
            a.count = (a.count - 1) / 2 + 1;
            a.step *= 2.0;
        }
    }
    s
}

/// Compare the folded GPU and CPU tables of `scene`; returns (band, configurations).
fn compare(ctx: &GpuContext, scene: &Scene, clearance: bool) -> (usize, usize) {
    let opts = BuildOptions {
        clearance,
        certified: false,
        progress: false,
    };
    let cap = clearance.then_some(scene.clearance_cap as f32);
    let prep = cpu::Prepared::new(scene);
    let cpu_tables: Vec<PairTable> = engine::jobs_for(scene, &opts)
        .iter()
        .map(|j| cpu::eval_pair(scene, &prep, j, cap))
        .collect();
    let gpu_tables = confmap::gpu::build::pair_tables(scene, &opts, ctx)
        .unwrap_or_else(|e| panic!("{}: gpu failed: {e}", scene.name));
    if clearance {
        // The build path too: there each survivor's search is bounded by the earlier tables'
        // clearance (`engine::known`, the kernel's levels), so its own table holds less.
        let g = confmap::gpu::build::build_gpu(scene, &opts, ctx)
            .unwrap_or_else(|e| panic!("{}: gpu build failed: {e}", scene.name));
        let c = engine::build_cpu(scene, &opts);
        let (gc, cc) = (g.clearance.as_ref().unwrap(), c.clearance.as_ref().unwrap());
        for i in 0..cc.len() {
            let (x, y) = (gc[i].to_f32(), cc[i].to_f32());
            // f16 rounding of values within the f32 tolerance below.
            let tol = y.abs() * 2f32.powi(-10) + 2e-3;
            assert!(
                (x - y).abs() <= tol,
                "{} ({}): build: config {i}: clearance cpu {y} gpu {x}",
                scene.name,
                ctx.describe()
            );
            if (y - scene.safe_distance as f32).abs() > 2e-3 {
                assert_eq!(
                    g.occupancy.get(i),
                    c.occupancy.get(i),
                    "{} ({}): build: config {i}",
                    scene.name,
                    ctx.describe()
                );
            }
        }
    }
    let (c, g) = (full(scene, cpu_tables, cap), full(scene, gpu_tables, cap));
    assert_eq!(c.codes.len(), g.codes.len());
    let mut band = 0;
    for i in 0..c.codes.len() {
        if in_band(c.codes[i]) || in_band(g.codes[i]) {
            band += 1;
            continue;
        }
        assert_eq!(
            c.codes[i] & CODE_COLLIDE,
            g.codes[i] & CODE_COLLIDE,
            "{} ({}): config {i}: cpu code {} gpu code {}",
            scene.name,
            ctx.describe(),
            c.codes[i],
            g.codes[i]
        );
    }
    if let (Some(cc), Some(gc)) = (&c.clearance, &g.clearance) {
        for i in 0..cc.len() {
            let tol = cc[i].abs() * 2f32.powi(-11) + 1e-3;
            assert!(
                (cc[i] - gc[i]).abs() <= tol,
                "{} ({}): config {i}: clearance cpu {} gpu {}",
                scene.name,
                ctx.describe(),
                cc[i],
                gc[i]
            );
        }
    }
    (band, c.codes.len())
}

/// Every batch of every pair against the CPU twin of the kernel, and the block stage's
/// survivors against brute force: every configuration the twin's traversal finds near (a
/// code, or clearance below the cap) must be a survivor (what is left out is stored free and
/// saturated). Returns how many pairs had interleaved joints (scattered tables) and shared
/// chain prefixes (reduced tables), and how many batches their pose windows cut.
fn compare_twin(ctx: &GpuContext, scene: &Scene, clearance: bool) -> (usize, usize, usize) {
    let opts = BuildOptions {
        clearance,
        certified: false,
        progress: false,
    };
    let cap = clearance.then_some(scene.clearance_cap as f32);
    let mode = if clearance {
        Mode::MinDistance
    } else {
        Mode::Threshold
    };
    let (mut scattered, mut reduced, mut windowed) = (0, 0, 0);
    let prep = cpu::Prepared::with_leaf(scene, confmap::gpu::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    let max = pair_query::max_tile(ctx, mode);
    let bufs = Buffers::new(ctx, &pack, max, mode).unwrap();
    let hidden = indicatif::ProgressBar::hidden();
    for job in engine::jobs_for(scene, &opts) {
        let plan = PairPlan::new(scene, &prep, &pack, &job, cap);
        scattered += plan.scatter.is_some() as usize;
        // Chains that share a prefix: the table lives on the rest (`pairs::own_chains`).
        let (ca, cb) = (scene.chain(job.a), scene.chain(job.b));
        reduced += ca.iter().any(|j| cb.contains(j)) as usize;
        let (surv, st) = plan.survivors(scene, &prep, &job, cap, &hidden);
        assert_eq!(
            st.configs(),
            plan.len() as u64,
            "{}: blocks cover the table",
            scene.name
        );
        assert!(
            surv.windows(2).all(|w| w[0] < w[1]),
            "survivors sorted, distinct"
        );
        // Brute force over the whole table: the twin's traversal of every configuration.
        let all: Vec<u32> = (0..plan.len() as u32).collect();
        let t = twin_pair_query::run_survivors(&prep.trees, &plan, &plan.params, &all, None, mode);
        let is_surv: std::collections::HashSet<u32> = surv.iter().copied().collect();
        for k in 0..plan.len() {
            let near =
                t.codes[k] != 0 || t.clearance.as_ref().is_some_and(|c| c[k] < plan.params.cap);
            assert!(
                !near || is_surv.contains(&(k as u32)),
                "{}: the block stage dropped pair {}-{} config {k} (code {})",
                scene.name,
                job.a,
                job.b,
                t.codes[k]
            );
        }
        let k = PairKernel::new(ctx, &bufs, &plan, mode).unwrap();
        windowed +=
            k.batches(&surv).len() - pair_query::batches(&surv, max, plan.nb, usize::MAX).len();
        for batch in k.batches(&surv) {
            // Clearance: levels of every kind (none, below the floor thr + 2·band, between it
            // and the cap, past the cap), as an earlier pair's table gives them in a build.
            let levels: Option<Vec<f32>> = clearance.then(|| {
                let (thr, cap) = (plan.params.thr, plan.params.cap);
                let pick = [
                    f32::INFINITY,
                    0.0,
                    thr + 0.5,
                    0.3 * cap,
                    0.7 * cap,
                    2.0 * cap,
                ];
                batch
                    .iter()
                    .map(|&k| pick[k as usize % pick.len()])
                    .collect()
            });
            let g = k
                .run_survivors(batch, levels.as_deref(), &mut |_| {})
                .unwrap();
            let tw = twin_pair_query::run_survivors(
                &prep.trees,
                &plan,
                &plan.params,
                batch,
                levels.as_deref(),
                mode,
            );
            assert_eq!(g.survivors, tw.survivors);
            for i in 0..batch.len() {
                let (a, b) = (g.codes[i], tw.codes[i]);
                if !(in_band(a) || in_band(b)) {
                    assert_eq!(
                        a, b,
                        "{}: twin: pair {}-{} config {}",
                        scene.name, job.a, job.b, batch[i]
                    );
                }
                if let (Some(x), Some(y)) = (&g.clearance, &tw.clearance) {
                    assert!((x[i] - y[i]).abs() <= y[i].abs() * 1e-5 + 1e-3);
                }
            }
        }
    }
    (scattered, reduced, windowed)
}

#[test]
fn gpu_matches_cpu_on_bundled_and_random_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let n_random = common::cases(6);
    let mut bundled: Vec<Scene> = Vec::new();
    for p in [
        "meshes/double_turret/scene_5deg.toml",
        "meshes/dual_arm_scara/scene.toml",
        "meshes/triple_turret/scene.toml",
    ] {
        let s = Scene::load(Path::new(p)).unwrap();
        if s.groups.is_empty() {
            bundled.push(s);
        } else {
            bundled.extend(s.groups.iter().map(|g| s.group_scene(g)));
        }
    }
    let random: Vec<Scene> = (0..n_random as u64)
        .map(|seed| Scene::load(&common::random_scene(dir.path(), 1000 + seed)).unwrap())
        .collect();
    let mut ran = 0;
    for &(name, backends) in common::BACKENDS {
        let Some(mut ctx) = common::context(name, backends) else {
            continue;
        };
        ran += 1;
        let (mut band, mut total) = (0, 0);
        for s in &bundled {
            for clearance in [false, true] {
                let coarse;
                let s = if clearance {
                    coarse = coarsen(s);
                    &coarse
                } else {
                    s
                };
                let (b, n) = compare(&ctx, s, clearance);
                eprintln!("{name}: {} clearance={clearance}: {n} configurations, {b} in the ±{BAND_MM} mm band", s.name);
                band += b;
                total += n;
            }
        }
        // Tiny batches, pose windows and dispatch rows: many batches, each a 2-D dispatch
        // reading a window of its chains' poses.
        ctx.tile_configs = 1000;
        ctx.pose_window = 40;
        ctx.max_groups_x = 3;
        let (mut scattered, mut reduced, mut colliding, mut windowed) = (0, 0, 0, 0);
        for s in &random {
            for clearance in [false, true] {
                let (b, n) = compare(&ctx, s, clearance);
                let (sc, re, wi) = compare_twin(&ctx, s, clearance);
                scattered += sc;
                reduced += re;
                windowed += wi;
                colliding += engine::build_cpu(
                    s,
                    &BuildOptions {
                        clearance: false,
                        certified: false,
                        progress: false,
                    },
                )
                .occupancy
                .count_ones();
                band += b;
                total += n;
            }
        }
        eprintln!("{name}: random scenes: {scattered} pair tables with interleaved joints, {reduced} with shared chain prefixes, {colliding} colliding configurations, {windowed} more batches cut by their pose windows");
        if random.len() >= 6 {
            assert!(
                scattered > 0 && reduced > 0 && colliding > 0 && windowed > 0,
                "random scenes too tame"
            );
        }
        eprintln!("{name}: {total} configurations compared ({} random scenes), {band} in the ±{BAND_MM} mm band", random.len());
        assert!(
            (band as f64) < 1e-4 * total as f64,
            "{name}: band {band} of {total} is not below 1e-4"
        );
    }
    if ran == 0 {
        eprintln!("!!!!! gpu_matches_cpu: no software adapter at all: nothing compared");
    }
}

#[test]
fn allocation_failure_is_a_runtime_error() {
    for &(name, backends) in common::BACKENDS {
        let Some(ctx) = common::context(name, backends) else {
            continue;
        };
        let e = ctx
            .buffer("huge", 1 << 45, wgpu::BufferUsages::STORAGE)
            .expect_err("a 32 TiB buffer cannot be allocated");
        let msg = e.to_string();
        assert!(msg.contains("cannot allocate huge"), "{msg}");
        // The context stays usable after a refused allocation.
        ctx.check().unwrap();
    }
}

/// Trees past one storage binding are refused with a clear error (the kernels bind them
/// whole), before wgpu's own validation error at bind-group creation.
#[test]
fn trees_past_one_binding_are_refused() {
    let scene = Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    let prep = cpu::Prepared::with_leaf(&scene, confmap::gpu::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    for &(name, backends) in common::BACKENDS {
        let Some(mut ctx) = common::context(name, backends) else {
            continue;
        };
        ctx.max_binding = (pack.points.len() * 16 - 16) as u64;
        let Err(e) = Buffers::new(&ctx, &pack, 1024, Mode::Threshold) else {
            panic!("{name}: trees one point past the binding were accepted");
        };
        let msg = e.to_string();
        assert!(
            msg.contains("exceed one storage binding") && msg.contains("--backend cpu"),
            "{msg}"
        );
        ctx.check().unwrap();
    }
}

/// Resumable traversals (issue 20): with one workgroup of lanes and a budget of a few steps
/// per dispatch, nearly every traversal is saved and resumed over many rounds; the tables must
/// equal the `cpu` backend's all the same, on both kernels. With no budget at all, Mesa's loop
/// limit cuts traversals short on the software adapters, and the fault check must refuse the
/// build (it never fires on a conforming run).
#[test]
fn traversals_resume_across_dispatches() {
    let scene = Scene::load(Path::new("meshes/double_turret/scene_5deg.toml")).unwrap();
    let prep = cpu::Prepared::new(&scene);
    for clearance in [false, true] {
        let (opts, want) = cpu_tables(&scene, &prep, clearance);
        for &(name, backends) in common::BACKENDS {
            let Some(mut ctx) = common::context(name, backends) else {
                continue;
            };
            // Occupancy traversals are short (tens of steps): 7 a dispatch splits most of
            // them; clearance ones average hundreds, so 97 still saves most many times.
            ctx.lanes = Some(64);
            ctx.lane_budget = if clearance { 97 } else { 7 };
            let (got, stats) =
                confmap::gpu::build::pair_tables_stats(&scene, &opts, &ctx, false).unwrap();
            eprintln!(
                "{name} clearance={clearance}: {} survivors in {} rounds, {} traversal states \
                 saved and resumed",
                stats.survivors, stats.rounds, stats.saved
            );
            assert!(
                stats.saved > stats.survivors,
                "{name}: {} saves for {} survivors: resumption not exercised",
                stats.saved,
                stats.survivors
            );
            assert_tables_agree(name, &got, &want);
            // Mesa's gallivm (both software adapters) ends a lane's loops after 65 535
            // iterations: without a budget the fault check must refuse, never lie.
            if ctx.is_software() && clearance {
                ctx.lane_budget = u32::MAX;
                let e = confmap::gpu::build::pair_tables_stats(&scene, &opts, &ctx, false)
                    .expect_err("no step budget: Mesa cuts traversals short");
                let msg = e.to_string();
                assert!(msg.contains("cut short by the driver"), "{name}: {msg}");
            }
        }
    }
}

/// Issue 20 item 4: scenes of long traversals (`adversarial::long_traversals`: dense curved
/// parts near-touching at δ, caps of 30–100 mm, 10⁵ and more node-pair steps for one
/// configuration, asserted) finish on both adapters with both kernels, saved and resumed
/// over many dispatches, and equal the `cpu` backend's tables on the whole grid.
#[test]
fn long_traversals_finish_on_every_adapter() {
    common::ensure_runtime_dir();
    let dir = tempfile::tempdir().unwrap();
    let ctxs: Vec<(&str, GpuContext)> = common::BACKENDS
        .iter()
        .filter_map(|&(n, b)| common::context(n, b).map(|c| (n, c)))
        .collect();
    for seed in 0..common::cases(1) as u64 {
        let path = adversarial::long_traversals(dir.path(), 2000 + seed);
        let scene = Scene::load(&path).unwrap();
        let prep = cpu::Prepared::new(&scene);
        for clearance in [false, true] {
            let t0 = std::time::Instant::now();
            let (opts, want) = cpu_tables(&scene, &prep, clearance);
            let t_cpu = t0.elapsed().as_secs_f64();
            for (name, ctx) in &ctxs {
                let t0 = std::time::Instant::now();
                let (got, stats) = confmap::gpu::build::pair_tables_stats(&scene, &opts, ctx, true)
                    .unwrap_or_else(|e| panic!("{}: {name}: {e}", scene.name));
                let band = assert_tables_agree(name, &got, &want);
                eprintln!(
                    "{} ({} points, cap {} mm) {name} clearance={clearance}: {} survivors, \
                     {} steps, longest traversal {} steps, {} rounds, {} saves, band {band}; \
                     gpu {:.2} s, cpu {t_cpu:.2} s",
                    scene.name,
                    scene.point_count(),
                    scene.clearance_cap,
                    stats.survivors,
                    stats.steps,
                    stats.max_steps,
                    stats.rounds,
                    stats.saved,
                    t0.elapsed().as_secs_f64()
                );
                assert!(
                    stats.max_steps >= 100_000,
                    "{}: longest traversal {} steps: not a long-traversal scene",
                    scene.name,
                    stats.max_steps
                );
                assert!(stats.saved > 0, "{}: nothing saved and resumed", scene.name);
            }
        }
    }
    if common::require_gpu() {
        assert_eq!(
            ctxs.len(),
            2,
            "CONFMAP_REQUIRE_GPU=1 needs both software adapters"
        );
    }
}
