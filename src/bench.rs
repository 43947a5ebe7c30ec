//! Benchmarks behind `confmap bench`: every figure is measured in this run, with ratios
//! against a baseline measured in the same run (the `reference` backend for builds).

use std::path::Path;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde_json::{json, Value};

use crate::cspace::Grid;
use crate::engine::{self, reference, BuildOptions};
use crate::error::Result;
use crate::scene::Scene;

/// Thesis §2.2: the 4-D C-space took about 179 h with the point-cloud method in MATLAB.
pub const THESIS_W1_HOURS: f64 = 179.0;

/// Peak resident set size of this process [MiB] since the last [`reset_peak_rss`].
pub fn peak_rss_mib() -> Option<f64> {
    crate::resources::peak_rss_bytes().map(|b| b as f64 / (1u64 << 20) as f64)
}

/// Reset the kernel's peak-RSS counter (Linux `clear_refs` 5); false where unsupported.
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// W1: the default scene at 2° with the `cpu` backend (occupancy, then with clearance), and
/// the `reference` backend on `ref_samples` random configurations of the same grid,
/// extrapolated to the whole grid.
pub fn w1(scene_path: &Path, runs: usize, ref_samples: usize) -> Result<Value> {
    let t0 = Instant::now();
    let scene = Scene::load(scene_path)?;
    let load_s = t0.elapsed().as_secs_f64();
    let n = Grid::new(scene.axes()).len();
    let measure = |opts: BuildOptions, runs: usize| {
        reset_peak_rss();
        let mut secs = Vec::new();
        let mut colliding = 0;
        for _ in 0..runs {
            let out = engine::build_cpu(&scene, &opts);
            secs.push(out.seconds);
            colliding = out.occupancy.count_ones();
        }
        let m = median(secs.clone());
        json!({
            "runs": runs, "seconds": secs, "median_s": m, "configs_per_s": n as f64 / m,
            "peak_rss_mib": peak_rss_mib(), "colliding": colliding,
        })
    };
    let occ = measure(BuildOptions::default(), runs);
    let clr = measure(
        BuildOptions {
            clearance: true,
            ..Default::default()
        },
        runs.min(3),
    );
    // The oracle on random configurations, all cores like the cpu backend.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let picks: Vec<usize> = (0..ref_samples).map(|_| rng.random_range(0..n)).collect();
    let jobs = engine::jobs_for(&scene, &BuildOptions::default());
    let t1 = Instant::now();
    let _ = reference::eval_many(&scene, &jobs, &picks, None);
    let ref_s = t1.elapsed().as_secs_f64();
    let ref_per = ref_s / ref_samples as f64;
    let cpu_per = occ["median_s"].as_f64().unwrap() / n as f64;
    Ok(json!({
        "scene": scene.name, "configs": n, "points": scene.point_count(), "pairs": scene.pairs.len(),
        "threads": rayon::current_num_threads(), "scene_load_s": load_s,
        "cpu_occupancy": occ, "cpu_clearance": clr,
        "reference": {
            "configs_sampled": ref_samples, "seconds": ref_s, "per_config_s": ref_per,
            "extrapolated_s": ref_per * n as f64,
        },
        "speedup_cpu_vs_reference": ref_per / cpu_per,
        "thesis_hours": THESIS_W1_HOURS,
        "speedup_vs_thesis": THESIS_W1_HOURS * 3600.0 / occ["median_s"].as_f64().unwrap(),
    }))
}

/// `scene` on a grid of `step` degrees on every joint: wrap axes keep their full turn, the
/// others their `min` and as many whole steps as fit below their old `max`.
pub fn regrid(scene: &Scene, step: f64) -> Scene {
    let mut s = scene.clone();
    for j in &mut s.joints {
        let a = &mut j.axis;
        let max = a.value(a.count - 1);
        a.count = if a.wrap {
            (360.0 / step).round() as usize
        } else {
            ((max - a.min) / step + 1e-9).floor() as usize + 1
        };
        a.step = step;
    }
    s
}

/// One build's figures for the block stage's tables: seconds (median of `runs`), and what
/// the blocks settled.
fn timed_cpu(
    scene: &Scene,
    opts: &BuildOptions,
    method: engine::CpuMethod,
    runs: usize,
) -> Result<(Value, engine::BuildOutput)> {
    reset_peak_rss();
    let mut secs = Vec::new();
    let mut last = None;
    let slabs = engine::slab::SlabMode::Auto.rows(scene, opts);
    for _ in 0..runs {
        let (out, st) = match slabs {
            // Past 2³² configurations, in slabs as `confmap build` does.
            Some(rows) => {
                let stats = std::rc::Rc::default();
                let mut eval =
                    engine::slab::cpu_eval_counted(scene, opts, method, std::rc::Rc::clone(&stats));
                let out = engine::slab::build_slabbed(scene, opts, rows, &mut eval)?;
                (out, stats.get())
            }
            None => engine::build_cpu_with(scene, opts, method),
        };
        secs.push(out.seconds);
        last = Some((out, st));
    }
    let (out, st) = last.expect("runs ≥ 1");
    let v = json!({
        "runs": runs, "seconds": secs, "median_s": median(secs.clone()),
        "colliding": out.occupancy.count_ones(), "band": out.band, "blocks": st,
        "peak_rss_mib": peak_rss_mib(),
    });
    Ok((v, out))
}

/// Issue 19: the block stage against the per-configuration path on the same scene in the
/// same run (occupancy and clearance), with the ratio; the bits must agree.
pub fn blocks_vs_per_config(scene: &Scene, runs: usize) -> Result<Value> {
    let mut out = serde_json::Map::new();
    for (name, opts) in [
        ("occupancy", BuildOptions::default()),
        (
            "clearance",
            BuildOptions {
                clearance: true,
                ..Default::default()
            },
        ),
    ] {
        let r = if opts.clearance { runs.min(3) } else { runs };
        let (per, po) = timed_cpu(scene, &opts, engine::CpuMethod::PerConfig, r)?;
        let (blk, bo) = timed_cpu(scene, &opts, engine::CpuMethod::Blocks, r)?;
        let ratio = per["median_s"].as_f64().unwrap() / blk["median_s"].as_f64().unwrap();
        // Bit for bit (both paths agree exactly outside the band, and the band is queried one
        // configuration at a time by both), clearance included.
        let same =
            po.occupancy == bo.occupancy && po.clearance == bo.clearance && po.band == bo.band;
        out.insert(
            name.into(),
            json!({"per_config": per, "blocks": blk, "speedup": ratio, "same_bits": same}),
        );
    }
    Ok(Value::Object(out))
}

/// The growth table (issue 19): `scene` regridded at each of `steps` [deg]: configurations,
/// what the blocks settled, time by blocks and (where `per_config_up_to` configurations or
/// fewer) by the per-configuration path in the same run. Occupancy, median of `runs`.
pub fn growth(scene: &Scene, steps: &[f64], runs: usize, per_config_up_to: u64) -> Result<Value> {
    let rows = steps
        .iter()
        .map(|&step| {
            let s = regrid(scene, step);
            let n: u64 = s.axes().iter().map(|a| a.count as u64).product();
            let opts = BuildOptions::default();
            let (blk, bo) = timed_cpu(&s, &opts, engine::CpuMethod::Blocks, runs)?;
            let (per, same) = if n <= per_config_up_to {
                let (p, po) = timed_cpu(&s, &opts, engine::CpuMethod::PerConfig, runs)?;
                (
                    Some(p),
                    Some(po.occupancy == bo.occupancy && po.band == bo.band),
                )
            } else {
                (None, None)
            };
            let speedup = per
                .as_ref()
                .map(|p| p["median_s"].as_f64().unwrap() / blk["median_s"].as_f64().unwrap());
            Ok(
                json!({"step_deg": step, "configs": n, "blocks": blk, "per_config": per,
                      "speedup": speedup, "same_bits": same}),
            )
        })
        .collect::<Result<Vec<Value>>>()?;
    Ok(Value::Array(rows))
}
