//! `confmap build [SCENE] [-o FILE] [--backend …] [--clearance] [--certified] [--json]`.

use std::path::PathBuf;

use crate::error::{Error, Result};

/// Default scene (contract §3).
pub const DEFAULT_SCENE: &str = "meshes/double_turret/scene.toml";

/// Build a C-space.
#[derive(clap::Args, Debug, Default)]
pub struct Args {
    /// Scene TOML (default: the bundled double turret).
    pub scene: Option<PathBuf>,
    /// Output file (default `out/<name>.cspace`; with `[[cspace]]` groups, a folder prefix).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// auto | gpu | cpu | reference.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// Also store clearance (distance minima, f16).
    #[arg(long)]
    pub clearance: bool,
    /// Set a bit when the pair could come within δ anywhere in the grid cell.
    #[arg(long)]
    pub certified: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(_a: Args) -> Result<u8> {
    Err(Error::runtime("build: in progress"))
}
