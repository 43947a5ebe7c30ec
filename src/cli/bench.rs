//! `confmap bench [--json]`: speed figures with ratios against baselines run in the same process.

use crate::error::{Error, Result};

/// Run the benchmarks.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which suite: `build` (W1), `planner`, `damp`, or `all`.
    #[arg(long, default_value = "build")]
    pub suite: String,
    /// Shortcut for `--suite planner`.
    #[arg(long)]
    pub planner: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(_a: Args) -> Result<u8> {
    Err(Error::runtime("bench: in progress"))
}
