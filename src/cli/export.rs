//! `confmap export FILE --format c|npy|png|rects -o OUT` (contract §3, §6). What the user typed;
//! the work is in [`crate::export`]. Every output is built in memory and checked before the
//! first file is written, each file atomically (temporary file + rename).

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::cspace::CSpaceFile;
use crate::error::{write_atomic_with, Error, Result};
use crate::export;

/// Output format.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// C99 header + source: packed occupancy and `NAME_collides()` (-o DIR).
    C,
    /// NumPy: occupancy.npy, clearance.npy, axes.json (-o DIR).
    Npy,
    /// A picture of a 2-D section or a montage of a 3-D section (-o FILE.png or FILE.svg).
    Png,
    /// Master–slave rectangle atlas for End Damping (-o DIR).
    Rects,
    /// End Damping controller data: a scenario's safety config and the grouped obstacles of
    /// the driven section, as C for confmap_controller.h (-o DIR; needs --scenario).
    Controller,
}

/// Export a `.cspace` file.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The `.cspace` file.
    pub file: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Output folder (c, npy, rects) or picture file (png; SVG when the name ends in .svg).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// c: name of the files and prefix of every C identifier [default: confmap].
    #[arg(long)]
    pub prefix: Option<String>,
    /// c: occupancy word width, 32 or 64 [default: 32].
    #[arg(long, value_parser = crate::cli::numbers::small(1, 64))]
    pub word: Option<u32>,
    /// png: the section's axes, 2 (picture) or 3 (montage of slices along the third),
    /// comma-separated names, horizontal first; rects: the master turret's two axes.
    #[arg(long)]
    pub axes: Option<String>,
    /// png: the other axes' angles, `name=deg,…`; rects: ignored (the atlas covers every pose).
    #[arg(long, allow_hyphen_values = true)]
    pub at: Option<String>,
    /// png: colour by clearance (needs a clearance section) with a colour bar.
    #[arg(long)]
    pub clearance: bool,
    /// png: circular display, the wrapping (horizontal) axis as angle around a ring and the
    /// other as radius (thesis Figs. 2.17/2.18).
    #[arg(long)]
    pub circular: bool,
    /// png: overlay a planned path (CSV of `plan -o`: header `t_s,<axis names>`).
    #[arg(long)]
    pub path: Option<PathBuf>,
    /// png montage: how many evenly spaced slices to show [default: all up to 12, else 12].
    #[arg(long, value_parser = crate::cli::numbers::count(1, 256))]
    pub slices: Option<usize>,
    /// png: pixels per grid cell [default: chosen for a picture about 720 pixels wide].
    #[arg(long, value_parser = crate::cli::numbers::small(1, 64))]
    pub cell: Option<u32>,
    /// png: text size, 1 to 4 [default: 1] (2 for pictures shown scaled down, e.g. in a README).
    #[arg(long, value_parser = crate::cli::numbers::small(1, 4))]
    pub font_scale: Option<u32>,
    /// rects: the master's elevation limits `lower,upper` [deg], as a scenario's
    /// `elevation_range` [default: the elevation axis' range widened by half a step].
    #[arg(long, allow_hyphen_values = true)]
    pub limits: Option<String>,
    /// rects: n_o, the most obstacle rectangles per slave pose (thesis Alg. 4.5) [default: 6].
    #[arg(long, value_parser = crate::cli::numbers::obstacles)]
    pub max_obstacles: Option<usize>,
    /// controller: the scenario (contract §5) whose limits, barriers, elevation range, lag
    /// and period the controller gets; for a 4-D file its `[master]` picks the section.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    /// Refuse flags that do not belong to the chosen format, naming them.
    fn check_flags(&self) -> Result<()> {
        let f = self.format;
        let mut wrong = Vec::new();
        let mut flag = |on: bool, name: &str, ok: &[Format]| {
            if on && !ok.contains(&f) {
                wrong.push(name.to_string());
            }
        };
        flag(
            self.prefix.is_some(),
            "--prefix",
            &[Format::C, Format::Rects, Format::Controller],
        );
        flag(self.word.is_some(), "--word", &[Format::C]);
        flag(self.axes.is_some(), "--axes", &[Format::Png, Format::Rects]);
        flag(self.at.is_some(), "--at", &[Format::Png]);
        flag(self.clearance, "--clearance", &[Format::Png]);
        flag(self.circular, "--circular", &[Format::Png]);
        flag(self.path.is_some(), "--path", &[Format::Png]);
        flag(self.cell.is_some(), "--cell", &[Format::Png]);
        flag(self.slices.is_some(), "--slices", &[Format::Png]);
        flag(self.font_scale.is_some(), "--font-scale", &[Format::Png]);
        flag(
            self.max_obstacles.is_some(),
            "--max-obstacles",
            &[Format::Rects, Format::Controller],
        );
        flag(self.scenario.is_some(), "--scenario", &[Format::Controller]);
        if wrong.is_empty() {
            Ok(())
        } else {
            Err(Error::input(format!(
                "{} not used by --format {}",
                wrong.join(", "),
                format!("{f:?}").to_lowercase()
            )))
        }
    }
}

/// Every file the export may write (before anything is computed), for the output checks.
fn planned_outputs(a: &Args) -> Vec<PathBuf> {
    let pre = |d: &str| a.prefix.clone().unwrap_or_else(|| d.into());
    match a.format {
        Format::C => {
            let p = pre("confmap");
            vec![
                a.output.join(format!("{p}.h")),
                a.output.join(format!("{p}.c")),
            ]
        }
        Format::Npy => ["occupancy.npy", "clearance.npy", "axes.json"]
            .iter()
            .map(|f| a.output.join(f))
            .collect(),
        Format::Png => vec![a.output.clone()],
        Format::Rects => {
            let p = pre("confmap_rects");
            ["bin", "h", "c"]
                .iter()
                .map(|e| a.output.join(format!("{p}.{e}")))
                .collect()
        }
        Format::Controller => {
            let p = pre("confmap_cd");
            vec![
                a.output.join(format!("{p}.h")),
                a.output.join(format!("{p}.c")),
            ]
        }
    }
}

pub fn run(a: Args) -> Result<u8> {
    a.check_flags()?;
    if let Some(p) = &a.prefix {
        export::c::check_prefix(p)?;
    }
    // Outputs are checked before the input is even read: a refused -o costs nothing.
    if a.format != Format::Png || !a.output.is_dir() {
        check_output_dir(&a.output, a.format, false)?;
        let mut inputs = vec![a.file.as_path()];
        inputs.extend(a.path.as_deref());
        inputs.extend(a.scenario.as_deref());
        // Files in a folder still to be made cannot clash with anything.
        if a.format == Format::Png || a.output.is_dir() {
            for p in planned_outputs(&a) {
                crate::output::check_output(&p, &inputs)?;
            }
        }
    }
    let file = CSpaceFile::read(&a.file)?;
    if a.format == Format::C {
        export::c::check_size(&a.file, file.configs())?;
    }
    check_export_memory(&a, &file)?;
    // npy: occupancy.npy and clearance.npy are streamed after the checks below (10 GB
    // unpacked at 0.5°), axes.json goes with the in-memory outputs.
    let mut streamed: Vec<(PathBuf, u64)> = Vec::new();
    let mut panels = Vec::new();
    // Everything is rendered into memory first: an error leaves nothing behind.
    let outputs: Vec<(PathBuf, Vec<u8>)> = match a.format {
        Format::C => {
            let prefix = a.prefix.clone().unwrap_or_else(|| "confmap".into());
            let word = export::c::Word::from_bits(a.word.unwrap_or(32))?;
            let (h, c) = export::c::c_sources(&file, &prefix, word)?;
            vec![
                (a.output.join(format!("{prefix}.h")), h.into_bytes()),
                (a.output.join(format!("{prefix}.c")), c.into_bytes()),
            ]
        }
        Format::Npy => {
            let (occ, clr) = export::npy::npy_sizes(&file);
            streamed.push((a.output.join("occupancy.npy"), occ));
            if let Some(c) = clr {
                streamed.push((a.output.join("clearance.npy"), c));
            }
            let axes = export::npy::axes_json(&file);
            let text = serde_json::to_string_pretty(&axes).expect("json") + "\n";
            vec![(a.output.join("axes.json"), text.into_bytes())]
        }
        Format::Png => {
            if a.output.is_dir() {
                return Err(Error::input(format!(
                    "-o {}: is a folder; --format png writes one file (e.g. -o section.png)",
                    crate::term::shown(&a.output)
                )));
            }
            let axes = &file.header.axes;
            let sec = export::section::Section::parse(axes, a.axes.as_deref(), a.at.as_deref())?;
            let path = match &a.path {
                None => None,
                Some(p) => Some(export::path_csv::PathCsv::read(p, axes, &[])?),
            };
            let opt = export::png::PngOptions {
                clearance: a.clearance,
                circular: a.circular,
                cell: a.cell,
                slices: a.slices,
                path,
                font_scale: a.font_scale,
            };
            let pic = export::png::render_section(&file, &sec, &opt)?;
            panels = pic.panels.clone();
            for n in &pic.notes {
                eprintln!("note: {n}");
            }
            // SVG when -o ends in .svg, else PNG.
            let bytes = pic.canvas.encode_for(&a.output)?;
            vec![(a.output.clone(), bytes)]
        }
        Format::Rects => {
            let prefix = a.prefix.clone().unwrap_or_else(|| "confmap_rects".into());
            export::c::check_prefix(&prefix)?;
            let roles = export::rects::Roles::parse(&file.header.axes, a.axes.as_deref())?;
            let poses =
                file.header.axes[roles.slave[0]].count * file.header.axes[roles.slave[1]].count;
            let pb = crate::cli::progress(poses as u64, "grouping");
            let limits = match &a.limits {
                None => None,
                Some(l) => match crate::cli::parse_angles("--limits", l)?[..] {
                    [lo, hi] => Some([lo, hi]),
                    _ => {
                        return Err(Error::input(format!(
                            "--limits: `{l}`: give lower,upper [deg]"
                        )))
                    }
                },
            };
            let n_o = a.max_obstacles.unwrap_or(6);
            let atlas = export::rects::build_atlas(&file, &roles, n_o, limits, &|| pb.inc(1))?;
            pb.finish_and_clear();
            let crc = file.occupancy.crc32();
            let (h, c) = atlas.c_sources(&file, &prefix, crc)?;
            vec![
                (a.output.join(format!("{prefix}.bin")), atlas.to_bytes(crc)),
                (a.output.join(format!("{prefix}.h")), h.into_bytes()),
                (a.output.join(format!("{prefix}.c")), c.into_bytes()),
            ]
        }
        Format::Controller => {
            let prefix = a.prefix.clone().unwrap_or_else(|| "confmap_cd".into());
            let path = a.scenario.as_deref().ok_or_else(|| {
                Error::input(
                    "--format controller needs --scenario SCENARIO.toml (its safety config)",
                )
            })?;
            let sc = crate::damp::Scenario::load(path)?;
            let data = export::controller::controller_data(&file, &sc, a.max_obstacles)?;
            let (h, c) = data.c_sources(&prefix)?;
            vec![
                (a.output.join(format!("{prefix}.h")), h.into_bytes()),
                (a.output.join(format!("{prefix}.c")), c.into_bytes()),
            ]
        }
    };
    check_output_dir(&a.output, a.format, true)?;
    for (k, (p, _)) in streamed.iter().enumerate() {
        let n = file.configs() as u64;
        let pb = crate::cli::progress(n, p.file_name().and_then(|f| f.to_str()).unwrap_or("npy"));
        let r = write_atomic_with(p, |w| match k {
            0 => export::npy::write_occupancy_npy(&file, w, &pb),
            _ => export::npy::write_clearance_npy(&file, w, &pb),
        });
        pb.finish_and_clear();
        r?;
    }
    // Files that belong together (header and source, panels, axes.json) are written as a
    // set: all or none under their final names.
    crate::error::write_atomic_set(&outputs)?;
    let files: Vec<String> = streamed
        .iter()
        .map(|(p, _)| crate::term::shown(&p).to_string())
        .chain(
            outputs
                .iter()
                .map(|(p, _)| crate::term::shown(&p).to_string()),
        )
        .collect();
    if a.json {
        let mut v = json!({
            "format": format!("{:?}", a.format).to_lowercase(),
            "input": crate::term::shown(&a.file).to_string(),
            "files": files,
            "bytes": outputs.iter().map(|(_, b)| b.len() as u64).sum::<u64>()
                + streamed.iter().map(|(_, b)| b).sum::<u64>(),
        });
        if a.format == Format::Png {
            v["panels"] = json!(panels);
        }
        crate::cli::emit_json(&v);
    } else {
        for f in &files {
            crate::cli::outln!("wrote {f}");
        }
    }
    Ok(0)
}

/// Refuse an export whose in-memory outputs would not fit (sized by the file's counts; the
/// picture of `png` is bounded in [`export::png`]).
fn check_export_memory(a: &Args, file: &CSpaceFile) -> Result<()> {
    use crate::resources::{check_memory, estimate};
    let n = file.configs() as u64;
    let need = match a.format {
        // Streamed in pieces of 8 Mi configurations (export::npy), whatever the grid.
        Format::Npy => 64 << 20,
        // About 12 characters per 32-bit word of C text (20 per 64-bit word).
        Format::C => estimate(n, 0.75, 1 << 20),
        Format::Png => 0,
        // A copy of the occupancy (master–slave holds its own), one 2-D section unpacked and
        // its grouping scratch.
        Format::Controller => {
            let ax = &file.header.axes;
            let sec = ax.iter().map(|x| x.count as u64).fold(1u64, u64::max);
            estimate(n, 0.125, sec.saturating_mul(sec).saturating_mul(8))
        }
        // Per slave pose: its rectangles; per thread: one master section.
        Format::Rects => {
            let ax = &file.header.axes;
            let sec = ax.iter().map(|x| x.count as u64).fold(1u64, u64::max);
            estimate(n, 1.0, sec.saturating_mul(sec))
        }
    };
    check_memory(
        &format!(
            "{}: --format {} of {n} configurations",
            crate::term::shown(&a.file),
            format!("{:?}", a.format).to_lowercase()
        ),
        need,
    )
}

/// For folder outputs: `-o` must not be an existing non-folder, and its own folder must exist;
/// with `create`, the `-o` folder is made (just before writing, after every input check).
fn check_output_dir(out: &Path, f: Format, create: bool) -> Result<()> {
    if f == Format::Png {
        return Ok(());
    }
    if out.exists() && !out.is_dir() {
        return Err(Error::input(format!(
            "-o {}: exists and is not a folder (--format {} writes a folder)",
            crate::term::shown(&out),
            format!("{f:?}").to_lowercase()
        )));
    }
    if create {
        crate::output::output_dir(out)
    } else if out.is_dir() {
        Ok(())
    } else {
        crate::output::check_output(out, &[])
    }
}
