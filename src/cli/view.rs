//! `confmap view FILE.cspace [-o view.html] [--path PATH.csv …] [--no-clearance]`: write one
//! self-contained HTML page to explore the C-space in a browser (see `confmap::view`).

use std::path::PathBuf;

use crate::cspace::CSpaceFile;
use crate::error::{write_atomic_with, Error, Result};
use crate::view::{self, ViewPath};

/// Write an interactive HTML viewer.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The `.cspace` file.
    pub file: PathBuf,
    /// Output HTML file.
    #[arg(short = 'o', long = "output", default_value = "view.html")]
    pub output: PathBuf,
    /// Planned paths to overlay (CSV of `plan -o`: header `t_s,<axis names>`); repeatable.
    #[arg(long = "path")]
    pub paths: Vec<PathBuf>,
    /// Leave the clearance section out (smaller page; needed above 128 MiB of page data).
    #[arg(long)]
    pub no_clearance: bool,
}

pub fn run(a: Args) -> Result<u8> {
    if a.output.is_dir() {
        return Err(Error::input(format!(
            "-o {}: is a folder; view writes one HTML file (e.g. -o view.html)",
            crate::term::shown(&a.output)
        )));
    }
    let mut inputs = vec![a.file.as_path()];
    inputs.extend(a.paths.iter().map(PathBuf::as_path));
    crate::output::check_output(&a.output, &inputs)?;
    let file = CSpaceFile::read(&a.file)?;
    let name = a
        .file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Refuse an oversized file before reading any path or building the page.
    view::check_size(
        &crate::term::shown(&a.file).to_string(),
        &file,
        !a.no_clearance,
    )?;
    let paths = a
        .paths
        .iter()
        .map(|p| ViewPath::read(p, &file))
        .collect::<Result<Vec<_>>>()?;
    let page = view::html(&file, &name, &paths, !a.no_clearance)?;
    write_atomic_with(&a.output, |mut w| {
        std::io::Write::write_all(&mut w, page.as_bytes())
    })?;
    crate::cli::outln!(
        "wrote {} ({:.1} MiB); open it in a browser",
        crate::term::shown(&a.output),
        page.len() as f64 / (1u64 << 20) as f64
    );
    Ok(0)
}
