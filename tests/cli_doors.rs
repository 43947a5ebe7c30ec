//! Tests by class, generated from the interface (issue 25, item 7): this walks clap's command
//! definition (`Cli::command()`), so a flag is covered the day it is added.
//!
//! - Every argument that takes a file gets a FIFO, `/dev/zero`, a folder, a symlink loop and
//!   (inputs only) a 64 GiB sparse file: the command must end by itself (no hang on the FIFO, no
//!   endless read of `/dev/zero`), with exit 2 and one `error:` line, never a panic or a signal.
//! - Every numeric argument gets 0, −1, 2⁶⁴−1, NaN and 1e308: exit 0 (the value is in range
//!   and the work is bounded) or 2 (refused by its parser), never a panic, within a time bound.
//!
//! Each subcommand has a base invocation here that succeeds; a subcommand without one fails
//! the test, so a new command cannot slip past the doors.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use clap::CommandFactory;
use confmap::cli::Cli;

const BIN: &str = env!("CARGO_BIN_EXE_confmap");
/// Longest any single run may take (debug binary, tiny inputs, a loaded 2-core machine).
const LIMIT: Duration = Duration::from_secs(90);

struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn p(&self, name: &str) -> String {
        self.dir.path().join(name).to_string_lossy().into_owned()
    }
}

/// Run `confmap args` with a time bound; returns (exit code, stderr). A signal or a hang fails.
fn run(args: &[String], cwd: &Path) -> (i32, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .env("CONFMAP_PROGRESS_INTERVAL_S", "3600")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn confmap");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("confmap {args:?}: still running after {LIMIT:?} (a hang or unbounded work)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    if let Some(sig) = status.signal() {
        panic!("confmap {args:?}: killed by signal {sig}\n{err}");
    }
    let code = status.code().unwrap();
    assert_ne!(code, 101, "confmap {args:?}: panicked\n{err}");
    (code, err)
}

/// Inputs every base invocation can use, made once: the bundled 5° double turret, a `.cspace`
/// built from it, two shards, a planned path and a drive scenario.
fn fixture() -> Fixture {
    let f = Fixture {
        dir: tempfile::tempdir().unwrap(),
    };
    let d = f.dir.path();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = root.join("meshes/double_turret/scene_5deg.toml");
    let ok = |args: &[&str]| {
        let a: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        let (c, e) = run(&a, d);
        assert_eq!(c, 0, "fixture: confmap {args:?}\n{e}");
    };
    let scene = scene.to_str().unwrap();
    ok(&["build", scene, "-o", &f.p("w.cspace")]);
    ok(&["build", scene, "--shard", "0/2", "-o", &f.p("s1.cspace")]);
    ok(&["build", scene, "--shard", "1/2", "-o", &f.p("s2.cspace")]);
    ok(&[
        "plan",
        &f.p("w.cspace"),
        "--start",
        "40,-10,160,15",
        "--target",
        "265,0,10,-10",
        "-o",
        &f.p("path.csv"),
    ]);
    std::fs::copy(
        root.join("fuzz/seeds/scenario_toml/position_4_targets.toml"),
        d.join("scenario.toml"),
    )
    .unwrap();
    f
}

/// The base invocation of each subcommand (it succeeds): argument ids → values, positionals in
/// order. `SCENE`, `CSPACE`, … are replaced by the fixture's files, `OUT:name` by a fresh path.
fn bases() -> BTreeMap<&'static str, Vec<&'static str>> {
    BTreeMap::from([
        ("build", vec!["SCENE", "-o", "OUT:b.cspace"]),
        ("merge", vec!["SHARD1", "SHARD2", "-o", "OUT:m.cspace"]),
        ("inspect", vec!["CSPACE"]),
        ("scene", vec!["SCENE"]),
        ("query", vec!["CSPACE", "--at", "40,-10,160,15"]),
        (
            "plan",
            vec![
                "CSPACE",
                "--start",
                "40,-10,160,15",
                "--target",
                "265,0,10,-10",
                "-o",
                "OUT:p.csv",
            ],
        ),
        ("stats", vec!["CSPACE", "--runs", "2"]),
        ("drive", vec!["SCENARIO", "-o", "OUT:d.csv"]),
        (
            "export",
            vec![
                "CSPACE",
                "--format",
                "png",
                "--axes",
                "t1,e1",
                "--at",
                "t2=160,e2=15",
                "-o",
                "OUT:e.png",
            ],
        ),
        (
            "bench",
            vec![
                "--suite",
                "planner",
                "--cspace",
                "CSPACE",
                "--queries",
                "2",
                "--runs",
                "1",
            ],
        ),
        ("verify", vec!["SCENE", "CSPACE", "--samples", "20"]),
        ("view", vec!["CSPACE", "-o", "OUT:v.html"]),
        ("scenes", vec!["--extract", "OUT:extracted"]),
        ("completions", vec!["bash"]),
        (
            "collision-matrix",
            vec![
                "ARMSCENE",
                "--robot",
                "left",
                "--max-boxes",
                "300",
                "-o",
                "OUT:m.srdf",
            ],
        ),
    ])
}

fn expand(f: &Fixture, words: &[&str]) -> Vec<String> {
    words
        .iter()
        .map(|w| match *w {
            "SCENE" => Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("meshes/double_turret/scene_5deg.toml")
                .to_string_lossy()
                .into_owned(),
            "CSPACE" => f.p("w.cspace"),
            "SHARD1" => f.p("s1.cspace"),
            "SHARD2" => f.p("s2.cspace"),
            "SCENARIO" => f.p("scenario.toml"),
            "PATH" => f.p("path.csv"),
            "ARMSCENE" => Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("meshes/dual_arm_cell/scene.toml")
                .to_string_lossy()
                .into_owned(),
            w if w.starts_with("OUT:") => {
                let p = f.p(&format!("out-{}", &w[4..]));
                let _ = std::fs::remove_file(&p);
                let _ = std::fs::remove_dir_all(&p);
                p
            }
            w => w.to_string(),
        })
        .collect()
}

/// The flag of `arg` (`--long` or `-s`), or `None` for a positional.
fn flag(arg: &clap::Arg) -> Option<String> {
    arg.get_long()
        .map(|l| format!("--{l}"))
        .or_else(|| arg.get_short().map(|s| format!("-{s}")))
}

/// `base` with `arg` given `value`: an existing occurrence replaced, else added.
fn with_value(cmd: &clap::Command, base: &[String], arg: &clap::Arg, value: &str) -> Vec<String> {
    let mut v = base.to_vec();
    match flag(arg) {
        Some(fl) => {
            let alias = arg.get_long().map(|l| format!("--{l}"));
            let short = arg.get_short().map(|s| format!("-{s}"));
            if let Some(i) = v
                .iter()
                .position(|w| Some(w) == alias.as_ref() || Some(w) == short.as_ref())
            {
                v[i + 1] = value.to_string();
            } else {
                v.push(fl);
                v.push(value.to_string());
            }
        }
        None => {
            // The positional's place among the positionals of the base invocation.
            let k = cmd
                .get_positionals()
                .position(|p| p.get_id() == arg.get_id())
                .unwrap();
            let mut seen = 0;
            let mut i = 1;
            let mut placed = false;
            while i < v.len() {
                if v[i].starts_with('-') && v[i].len() > 1 {
                    i += 2; // every flag of a base takes one value, booleans aside
                    continue;
                }
                if seen == k {
                    v[i] = value.to_string();
                    placed = true;
                    break;
                }
                seen += 1;
                i += 1;
            }
            if !placed {
                v.push(value.to_string());
            }
        }
    }
    v
}

fn is_path(arg: &clap::Arg) -> bool {
    let t = arg.get_value_parser().type_id();
    t == clap::builder::ValueParser::path_buf().type_id()
        // `plan FILE` is text (a file, or several for a chain): still a file.
        || matches!(arg.get_value_names(), Some(n) if n.iter().any(|n| n.as_str().contains("FILE")))
        || arg.get_id().as_str() == "file"
}

fn is_number(arg: &clap::Arg) -> bool {
    use clap::builder::ValueParser;
    let t = arg.get_value_parser().type_id();
    [
        clap::value_parser!(usize).into(),
        clap::value_parser!(u64).into(),
        clap::value_parser!(u32).into(),
        clap::value_parser!(f64).into(),
        ValueParser::new(clap::builder::RangedU64ValueParser::<usize>::new()),
        ValueParser::new(clap::builder::RangedU64ValueParser::<u64>::new()),
        ValueParser::new(clap::builder::RangedU64ValueParser::<u32>::new()),
    ]
    .iter()
    .any(|p: &ValueParser| p.type_id() == t)
}

fn is_output(arg: &clap::Arg) -> bool {
    matches!(arg.get_id().as_str(), "output" | "plot" | "extract")
}

/// Hostile things to pass as a file, by name.
fn hostile_files(d: &Path) -> Vec<(String, String)> {
    let fifo = d.join("fifo");
    if !fifo.exists() {
        assert!(Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        std::os::unix::fs::symlink(d.join("loop-b"), d.join("loop-a")).unwrap();
        std::os::unix::fs::symlink(d.join("loop-a"), d.join("loop-b")).unwrap();
        std::fs::create_dir(d.join("folder")).unwrap();
        let big = std::fs::File::create(d.join("huge.cspace")).unwrap();
        big.set_len(64 << 30).unwrap();
    }
    let s = |p: PathBuf| p.to_string_lossy().into_owned();
    vec![
        ("a FIFO".into(), s(fifo)),
        ("/dev/zero".into(), "/dev/zero".into()),
        ("a folder".into(), s(d.join("folder"))),
        ("a symlink loop".into(), s(d.join("loop-a"))),
        ("a 64 GiB sparse file".into(), s(d.join("huge.cspace"))),
    ]
}

#[test]
fn every_file_and_number_argument_of_every_subcommand() {
    let f = fixture();
    let hostile = hostile_files(f.dir.path());
    let bases = bases();
    let cli = Cli::command();
    let mut files = 0;
    let mut numbers = 0;
    let mut report = Vec::new();
    for sub in cli.get_subcommands() {
        let name = sub.get_name();
        let Some(words) = bases.get(name) else {
            panic!("subcommand `{name}` has no base invocation in tests/cli_doors.rs: add one");
        };
        let mut base = vec![name.to_string()];
        base.extend(expand(&f, words));
        let (c, e) = run(&base, f.dir.path());
        assert_eq!(c, 0, "base invocation confmap {base:?} must succeed\n{e}");
        for arg in sub.get_arguments() {
            if is_path(arg) {
                for (what, value) in &hostile {
                    if is_output(arg) && what.contains("sparse") {
                        continue; // an existing regular file is a fine output: it is replaced
                    }
                    let takes_dir = matches!(arg.get_value_names(), Some(n) if n.iter().any(|n| n.as_str() == "DIR"));
                    if takes_dir && what == "a folder" {
                        continue; // `scenes --extract DIR`: a folder is what it takes
                    }
                    let args = with_value(sub, &base, arg, value);
                    let (c, e) = run(&args, f.dir.path());
                    assert_eq!(
                        c,
                        2,
                        "confmap {args:?}: {what} as `{}` must be refused with exit 2\n{e}",
                        arg.get_id()
                    );
                    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("error:")).collect();
                    assert_eq!(lines.len(), 1, "one error line: {e}");
                    files += 1;
                }
            } else if is_number(arg) {
                for value in ["0", "-1", "18446744073709551615", "NaN", "1e308"] {
                    let args = with_value(sub, &base, arg, value);
                    let (c, e) = run(&args, f.dir.path());
                    assert!(
                        c == 0 || c == 2,
                        "confmap {args:?}: exit {c}, expected 0 (in range) or 2 (refused)\n{e}"
                    );
                    if c == 2 {
                        assert!(e.contains("error:"), "{args:?}: {e}");
                    }
                    report.push(format!("{name} {} {value}: {c}", arg.get_id()));
                    numbers += 1;
                }
            }
        }
    }
    eprintln!(
        "cli_doors: {files} hostile file arguments and {numbers} numeric values over {} \
         subcommands\n  {}",
        cli.get_subcommands().count(),
        report.join("\n  ")
    );
    assert!(
        files >= 40 && numbers >= 40,
        "{files} files, {numbers} numbers"
    );
}
