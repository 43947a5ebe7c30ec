//! `confmap plan` (contract §3, §4). Owned by the planner work (issue 4).

use std::path::PathBuf;

use crate::error::{Error, Result};

/// Plan a collision-free path.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// `.cspace` file, or comma-separated pair files of an aligned chain (contract §4).
    pub file: String,
    /// Start angles [deg], comma-separated, one per axis.
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Target angles [deg], comma-separated, one per axis.
    #[arg(long, allow_hyphen_values = true)]
    pub target: String,
    /// Converging option (thesis §3.2.1).
    #[arg(long, default_value = "optimum")]
    pub converge: String,
    /// `rct` (thesis Alg. 3.1/3.2) or `full` (exact n-D search).
    #[arg(long)]
    pub method: Option<String>,
    /// Axis speed for CSV times [deg/s].
    #[arg(long, default_value_t = 5.0)]
    pub speed: f64,
    /// Write the path as CSV.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// CSV positions relative to the start.
    #[arg(long)]
    pub incremental: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(_a: Args) -> Result<u8> {
    Err(Error::runtime("plan: not built yet (issue 4)"))
}
