//! `confmap export` (contract §3, §6). Owned by the export work (issue 6).

use std::path::PathBuf;

use crate::error::{Error, Result};

/// Export a `.cspace` file.
#[derive(clap::Args, Debug)]
pub struct Args {
    pub file: PathBuf,
    #[arg(long)]
    pub format: String,
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

pub fn run(_a: Args) -> Result<u8> {
    Err(Error::runtime("export: not built yet (issue 6)"))
}
