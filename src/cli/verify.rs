//! `confmap verify SCENE FILE.cspace [--samples N|all] [--seed S] [--json]` and
//! `confmap verify SCENE --path PATH.csv [--plot PROFILE.png] [--json]` (contract §8).

use std::path::PathBuf;

use crate::cspace::CSpaceFile;
use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::verify::{path, plot, sample, Model};

/// Check a `.cspace` file, or a path's whole motion, against the true surfaces.
///
/// Exit codes: 0 all agree / the path is clear, 1 a violation / the path collides, 2 bad input.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene TOML the file or path belongs to.
    pub scene: PathBuf,
    /// `.cspace` file to check (first form).
    pub file: Option<PathBuf>,
    /// Random grid configurations to check, or `all`.
    #[arg(long, default_value = "1000")]
    pub samples: String,
    /// Seed of the random configurations (and of the cell points).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Random points checked inside each free cell of a `certified` file.
    #[arg(long, default_value_t = 2, value_parser = crate::cli::numbers::count(0, 1000))]
    pub cell_points: usize,
    /// A path CSV (`t_s,<axis names…>`, absolute angles, as `plan -o` writes) to follow
    /// (second form).
    #[arg(long)]
    pub path: Option<PathBuf>,
    /// With `--path`: draw the clearance along the path against time (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn parse_samples(s: &str) -> Result<sample::Count> {
    if s == "all" {
        return Ok(sample::Count::All);
    }
    match s.parse::<u64>() {
        Ok(n) if (1..=crate::cli::numbers::MAX_COUNT).contains(&n) => Ok(sample::Count::N(n)),
        _ => Err(Error::input(format!(
            "--samples: `{}` is not a whole number from 1 to {} or `all`",
            crate::term::esc(&s.chars().take(40).collect::<String>()),
            crate::cli::numbers::MAX_COUNT
        ))),
    }
}

pub fn run(a: Args) -> Result<u8> {
    let progress = !a.json;
    match (&a.file, &a.path) {
        (Some(_), Some(_)) => Err(Error::input(
            "give either FILE.cspace or --path PATH.csv, not both",
        )),
        (None, None) => Err(Error::input(
            "give FILE.cspace (configuration check) or --path PATH.csv (path check)",
        )),
        (Some(file), None) => {
            if a.plot.is_some() {
                return Err(Error::input("--plot needs --path"));
            }
            let count = parse_samples(&a.samples)?;
            let bundled = crate::cli::scenes::resolve(&a.scene)?;
            let scene = Scene::load(&bundled.path)?;
            let f = CSpaceFile::read(file)?;
            let sub = Model::scene_for_file(&scene, &f.header, file)?;
            let model = Model::new(&sub)?;
            let opts = sample::Options {
                count,
                seed: a.seed,
                cell_points: a.cell_points,
                progress,
            };
            let r = sample::check(&model, &f, &opts)?;
            if a.json {
                crate::cli::emit_json(&r.to_json());
            } else {
                crate::cli::outln!(
                    "{}: {} configurations against the surfaces of {}: {} agree, {} band, {} false collisions, {} missed collisions{} ({:.2} s, {:.0} configs/s)",
                    crate::term::shown(&file),
                    r.samples,
                    crate::term::shown(&a.scene),
                    r.agree,
                    r.band,
                    r.false_collision,
                    r.missed_collision,
                    if r.cell_points > 0 {
                        format!(", {} cell points", r.cell_points)
                    } else {
                        String::new()
                    },
                    r.seconds,
                    r.samples as f64 / r.seconds.max(1e-9)
                );
                for w in r.worst.iter().take(if r.violations() > 0 { 10 } else { 3 }) {
                    crate::cli::outln!(
                        "  {} at {} (bit {}): pair {}, surface {} mm, threshold {} mm",
                        w["verdict"].as_str().unwrap_or("?"),
                        w["checked_at"],
                        w["bit"],
                        w["pair"],
                        w["surface_mm"],
                        w["threshold_mm"]
                    );
                }
            }
            Ok(if r.violations() > 0 { 1 } else { 0 })
        }
        (None, Some(csv)) => {
            if let Some(p) = &a.plot {
                crate::output::check_output(p, &[csv, &a.scene])
                    .map_err(|e| e.context("--plot"))?;
            }
            let bundled = crate::cli::scenes::resolve(&a.scene)?;
            let scene = Scene::load(&bundled.path)?;
            let names = path::csv_axes(csv)?;
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let sub = Model::scene_for_axes(&scene, &names)
                .map_err(|e| e.context(crate::term::shown(&csv)))?;
            let model = Model::new(&sub)?;
            let rows = path::read_csv(&model, csv)?;
            let r = path::check(&model, &rows, progress);
            if let Some(p) = &a.plot {
                let prof = path::profile(&model, &rows, 16);
                plot::plot(&prof, &r, p)?;
            }
            if a.json {
                let mut v = r.to_json();
                v["plot"] =
                    serde_json::json!(a.plot.as_ref().map(|p| crate::term::shown(&p).to_string()));
                crate::cli::emit_json(&v);
            } else {
                crate::cli::outln!(
                    "{}: {} moves, min surface clearance {:.4} mm at t = {:.3} s{}; {} ({:.3} s)",
                    crate::term::shown(&csv),
                    r.moves,
                    r.min_clearance_mm,
                    r.at_t_s,
                    r.pair
                        .as_ref()
                        .map_or(String::new(), |p| format!(" between {} and {}", p[0], p[1])),
                    if r.collides {
                        format!("COLLIDES (≤ δ = {} mm)", r.safe_distance)
                    } else {
                        "clear".into()
                    },
                    r.seconds
                );
            }
            Ok(if r.collides { 1 } else { 0 })
        }
    }
}
