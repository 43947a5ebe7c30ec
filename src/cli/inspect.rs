//! `confmap inspect FILE [--json]`: the header plus `colliding` and `free_fraction`.

use std::path::PathBuf;

use serde_json::Value;

use crate::cspace::CSpaceFile;
use crate::error::Result;
use crate::term::esc;

/// Show a `.cspace` file.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The `.cspace` file.
    pub file: PathBuf,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<u8> {
    let f = CSpaceFile::read(&a.file)?;
    let colliding = f.occupancy.count_ones();
    let n = f.configs();
    let free_fraction = (n - colliding) as f64 / n as f64;
    let mut v = serde_json::to_value(&f.header).expect("header");
    v["colliding"] = Value::from(colliding);
    v["free_fraction"] = Value::from(free_fraction);
    v["configs"] = Value::from(n);
    if a.json {
        crate::cli::emit_json(&v);
    } else {
        let h = &f.header;
        crate::cli::outln!(
            "{}: scene `{}`, δ = {} mm, certified = {}",
            crate::term::shown(&a.file).to_string(),
            esc(&h.scene),
            h.safe_distance,
            h.certified
        );
        for ax in &h.axes {
            crate::cli::outln!(
                "  axis {:>6}: {} … {} step {} ({} values{})",
                esc(&ax.name),
                ax.min,
                ax.max(),
                ax.step,
                ax.count,
                if ax.wrap { ", wraps" } else { "" }
            );
        }
        crate::cli::outln!(
            "  {n} configurations, {colliding} colliding, free fraction {free_fraction:.4}"
        );
        crate::cli::outln!(
            "  clearance section: {}",
            if f.clearance.is_some() { "yes" } else { "no" }
        );
        if let Some(d) = h.extra.get("displacement_per_step_mm") {
            crate::cli::outln!("  worst point displacement per grid step [mm]: {d}");
        }
    }
    Ok(0)
}
