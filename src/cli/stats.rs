//! `confmap stats` (contract §3). Owned by the planner work (issue 4).

use std::path::PathBuf;

use crate::error::{Error, Result};

/// Random start/target runs (thesis §3.2.1).
#[derive(clap::Args, Debug)]
pub struct Args {
    pub file: PathBuf,
    #[arg(long, default_value_t = 1000)]
    pub runs: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long)]
    pub json: bool,
}

pub fn run(_a: Args) -> Result<u8> {
    Err(Error::runtime("stats: not built yet (issue 4)"))
}
