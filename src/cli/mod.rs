//! Command line (contract §3): what the user typed (clap structs, one file per command),
//! dispatched to the library. A command's result, human or `--json` (exactly one object), goes
//! to stdout through [`outln!`]; progress, warnings and status lines go to stderr.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::Result;

pub mod bench;
pub mod build;
pub mod collision_matrix;
pub mod completions;
pub mod drive;
pub mod export;
pub mod inspect;
pub mod merge;
pub mod numbers;
pub mod plan;
pub mod query;
pub mod scene;
pub mod scenes;
pub mod stats;
pub mod stdout;
pub mod verify;
pub mod view;

#[cfg(feature = "gpu")]
macro_rules! features {
    () => {
        "gpu"
    };
}
#[cfg(not(feature = "gpu"))]
macro_rules! features {
    () => {
        "none (no gpu)"
    };
}

/// `confmap --version`: the version, the git commit it was built from and the compiled features.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("CONFMAP_GIT_COMMIT"),
    "; features: ",
    features!(),
    ")"
);

const AFTER_HELP: &str = "\
With no command, confmap runs `confmap build` on the default scene, the double turret at 2°
(meshes/double_turret/scene.toml; bundled in the binary, so it works from any folder), and
writes out/double-turret.cspace.

Examples:
  confmap                                        build the default scene
  confmap scenes                                 list the bundled scenes
  confmap inspect out/double-turret.cspace       header and occupancy of a file
  confmap query out/double-turret.cspace --at 40,-10,160,16
  confmap plan out/double-turret.cspace --start 40,-10,160,16 --target 264,0,10,-10 -o path.csv
  confmap completions bash > /etc/bash_completion.d/confmap

Results go to stdout (`--json`: exactly one JSON object), progress and notes to stderr.
Exit codes: 0 success, 1 runtime failure, 2 bad usage or bad input.";

/// Robot configuration spaces from point clouds: build, plan, drive, export.
#[derive(Parser, Debug)]
#[command(name = "confmap", version = VERSION, about, long_about = None, after_help = AFTER_HELP)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands. With none, `confmap` runs `build` on the default scene.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Build the C-space of a scene into a `.cspace` file.
    Build(build::Args),
    /// Join shard files of `build --shard I/N` into one `.cspace` file (contract §9).
    Merge(merge::Args),
    /// Show a `.cspace` file's header and occupancy summary.
    Inspect(inspect::Args),
    /// Show a scene as resolved: joints, bodies, checked pairs (URDF robots included).
    Scene(scene::Args),
    /// Look up one configuration in a `.cspace` file.
    Query(query::Args),
    /// Plan a collision-free path (thesis ch. 3).
    Plan(plan::Args),
    /// Random start/target runs of the planner (thesis §3.2.1).
    Stats(stats::Args),
    /// Simulate End Damping on a scenario (thesis ch. 4).
    Drive(drive::Args),
    /// Export a `.cspace` for controllers and people (C header, npy, png, rects).
    Export(export::Args),
    /// Benchmarks with ratios against baselines measured in the same run.
    Bench(bench::Args),
    /// Check a `.cspace` file or a path's whole motion against the true surfaces (§8).
    Verify(verify::Args),
    /// Classify a robot's link pairs over the whole joint ranges; write MoveIt's SRDF.
    CollisionMatrix(collision_matrix::Args),
    /// Write a self-contained HTML page to explore a `.cspace` file in a browser.
    View(view::Args),
    /// List the scenes bundled in the binary, or write them out (`--extract DIR`).
    Scenes(scenes::Args),
    /// Print a shell completion script (bash, zsh, fish) on stdout.
    Completions(completions::Args),
}

/// Entry point used by `main.rs`.
pub fn main() -> ExitCode {
    // The command line shows progress bars; the library alone stays silent.
    crate::progress::set_enabled(true);
    // No output may replace a file the command read (issue 25), whatever its spelling.
    crate::input::track_reads(true);
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    crate::output::install_signal_cleanup();
    // A malformed environment variable is refused before any command runs (issue 25).
    if let Err(e) = crate::env::check() {
        eprintln!("error: {}", crate::term::message(&e.to_string()));
        return ExitCode::from(e.exit_code());
    }
    match dispatch(
        cli.command
            .unwrap_or_else(|| Command::Build(build::Args::default())),
    ) {
        Ok(code) => {
            stdout::flush();
            ExitCode::from(code)
        }
        Err(e) => {
            // Messages quote names from files: no raw control characters reach the terminal.
            eprintln!("error: {}", crate::term::message(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
    }
}

/// A command line from bytes (arguments split at NUL, or at whitespace when there is none),
/// parsed by clap with every flag's parser (the numbers door) and never run: the entry point of
/// the `cli_args` fuzz target.
pub fn fuzz_args(bytes: &[u8]) -> Result<usize> {
    let t = String::from_utf8_lossy(bytes);
    let words: Vec<&str> = if t.contains('\0') {
        t.split('\0').collect()
    } else {
        t.split_whitespace().collect()
    };
    let argv = std::iter::once("confmap").chain(words.iter().copied());
    Cli::try_parse_from(argv)
        .map(|_| words.len())
        .map_err(|e| crate::error::Error::input(e.kind().to_string()))
}

/// Run one command; returns the exit code for outcomes that are not errors (e.g. no path: 1).
pub fn dispatch(cmd: Command) -> Result<u8> {
    match cmd {
        Command::Build(a) => build::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Query(a) => query::run(a),
        Command::Scene(a) => scene::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Stats(a) => stats::run(a),
        Command::Drive(a) => drive::run(a),
        Command::Export(a) => export::run(a),
        Command::View(a) => view::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Verify(a) => verify::run(a),
        Command::CollisionMatrix(a) => collision_matrix::run(a),
        Command::Scenes(a) => scenes::run(a),
        Command::Completions(a) => completions::run(a),
    }
}

pub(crate) use stdout::{outln, reportln};

/// Print exactly one JSON object on stdout.
pub fn emit_json(v: &serde_json::Value) {
    outln!("{}", serde_json::to_string_pretty(v).expect("json"));
}

/// Parse a comma-separated list of angles, naming the flag on error.
pub fn parse_angles(flag: &str, s: &str) -> Result<Vec<f64>> {
    s.split(',')
        .map(|t| {
            let t = t.trim();
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| crate::error::Error::input(format!("{flag}: `{t}` is not a number")))
        })
        .collect()
}

/// Say on stderr when `given` angles (of `flag`) are not grid values, and what they snapped to
/// (`idx`): a plan or a lookup for another configuration than typed must not pass silently. A
/// full-turn axis's angle that differs by whole turns only is not a snap.
pub fn snap_notice(flag: &str, grid: &crate::cspace::Grid, given: &[f64], idx: &[usize]) {
    let snapped = grid.angles(idx);
    let moved: Vec<String> = grid
        .axes
        .iter()
        .zip(given.iter().zip(&snapped))
        .filter(|(ax, (g, s))| {
            let d = *g - *s;
            let d = if ax.wrap {
                d - 360.0 * (d / 360.0).round()
            } else {
                d
            };
            d.abs() > 1e-9
        })
        .map(|(ax, (g, s))| {
            format!(
                "{} {g} → {}",
                crate::term::esc(&ax.name),
                crate::plan::output::tidy(*s)
            )
        })
        .collect();
    if !moved.is_empty() {
        eprintln!(
            "note: {flag} snapped to the grid: {} ({})",
            snapped
                .iter()
                .map(|s| crate::plan::output::tidy(*s).to_string())
                .collect::<Vec<_>>()
                .join(","),
            moved.join(", ")
        );
    }
}

/// A progress bar on stderr (the library's [`crate::progress::bar`], which `main` enables).
pub use crate::progress::bar as progress;
