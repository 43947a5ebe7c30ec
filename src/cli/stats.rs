//! `confmap stats` (contract §3): the thesis §3.2.1 random runs, see [`crate::plan::stats`].

use std::path::PathBuf;

use crate::cspace::CSpaceFile;
use crate::error::Result;
use crate::plan::rct::Converge;
use crate::plan::stats::random_runs;

/// Random start/target runs (thesis §3.2.1): success per sequence and option, path length and
/// time per converging option, and the exact `full` search beside them.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The `.cspace` file (1 to 4 axes).
    pub file: PathBuf,
    /// Number of random free start/target pairs.
    #[arg(long, default_value_t = 1000)]
    pub runs: usize,
    /// Seed of the random pairs.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// rct sequence search order (default: thesis §3.2.1 for 4 axes).
    #[arg(long)]
    pub sequences: Option<String>,
    /// rct circular option order (default `2,1,3`).
    #[arg(long)]
    pub circular_order: Option<String>,
    /// rct torus option order (default `5,6,2,8,4,7,3,1,9`).
    #[arg(long)]
    pub torus_order: Option<String>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<u8> {
    // Bounded before the file is read: --runs 10⁹ would keep ~300 GB of results.
    crate::resources::check_work("stats --runs", a.runs as u64, crate::plan::budget::MAX_RUNS)?;
    let f = CSpaceFile::read(&a.file)?;
    let grid = f.grid();
    crate::plan::budget::check_stats(&a.file.display().to_string(), &grid, a.runs as u64)?;
    let pa = crate::cli::plan::Args {
        file: String::new(),
        start: String::new(),
        target: String::new(),
        converge: "optimum".into(),
        method: "rct".into(),
        sequences: a.sequences.clone(),
        circular_order: a.circular_order.clone(),
        torus_order: a.torus_order.clone(),
        speed: 5.0,
        output: None,
        incremental: false,
        verify: None,
        json: false,
    };
    let orders = crate::cli::plan::rct_options(&pa, grid.dims(), Converge::Optimum)?;
    let r = random_runs(&grid, &f.occupancy, a.runs, a.seed, Some(&orders))?;
    let mut v = r.json;
    v["file"] = serde_json::json!(a.file.display().to_string());
    if a.json {
        crate::cli::emit_json(&v);
    } else {
        println!(
            "{} random free pairs (seed {}), {} connected, rct found {}",
            a.runs, a.seed, v["connected"], v["rct_found"]
        );
        println!("sequence  first        second       success  optimal");
        let names = |x: &serde_json::Value| {
            x.as_array()
                .into_iter()
                .flatten()
                .filter_map(|n| n.as_str())
                .collect::<Vec<_>>()
                .join("-")
        };
        for s in v["sequences"].as_array().into_iter().flatten() {
            println!(
                "{:>8}  {:<12} {:<12} {:>7}  {:>7}",
                s["number"].to_string(),
                names(&s["first"]),
                names(&s["second"]),
                s["success"].to_string(),
                s["optimal"].to_string()
            );
        }
        for shape in ["circular", "torus", "rectangular"] {
            let o: Vec<String> = v["options"][shape]
                .as_array()
                .into_iter()
                .flatten()
                .map(|o| format!("{}:{}/{}", o["option"], o["success"], o["tried"]))
                .collect();
            println!("{shape} options (success/tried): {}", o.join(" "));
        }
        println!("option    found  mean_steps  std_steps  mean_ms  cpu_ms");
        for m in ["fast", "medium", "optimum", "full"] {
            let c = &v["converge"][m];
            let f = |x: &serde_json::Value| x.as_f64().map_or("-".into(), |x| format!("{x:.2}"));
            println!(
                "{m:<8} {:>6}  {:>10}  {:>9}  {:>7}  {:>6}",
                c["found"].to_string(),
                f(&c["mean_steps"]),
                f(&c["std_steps"]),
                c["mean_seconds"]
                    .as_f64()
                    .map_or("-".into(), |x| format!("{:.3}", x * 1e3)),
                c["mean_cpu_seconds"]
                    .as_f64()
                    .map_or("-".into(), |x| format!("{:.3}", x * 1e3))
            );
        }
    }
    Ok(0)
}
