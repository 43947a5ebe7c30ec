//! `confmap query FILE --at A1,A2,… [--json]`: one configuration, snapped to the grid.

use std::path::PathBuf;

use serde_json::json;

use crate::cspace::CSpaceFile;
use crate::error::{Error, Result};

/// Look up one configuration.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The `.cspace` file.
    pub file: PathBuf,
    /// Angles [deg], comma-separated, one per axis; snapped to the nearest grid value.
    #[arg(long, allow_hyphen_values = true)]
    pub at: String,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<u8> {
    let f = CSpaceFile::read(&a.file)?;
    let angles = crate::cli::parse_angles("--at", &a.at)?;
    let grid = f.grid();
    if angles.len() != grid.dims() {
        return Err(Error::input(format!(
            "--at: {} angles given, {} has {} axes ({})",
            angles.len(),
            crate::term::shown(&a.file),
            grid.dims(),
            grid.axes
                .iter()
                .map(|x| x.name.as_str())
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    let idx = grid.snap(&angles).map_err(|k| {
        let ax = &grid.axes[k];
        Error::input(format!(
            "--at: {} = {} is outside axis `{}` range [{}, {}]",
            ax.name,
            angles[k],
            ax.name,
            ax.min,
            ax.max()
        ))
    })?;
    crate::cli::snap_notice("--at", &grid, &angles, &idx);
    let i = grid.index(&idx);
    let collision = f.occupancy.get(i);
    let clearance = f.clearance_at(i);
    let snapped = grid.angles(&idx);
    if a.json {
        crate::cli::emit_json(&json!({
            "index": idx, "angles": snapped, "collision": collision, "clearance_mm": clearance,
        }));
    } else {
        crate::cli::outln!(
            "{} at {:?} (grid {:?}){}",
            if collision { "collision" } else { "free" },
            snapped,
            idx,
            clearance.map_or(String::new(), |c| format!(", clearance {c} mm"))
        );
    }
    Ok(0)
}
