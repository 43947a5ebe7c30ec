//! `confmap drive` (contract §3, §5). Owned by the End Damping work (issue 5).

use std::path::PathBuf;

use crate::error::{Error, Result};

/// Simulate End Damping on a scenario.
#[derive(clap::Args, Debug)]
pub struct Args {
    pub scenario: PathBuf,
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn run(_a: Args) -> Result<u8> {
    Err(Error::runtime("drive: not built yet (issue 5)"))
}
