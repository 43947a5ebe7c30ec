//! Benchmarks behind `confmap bench`: every figure is measured in this run, with ratios
//! against a baseline measured in the same run (the `reference` backend for builds).

use std::path::Path;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde_json::{json, Value};

use crate::engine::{self, reference, BuildOptions};
use crate::cspace::Grid;
use crate::error::Result;
use crate::scene::Scene;

/// Thesis §2.2: the 4-D C-space took about 179 h with the point-cloud method in MATLAB.
pub const THESIS_W1_HOURS: f64 = 179.0;

/// Peak resident set size of this process [MiB] since the last [`reset_peak_rss`].
pub fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Reset the kernel's peak-RSS counter (Linux `clear_refs` 5); false where unsupported.
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn median(mut v: Vec<f64>) -> f64 {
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
