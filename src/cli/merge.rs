//! `confmap merge PART… -o FILE [--json]` (contract §9): shards of a `build --shard I/N` back
//! into the file an unsharded build writes.

use std::path::PathBuf;

use serde_json::json;

use crate::error::Result;

/// Merge shard files.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shard files, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged `.cspace` file.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<u8> {
    let t0 = std::time::Instant::now();
    let parts: Vec<&std::path::Path> = a.parts.iter().map(|p| p.as_path()).collect();
    crate::output::check_output(&a.output, &parts)?;
    let passes = crate::engine::merge::passes(&a.parts);
    let pb = crate::cli::progress(passes * a.parts.len() as u64, "merge");
    let m = crate::engine::merge::merge_to(&a.parts, &a.output, &pb);
    pb.finish_and_clear();
    let m = m?;
    let colliding = m.colliding;
    crate::cli::reportln!(
        a.json,
        "merge: {} shards → {} ({} configurations, {} colliding), {:.3} s",
        a.parts.len(),
        crate::term::shown(&a.output),
        m.configs,
        colliding,
        t0.elapsed().as_secs_f64()
    );
    if a.json {
        crate::cli::emit_json(&json!({
            "shards": a.parts.len(),
            "configs": m.configs,
            "colliding": colliding,
            "output": crate::term::shown(&a.output).to_string(),
            "seconds": t0.elapsed().as_secs_f64(),
            "memory": {
                "estimate_bytes": crate::engine::merge::memory_needed(m.configs as u64),
                "peak_rss_bytes": crate::resources::peak_rss_bytes(),
            },
        }));
    }
    Ok(0)
}
