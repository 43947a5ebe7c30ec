//! The URDFs people have (issue 21 item 3): every `.urdf` of a published corpus (CI: PyPI's
//! `example-robot-data`, 69 robots with their meshes, unpacked by `.ci/run`) through the real
//! binary, `confmap scene SCENE` and `--json`. Each must load (exit 0, the JSON parses) or be
//! refused cleanly: exit 2 with one `error:` line that starts with the scene and the robot —
//! never a panic (101), a signal, or a run past [`PER_FILE`]. Prints how many loaded and the
//! refusals grouped by reason.
//!
//! `CONFMAP_URDF_CORPUS` is the folder searched (recursively) for `.urdf` files. Each scene
//! maps `package://NAME` to the corpus folder's parent when it is called NAME (the
//! `example-robot-data` layout: `share/example-robot-data/robots/…`) and to every folder
//! directly inside it (`package://ur_description/…`). Without the variable the test skips,
//! loudly, unless `CONFMAP_REQUIRE_URDF_CORPUS=1` (CI), which makes that a failure.
//! `CONFMAP_URDF_CORPUS_SPACING` sets `point_spacing` [mm] (default 50: the whole corpus loads
//! twice in about 20 s with a debug binary on 2 cores).
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest one `confmap scene` may take on one file (the slowest takes under 1 s).
const PER_FILE: Duration = Duration::from_secs(60);

/// Straight to the process's stderr: the test harness captures `eprintln!` of passing tests,
/// and a skip or the corpus summary must show in every CI log.
fn loud(s: &str) {
    use std::io::Write;
    std::io::stderr().write_all(s.as_bytes()).ok();
}

fn urdfs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            urdfs(&p, out);
        } else if p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            out.push(p);
        }
    }
}

/// A TOML basic string.
fn toml_str(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// A scene holding only `urdf` (one dummy axis, since a scene needs one), its packages
/// resolved as the module doc says.
fn scene_for(urdf: &Path, corpus: &Path, spacing: f64) -> String {
    let mut packages = BTreeMap::new();
    if let (Some(parent), Some(name)) =
        (corpus.parent(), corpus.parent().and_then(|p| p.file_name()))
    {
        packages.insert(name.to_string_lossy().to_string(), parent.to_path_buf());
    }
    if let Ok(rd) = std::fs::read_dir(corpus) {
        for e in rd.flatten().filter(|e| e.path().is_dir()) {
            packages.insert(e.file_name().to_string_lossy().to_string(), e.path());
        }
    }
    let mut s = format!(
        "name = \"corpus\"\nsafe_distance = {spacing:?}\npoint_spacing = {spacing:?}\n\n[packages]\n"
    );
    for (k, v) in &packages {
        s += &format!("{} = {}\n", toml_str(k), toml_str(&v.to_string_lossy()));
    }
    s += "\n[[joint]]\nname = \"dummy\"\nparent = \"world\"\naxis = [0.0, 1.0, 0.0]\npivot = [0.0, 0.0, 0.0]\nmin = 0.0\nmax = 0.0\nstep = 1.0\n";
    s += &format!(
        "\n[[robot]]\nname = \"r\"\nurdf = {}\n",
        toml_str(&urdf.to_string_lossy())
    );
    s
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    seconds: f64,
}

/// `confmap ARGS` in `dir`, killed after [`PER_FILE`] (then `code` is `None`).
fn run(dir: &Path, args: &[&str]) -> Run {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drained on threads, so a chatty child cannot block on a full pipe while we wait.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let to = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut so, &mut s).ok();
        s
    });
    let te = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut se, &mut s).ok();
        s
    });
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break Some(st);
        }
        if t0.elapsed() > PER_FILE {
            child.kill().ok();
            child.wait().ok();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let seconds = t0.elapsed().as_secs_f64();
    let (stdout, stderr) = (to.join().unwrap(), te.join().unwrap());
    let code = match status {
        None => None,
        Some(st) => {
            #[cfg(unix)]
            if let Some(sig) = std::os::unix::process::ExitStatusExt::signal(&st) {
                panic!("{args:?}: killed by signal {sig}; stderr: {stderr}");
            }
            st.code()
        }
    };
    Run {
        code,
        stdout,
        stderr,
        seconds,
    }
}

/// The reason of a refusal, for grouping: the known kinds by name, else the message's tail.
fn reason(msg: &str) -> String {
    for (needle, kind) in [
        ("COLLADA", "COLLADA (.dae) collision mesh"),
        ("xacro, not URDF", "unexpanded xacro"),
        ("no <link>", "no <link> (an empty robot)"),
        ("`scale`", "mesh scale"),
        ("is missing or not a regular file", "missing mesh file"),
        ("cannot resolve `package://", "unresolvable package://"),
        ("not a valid URDF", "not XML"),
        (
            "must match [A-Za-z0-9]",
            "link or joint name unfit for a scene name",
        ),
    ] {
        if msg.contains(needle) {
            return kind.into();
        }
    }
    let tail = msg.rsplit(": ").next().unwrap_or(msg);
    format!("other: {tail}")
}

/// `CONFMAP_URDF_CORPUS`, or a loud skip of `test` (a failure under
/// `CONFMAP_REQUIRE_URDF_CORPUS=1`, as in CI).
fn corpus_or_skip(test: &str) -> Option<PathBuf> {
    let corpus = std::env::var_os("CONFMAP_URDF_CORPUS").map(PathBuf::from);
    if corpus.is_none() {
        let required = std::env::var("CONFMAP_REQUIRE_URDF_CORPUS").is_ok_and(|v| v == "1");
        loud(&format!(
            "\n\
             ************************************************************************\n\
             SKIP tests/urdf_corpus.rs {test}: CONFMAP_URDF_CORPUS is not set, so no\n\
             published URDF was loaded. .ci/run sets it (PyPI example-robot-data).\n\
             ************************************************************************\n"
        ));
        assert!(
            !required,
            "CONFMAP_REQUIRE_URDF_CORPUS=1 but CONFMAP_URDF_CORPUS is not set"
        );
    }
    corpus
}

#[test]
fn every_corpus_urdf_loads_or_is_refused_cleanly() {
    let Some(corpus) = corpus_or_skip("every_corpus_urdf_loads_or_is_refused_cleanly") else {
        return;
    };
    let spacing: f64 = std::env::var("CONFMAP_URDF_CORPUS_SPACING")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(50.0);
    let mut files = Vec::new();
    urdfs(&corpus, &mut files);
    assert!(
        !files.is_empty(),
        "CONFMAP_URDF_CORPUS = {}: no .urdf file in it",
        corpus.display()
    );
    let tmp = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let (mut loaded, mut slowest) = (0, (0.0f64, PathBuf::new()));
    let mut refused: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut failures = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&corpus).unwrap_or(f).display().to_string();
        std::fs::write(
            tmp.path().join("scene.toml"),
            scene_for(f, &corpus, spacing),
        )
        .unwrap();
        let plain = run(tmp.path(), &["scene", "scene.toml"]);
        let json = run(tmp.path(), &["scene", "scene.toml", "--json"]);
        for r in [&plain, &json] {
            if r.seconds > slowest.0 {
                slowest = (r.seconds, f.clone());
            }
        }
        let mut fail = |m: String| failures.push(format!("{rel}: {m}"));
        match (plain.code, json.code) {
            (None, _) | (_, None) => fail(format!("ran past {PER_FILE:?}")),
            (Some(0), Some(0)) => match serde_json::from_str::<serde_json::Value>(&json.stdout) {
                Ok(v) if v["bodies"].is_array() && v["joints"].is_array() => loaded += 1,
                _ => fail(format!("exit 0 but --json printed: {}", json.stdout)),
            },
            (Some(2), Some(2)) => {
                for r in [&plain, &json] {
                    let e = r.stderr.trim_end();
                    if e.lines().count() != 1
                        || !e.starts_with("error: scene.toml: [[robot]] `r`: ")
                    {
                        fail(format!(
                            "refused without one `error: scene.toml: [[robot]] `r`: …` line: {e}"
                        ));
                    }
                    if !r.stdout.is_empty() {
                        fail(format!("refused but printed on stdout: {}", r.stdout));
                    }
                }
                refused
                    .entry(reason(plain.stderr.trim_end()))
                    .or_default()
                    .push(rel.clone());
            }
            (a, b) => fail(format!(
                "exit {a:?} (plain) / {b:?} (--json), want 0 or 2; stderr: {}",
                plain.stderr.trim_end()
            )),
        }
    }
    let n_refused: usize = refused.values().map(Vec::len).sum();
    let mut summary = format!(
        "URDF corpus {}: {} files, {loaded} loaded, {n_refused} refused, {} failed ({:.1} s, point_spacing {spacing} mm; slowest run {:.2} s: {})\n",
        corpus.display(),
        files.len(),
        failures.len(),
        t0.elapsed().as_secs_f64(),
        slowest.0,
        slowest.1.display()
    );
    for (why, which) in &refused {
        summary += &format!("  refused, {why}: {}\n", which.len());
        for w in which {
            summary += &format!("    {w}\n");
        }
    }
    loud(&summary);
    assert!(
        failures.is_empty(),
        "{} of {} corpus URDFs failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

/// Runs `scripts/panda_scene.sh CORPUS DIR STEPS…` (it must succeed); returns the script's path.
fn panda_scenes(corpus: &Path, dir: &Path, steps: &[&str]) -> PathBuf {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/panda_scene.sh");
    let o = Command::new("bash")
        .arg(&script)
        .arg(corpus)
        .arg(dir)
        .args(steps)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    script
}

/// `scripts/panda_scene.sh` (the README's public-arm figures are measured on its scenes) writes
/// the scene the README describes: three axes of 133 × 81 × 69 values at 2.5° (743 337
/// configurations), 13 bodies, 50 checked pairs.
#[test]
fn panda_scene_script_writes_the_documented_scene() {
    let Some(corpus) = corpus_or_skip("panda_scene_script_writes_the_documented_scene") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let script = panda_scenes(&corpus, dir.path(), &["2.5"]);
    let scene = dir.path().join("panda_2.5.toml");
    let r = run(dir.path(), &["scene", scene.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let j: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let counts: Vec<u64> = j["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["grid"]["count"].as_u64().unwrap())
        .collect();
    assert_eq!(counts, [133, 81, 69], "{}", r.stdout);
    assert_eq!(j["bodies"].as_array().unwrap().len(), 13);
    assert_eq!(j["pairs"].as_array().unwrap().len(), 50);
    // Refused cleanly without the corpus.
    let o = Command::new("bash")
        .arg(&script)
        .arg(dir.path())
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// The memory estimate a build is refused by holds on the public arm at fine grids too:
/// `peak ≤ estimate ≤ 2·peak + 96 MiB` (the bound `tests/cli_build.rs` checks on the bundled
/// scenes). The arm's 3-axis chain is kept per row against the table (`cpu::Poses`), which the
/// estimate once counted as a 64 B table per pose: 2.1 GiB at 1° against a 140 MB peak, and
/// 16.2 GiB at 0.5° (README changelog).
#[test]
fn panda_memory_estimate_holds_at_fine_grids() {
    let Some(corpus) = corpus_or_skip("panda_memory_estimate_holds_at_fine_grids") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    panda_scenes(&corpus, dir.path(), &["2.5", "1"]);
    let slack = 96u64 << 20;
    for step in ["2.5", "1"] {
        let scene = dir.path().join(format!("panda_{step}.toml"));
        let out = Command::new(env!("CARGO_BIN_EXE_confmap"))
            .arg("build")
            .arg(&scene)
            .args(["--backend", "cpu", "--json", "-o"])
            .arg(dir.path().join("x.cspace"))
            // A budget the build cannot miss beside other tests: the estimate is checked here,
            // not the refusal.
            .env("CONFMAP_MEMORY_LIMIT", "64GiB")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let est = v["memory"]["estimate_bytes"].as_u64().unwrap();
        let peak = v["memory"]["peak_rss_bytes"].as_u64().unwrap();
        loud(&format!(
            "memory: panda at {step}°: estimate {:.1} MiB, peak {:.1} MiB\n",
            est as f64 / (1u64 << 20) as f64,
            peak as f64 / (1u64 << 20) as f64
        ));
        assert!(
            peak <= est && est <= 2 * peak + slack,
            "panda at {step}°: estimate {est} B against peak {peak} B"
        );
    }
}
