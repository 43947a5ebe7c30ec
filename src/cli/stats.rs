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
    /// The `.cspace` file (1 to 4 axes; with --chain, the joint C-space of all turrets).
    pub file: PathBuf,
    /// Number of random free start/target pairs, at least 1 (default 1000; 20 with --chain).
    #[arg(long, value_parser = crate::cli::numbers::count(1, crate::plan::budget::MAX_RUNS))]
    pub runs: Option<usize>,
    /// Compare FILE, the joint C-space of all turrets, with the aligned chain of these pair
    /// files (contract §4) on the same random pairs free in FILE: moves and time of `full` on
    /// FILE against the chain with rct and with full blocks, and whether the chain's paths are
    /// free in FILE.
    #[arg(long, value_name = "FILE_A,FILE_B,…")]
    pub chain: Option<String>,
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

/// Most pairs `stats --chain` accepts: each is one exact query on the joint grid (seconds on the
/// 6-D file).
pub const MAX_CHAIN_RUNS: u64 = 100_000;

pub fn run(a: Args) -> Result<u8> {
    if let Some(chain) = &a.chain {
        return run_chain(&a, chain);
    }
    let runs = a.runs.unwrap_or(1000);
    // Bounded before the file is read: --runs 10⁹ would keep ~300 GB of results.
    crate::resources::check_work("stats --runs", runs as u64, crate::plan::budget::MAX_RUNS)?;
    let f = CSpaceFile::read(&a.file)?;
    let grid = f.grid();
    crate::plan::budget::check_stats(&crate::term::shown(&a.file).to_string(), &grid, runs as u64)?;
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
    let r = random_runs(&grid, &f.occupancy, runs, a.seed, Some(&orders))?;
    let mut v = r.json;
    v["file"] = serde_json::json!(crate::term::shown(&a.file).to_string());
    if a.json {
        crate::cli::emit_json(&v);
    } else {
        crate::cli::outln!(
            "{} random free pairs (seed {}), {} connected, rct found {}",
            runs,
            a.seed,
            v["connected"],
            v["rct_found"]
        );
        crate::cli::outln!("sequence  first        second       success  optimal");
        let names = |x: &serde_json::Value| {
            x.as_array()
                .into_iter()
                .flatten()
                .filter_map(|n| n.as_str())
                .collect::<Vec<_>>()
                .join("-")
        };
        for s in v["sequences"].as_array().into_iter().flatten() {
            crate::cli::outln!(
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
            crate::cli::outln!("{shape} options (success/tried): {}", o.join(" "));
        }
        crate::cli::outln!("option    found  mean_steps  std_steps  mean_ms  cpu_ms");
        for m in ["fast", "medium", "optimum", "full"] {
            let c = &v["converge"][m];
            let f = |x: &serde_json::Value| x.as_f64().map_or("-".into(), |x| format!("{x:.2}"));
            crate::cli::outln!(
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

/// `stats FILE --chain A,B,…`: see [`crate::plan::compare`].
fn run_chain(a: &Args, chain: &str) -> Result<u8> {
    use crate::plan::budget::check_plan;
    use crate::plan::chain::Chain;
    use crate::plan::compare::{compare_chain, METHODS};
    let runs = a.runs.unwrap_or(20);
    crate::resources::check_work("stats --runs", runs as u64, MAX_CHAIN_RUNS)?;
    let what = crate::term::shown(&a.file).to_string();
    let f = CSpaceFile::read(&a.file)?;
    let grid = f.grid();
    check_plan(&what, &grid, true)?;
    let files = chain
        .split(',')
        .map(|p| CSpaceFile::read(std::path::Path::new(p)).map(|f| (p.to_string(), f)))
        .collect::<Result<Vec<_>>>()?;
    for (p, f) in &files {
        check_plan(p, &f.grid(), true)?;
        check_plan(p, &f.grid(), false)?;
    }
    let chain = Chain::new(files)?;
    let r = compare_chain(&what, &grid, &f.occupancy, &chain, runs, a.seed)?;
    let mut v = r.json;
    v["file"] = serde_json::json!(what);
    if a.json {
        crate::cli::emit_json(&v);
        return Ok(0);
    }
    crate::cli::outln!(
        "{runs} random pairs free in {what} (seed {}), {} found by every method; full setup {:.3} s",
        a.seed, v["common"], v["full_setup_seconds"].as_f64().unwrap_or(f64::NAN)
    );
    crate::cli::outln!("method      files          found  mean_steps  std_steps  ×full  mean_s   max_s   free_in_joint");
    let f2 =
        |x: &serde_json::Value, p: usize| x.as_f64().map_or("-".into(), |x| format!("{x:.p$}"));
    for key in METHODS {
        let m = &v["methods"][key];
        let (files, ratio, free) = if key == "full" {
            ("joint".to_string(), "1.00".to_string(), "-".to_string())
        } else {
            (
                "chain".to_string(),
                f2(&v["moves_ratio_to_full"][key], 2),
                v["chain_free_in_joint"][key].to_string(),
            )
        };
        crate::cli::outln!(
            "{key:<11} {files:<14} {:>5}  {:>10}  {:>9}  {ratio:>5}  {:>6}  {:>6}  {free:>13}",
            m["found"].to_string(),
            f2(&m["mean_steps"], 2),
            f2(&m["std_steps"], 2),
            f2(&m["mean_seconds"], 3),
            f2(&m["max_seconds"], 3),
        );
    }
    Ok(0)
}
