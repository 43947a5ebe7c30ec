//! Planner benchmark (`confmap bench --planner`): rct fast / medium / optimum and `full` on N
//! random free pairs of a `.cspace` file, beside thesis Table 3.3 (Intel Core i7 2.00 GHz,
//! Windows 10, MATLAB-era A*; 5° double-turret grid, 1000 random runs).

use std::path::Path;

use serde_json::{json, Value};

use super::stats::random_runs;
use crate::cspace::CSpaceFile;
use crate::error::Result;

/// Thesis Table 3.3: average CPU time per converging option (s).
pub const THESIS_TABLE_3_3: [(&str, f64); 3] =
    [("fast", 0.0517), ("medium", 0.4567), ("optimum", 23.5874)];

/// Time the planners on `runs` random free pairs of `file` (seeded) and put the thesis's
/// Table 3.3 beside the means, with the speed-up `thesis / ours`.
pub fn run(file: &Path, runs: usize, seed: u64) -> Result<Value> {
    let f = CSpaceFile::read(file)?;
    run_on(&f.grid(), &f.occupancy, runs, seed).map(|mut v| {
        v["file"] = json!(crate::term::shown(&file).to_string());
        v
    })
}

/// [`run`] on a grid and occupancy already in memory.
pub fn run_on(
    grid: &crate::cspace::Grid,
    occ: &crate::cspace::Bitmap,
    runs: usize,
    seed: u64,
) -> Result<Value> {
    let r = random_runs(grid, occ, runs, seed, None)?;
    let conv = &r.json["converge"];
    let mut rows = Vec::new();
    for (name, thesis) in THESIS_TABLE_3_3 {
        let ours = conv[name]["mean_seconds"].as_f64();
        rows.push(json!({
            "method": format!("rct {name}"),
            "mean_seconds": ours, "max_seconds": conv[name]["max_seconds"],
            "mean_cpu_seconds": conv[name]["mean_cpu_seconds"],
            "mean_steps": conv[name]["mean_steps"], "std_steps": conv[name]["std_steps"],
            "thesis_mean_seconds": thesis,
            "speedup_vs_thesis": ours.map(|o| thesis / o),
        }));
    }
    let full = conv["full"]["mean_seconds"].as_f64();
    let opt = conv["optimum"]["mean_seconds"].as_f64();
    rows.push(json!({
        "method": "full",
        "mean_seconds": full, "max_seconds": conv["full"]["max_seconds"],
        "mean_cpu_seconds": conv["full"]["mean_cpu_seconds"],
        "mean_steps": conv["full"]["mean_steps"], "std_steps": conv["full"]["std_steps"],
        "thesis_mean_seconds": null,
        "ratio_vs_rct_optimum": full.zip(opt).map(|(f, o)| f / o),
    }));
    Ok(json!({
        "suite": "planner",
        "runs": runs, "seed": seed,
        "axes": r.json["axes"], "counts": grid.axes.iter().map(|a| a.count).collect::<Vec<_>>(),
        "connected": r.json["connected"], "rct_found": r.json["rct_found"],
        "results": rows,
        "timing": "mean_seconds: wall clock per query; mean_cpu_seconds: thread CPU time per query (Linux), unaffected by other load",
        "thesis": "Table 3.3: Intel Core i7 2.00 GHz, Windows 10, 5° double-turret C-space, 1000 random runs",
    }))
}
