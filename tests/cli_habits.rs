//! Issue 22: the command line behaves like the tools people already use. Every test runs the
//! real binary in a fresh temp folder: results on stdout and notes on stderr, a closed stdout
//! ends quietly, outputs get 0666 less the umask, the bundled scenes run from any folder,
//! plain progress lines off a terminal, exit codes of output paths, the snapping notice, and
//! completions, `--version`, `--help`.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::io::{BufRead, Read};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_confmap");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

struct Run {
    code: i32,
    out: String,
    err: String,
}

fn confmap_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Run {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .envs(env.iter().copied())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    Run {
        code: o.status.code().unwrap_or(-1),
        out: String::from_utf8_lossy(&o.stdout).into(),
        err: String::from_utf8_lossy(&o.stderr).into(),
    }
}

fn confmap(dir: &Path, args: &[&str]) -> Run {
    confmap_env(dir, args, &[])
}

fn scene_5deg() -> String {
    format!("{ROOT}/meshes/double_turret/scene_5deg.toml")
}

/// The 5° double turret, built once for this file's tests (1.2 M configurations, about a second).
fn file_5deg() -> &'static Path {
    static F: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &F.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("5deg.cspace");
        let r = confmap(
            d.path(),
            &[
                "build",
                &scene_5deg(),
                "--backend",
                "cpu",
                "-o",
                f.to_str().unwrap(),
            ],
        );
        assert_eq!(r.code, 0, "{}", r.err);
        (d, f)
    })
    .1
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

// ---- item 1: a command's result goes to stdout, notes to stderr ----

#[test]
fn reports_of_inspect_scene_verify_drive_go_to_stdout() {
    let d = tempfile::tempdir().unwrap();
    let f = s(file_5deg());
    let r = confmap(d.path(), &["inspect", f]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.out.contains("configurations") && r.out.contains("axis"),
        "{}",
        r.out
    );
    assert!(
        !r.err.contains("configurations"),
        "report on stderr: {}",
        r.err
    );

    let r = confmap(d.path(), &["scene", &scene_5deg()]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.out.contains("G1") && r.out.contains("checked pairs"),
        "{}",
        r.out
    );
    assert!(r.err.is_empty(), "{}", r.err);

    let r = confmap(d.path(), &["verify", &scene_5deg(), f, "--samples", "50"]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.out.contains("50 configurations against the surfaces"),
        "{}",
        r.out
    );
    assert!(!r.err.contains("against the surfaces"), "{}", r.err);

    let sc = format!("{ROOT}/scenarios/narrow_left.toml");
    let r = confmap(d.path(), &["drive", &sc]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(r.out.contains("collided = false"), "{}", r.out);
    assert!(!r.err.contains("collided"), "{}", r.err);

    // --json: exactly one object on stdout, the build's report line on stderr.
    let o = d.path().join("x.cspace");
    let r = confmap(
        d.path(),
        &[
            "build",
            &scene_5deg(),
            "--backend",
            "cpu",
            "-o",
            s(&o),
            "--json",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.err);
    let v: serde_json::Value = serde_json::from_str(&r.out).expect("one JSON object");
    assert_eq!(v["configs"], 1_166_400);
    assert!(r.err.contains("colliding"), "{}", r.err);
}

// ---- item 2: a closed stdout ends the command quietly ----

/// Run with stdout on a pipe whose read end is already closed, so the first write fails EPIPE.
fn with_closed_stdout(dir: &Path, args: &[&str]) -> (i32, String) {
    use std::os::fd::FromRawFd;
    let mut fds = [0i32; 2];
    assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
    unsafe { libc::close(fds[0]) };
    let w = unsafe { std::fs::File::from_raw_fd(fds[1]) };
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::from(w))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

#[test]
fn closed_stdout_ends_quietly() {
    let d = tempfile::tempdir().unwrap();
    let f = s(file_5deg());
    for args in [
        vec!["inspect", f, "--json"],
        vec!["inspect", f],
        vec!["scene", &scene_5deg(), "--json"],
        vec!["query", f, "--at", "0,10,180,10"],
        vec!["completions", "bash"],
        vec!["scenes"],
    ] {
        let (code, err) = with_closed_stdout(d.path(), &args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: {err}"
        );
    }
    // As a person types it: `| head -2` under pipefail.
    let o = Command::new("bash")
        .args([
            "-c",
            &format!("set -o pipefail; '{BIN}' inspect '{f}' --json | head -2"),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 2);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

// ---- item 3: outputs get 0666 less the umask, temporary files stay private ----

fn mode(p: &Path) -> u32 {
    std::fs::metadata(p).unwrap().permissions().mode() & 0o777
}

#[test]
fn outputs_get_the_mode_of_a_plain_create() {
    let d = tempfile::tempdir().unwrap();
    for (umask, want) in [("022", 0o644), ("077", 0o600), ("002", 0o664)] {
        let o = d.path().join(format!("u{umask}.cspace"));
        let st = Command::new("bash")
            .args([
                "-c",
                &format!(
                    "umask {umask} && exec '{BIN}' build '{}' --backend cpu -o '{}'",
                    scene_5deg(),
                    s(&o)
                ),
            ])
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        assert_eq!(mode(&o), want, "umask {umask}");
    }
    // Another writer through the same door: plan -o under umask 022.
    let csv = d.path().join("p.csv");
    let st = Command::new("bash")
        .args([
            "-c",
            &format!(
                "umask 022 && exec '{BIN}' plan '{}' --start 40,-10,320,50 --target 300,55,50,-5 -o '{}'",
                s(file_5deg()),
                s(&csv)
            ),
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert_eq!(mode(&csv), 0o644);
}

#[test]
fn temporary_file_is_private_until_renamed() {
    let d = tempfile::tempdir().unwrap();
    let o = d.path().join("slow.cspace");
    let mut child = Command::new("bash")
        .args([
            "-c",
            &format!(
                "umask 022 && exec '{BIN}' build '{}' --backend cpu -o '{}'",
                scene_5deg(),
                s(&o)
            ),
        ])
        .env("CONFMAP_TEST_SLOW_WRITE_MS", "4000")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let tmp = loop {
        let found = std::fs::read_dir(d.path())
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .find(|p| p.file_name().unwrap().to_string_lossy().ends_with(".tmp"));
        if let Some(p) = found {
            break p;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no temporary file appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(
        mode(&tmp),
        0o600,
        "{tmp:?} readable by others while written"
    );
    assert!(child.wait().unwrap().success());
    assert_eq!(mode(&o), 0o644);
    assert!(!tmp.exists());
}

// ---- item 4: the bundled scenes run from any folder ----

#[test]
fn binary_copied_to_an_empty_folder_runs_its_main_job_and_lists_scenes() {
    let d = tempfile::tempdir().unwrap();
    let bin = d.path().join("confmap");
    std::fs::copy(BIN, &bin).unwrap();
    let run = |args: &[&str]| {
        // A test beside this one that forks while the copy's write handle is open hands it to
        // its child until that child execs: the kernel then says "text file busy" for a moment.
        let o = (0..100)
            .find_map(
                |_| match Command::new(&bin).args(args).current_dir(d.path()).output() {
                    Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy => {
                        std::thread::sleep(std::time::Duration::from_millis(20));
                        None
                    }
                    r => Some(r.unwrap()),
                },
            )
            .expect("the copied binary runs within 2 s");
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    // The main job: no arguments builds the default scene into out/.
    let (code, _, err) = run(&[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("bundled"), "{err}");
    let w1 = d.path().join("out/double-turret.cspace");
    assert!(w1.is_file(), "{err}");
    let (code, out, err) = run(&["inspect", "out/double-turret.cspace", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["configs"], 41_990_400);

    let (code, out, err) = run(&["scenes"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("meshes/double_turret/scene.toml") && out.contains("(default)"),
        "{out}"
    );
    assert!(out.contains("meshes/dual_arm_cell/scene.toml"), "{out}");

    // --extract writes the same bytes as the checkout's meshes/.
    let (code, _, err) = run(&["scenes", "--extract", "x"]);
    assert_eq!(code, 0, "{err}");
    let mut n = 0;
    for (rel, root) in walk(Path::new(ROOT), "meshes") {
        assert_eq!(
            std::fs::read(d.path().join("x").join(&rel)).unwrap(),
            std::fs::read(root).unwrap(),
            "{rel}"
        );
        n += 1;
    }
    assert!(n > 10);

    // A bundled scene builds the same bits as the checkout's file (same scene_sha256 too).
    let (code, _, err) = run(&[
        "build",
        "meshes/double_turret/scene_5deg.toml",
        "--backend",
        "cpu",
        "-o",
        "b.cspace",
    ]);
    assert_eq!(code, 0, "{err}");
    let h = |p: &Path| {
        let v: serde_json::Value =
            serde_json::from_str(&confmap(d.path(), &["inspect", s(p), "--json"]).out).unwrap();
        (
            v["scene_sha256"].clone(),
            v["colliding"].clone(),
            v["sections"].clone(),
        )
    };
    assert_eq!(h(&d.path().join("b.cspace")), h(file_5deg()));
}

fn walk(root: &Path, rel: &str) -> Vec<(String, PathBuf)> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(root.join(rel)).unwrap().flatten() {
        let r = format!("{rel}/{}", e.file_name().to_string_lossy());
        if e.file_type().unwrap().is_dir() {
            v.extend(walk(root, &r));
        } else {
            v.push((r, e.path()));
        }
    }
    v
}

// ---- item 5: plain progress lines when stderr is not a terminal ----

#[test]
fn progress_lines_in_logs_within_15_s() {
    let d = tempfile::tempdir().unwrap();
    // The reference backend on 1.2 M configurations: minutes of work.
    let mut child = Command::new(BIN)
        .args([
            "build",
            &scene_5deg(),
            "--backend",
            "reference",
            "-o",
            "r.cspace",
        ])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let err = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in std::io::BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    let mut seen = Vec::new();
    let line = loop {
        let left = Duration::from_secs(15).saturating_sub(t0.elapsed());
        match rx.recv_timeout(left) {
            Ok(l) if l.starts_with("progress: ") => break Some(l),
            Ok(l) => seen.push(l),
            Err(_) => break None,
        }
    };
    let _ = child.kill();
    let _ = child.wait();
    let line = line.unwrap_or_else(|| panic!("no progress line within 15 s; stderr: {seen:?}"));
    // `progress: reference 1234/1166400 (0.1 %), 310/s, eta 1h 02m`
    assert!(
        line.contains("reference ") && line.contains("/1166400 (") && line.contains("/s, eta "),
        "{line}"
    );
    assert!(!d.path().join("r.cspace").exists());
}

/// A bench's inner builds run with progress off: no progress lines in the log even when they
/// are due every 0.1 s (every library bar passes through `progress::bar_if`; hiding a bar
/// after making it left its plain lines on, 51 of them in this run before).
#[test]
fn inner_builds_print_no_progress_lines() {
    let d = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["bench", "--suite", "build", "--runs", "1"])
        .args(["--reference-samples", "2", "--growth", "4"])
        .env("CONFMAP_PROGRESS_INTERVAL_S", "0.1")
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert!(
        lines.is_empty(),
        "{} progress lines: {lines:?}",
        lines.len()
    );
}

// ---- item 6: output paths and their exit codes ----

#[test]
fn output_paths_missing_folder_is_2_a_file_as_folder_is_1() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("afile"), "x").unwrap();
    let sc = format!("{ROOT}/scenarios/narrow_left.toml");
    let f = s(file_5deg());
    let sc5 = scene_5deg();
    let cases: Vec<Vec<&str>> = vec![
        vec!["build", &sc5, "--backend", "cpu", "-o", "OUT/x.cspace"],
        vec!["drive", &sc, "-o", "OUT/run.csv"],
        vec![
            "plan",
            f,
            "--start",
            "40,-10,320,50",
            "--target",
            "300,55,50,-5",
            "-o",
            "OUT/p.csv",
        ],
        vec!["view", f, "-o", "OUT/v.html"],
        vec!["export", f, "--format", "npy", "-o", "OUT/npy"],
        vec!["scenes", "--extract", "OUT/x"],
    ];
    for c in &cases {
        let missing: Vec<String> = c.iter().map(|a| a.replace("OUT/", "no/such/")).collect();
        let args: Vec<&str> = missing.iter().map(String::as_str).collect();
        let r = confmap(d.path(), &args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.err);
        assert!(
            r.err.contains("no/such") && r.err.contains("does not exist"),
            "{args:?}: {}",
            r.err
        );
        assert!(!d.path().join("no").exists(), "{args:?} made the folder");

        let file: Vec<String> = c.iter().map(|a| a.replace("OUT/", "afile/")).collect();
        let args: Vec<&str> = file.iter().map(String::as_str).collect();
        let r = confmap(d.path(), &args);
        assert_eq!(r.code, 1, "{args:?}: {}", r.err);
        assert!(
            r.err.contains("afile") && r.err.contains("not a folder"),
            "{args:?}: {}",
            r.err
        );
    }
    // Only the default out/ is made.
    let r = confmap(d.path(), &["build", &scene_5deg(), "--backend", "cpu"]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(d.path().join("out/double-turret-5deg.cspace").is_file());
}

// ---- item 7: snapping is said; plan -o prints a summary ----

#[test]
fn snapped_angles_are_said_on_stderr() {
    let d = tempfile::tempdir().unwrap();
    let f = s(file_5deg());
    let r = confmap(d.path(), &["query", f, "--at", "0,11,180,10"]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.err
            .contains("note: --at snapped to the grid: 0,10,180,10 (e1 11 → 10)"),
        "{}",
        r.err
    );
    // On-grid angles (a full turn more on a wrapping axis too): no note.
    let r = confmap(d.path(), &["query", f, "--at", "360,10,-180,10"]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(r.err.is_empty(), "{}", r.err);

    let r = confmap(
        d.path(),
        &[
            "plan",
            f,
            "--start",
            "40,-10,320,50",
            "--target",
            "302,54,50,-5",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.err.contains(
            "note: --target snapped to the grid: 300,55,50,-5 (t1 302 → 300, e1 54 → 55)"
        ),
        "{}",
        r.err
    );
    assert!(!r.err.contains("--start snapped"), "{}", r.err);
    let rows = r.out.lines().filter(|l| l.contains(',')).count();
    assert!(rows > 2, "{}", r.out);

    let r = confmap(
        d.path(),
        &[
            "plan",
            f,
            "--start",
            "40,-10,320,50",
            "--target",
            "300,55,50,-5",
            "-o",
            "p.csv",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.err);
    let csv = std::fs::read_to_string(d.path().join("p.csv")).unwrap();
    assert!(
        r.out
            .contains(&format!("wrote p.csv ({} rows)", csv.lines().count() - 1)),
        "{}",
        r.out
    );
    assert_eq!(
        r.out.lines().count(),
        2,
        "the CSV again on stdout: {}",
        r.out
    );
}

// ---- item 8: habits people expect ----

#[test]
fn completions_version_help() {
    let d = tempfile::tempdir().unwrap();
    for (sh, mark) in [
        ("bash", "complete -F"),
        ("zsh", "#compdef confmap"),
        ("fish", "complete -c confmap"),
    ] {
        let r = confmap(d.path(), &["completions", sh]);
        assert_eq!(r.code, 0, "{}", r.err);
        assert!(
            r.out.contains(mark),
            "{sh}: {}",
            &r.out[..r.out.len().min(300)]
        );
        for sub in ["build", "scenes", "verify", "completions"] {
            assert!(r.out.contains(sub), "{sh} lacks {sub}");
        }
    }
    let r = confmap(d.path(), &["completions", "tcsh"]);
    assert_eq!(r.code, 2);

    let r = confmap(d.path(), &["--version"]);
    assert_eq!(r.code, 0);
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(ROOT)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    // The binary records the commit it was built from (build.rs reruns when HEAD moves).
    let want = commit.unwrap_or_else(|| "unknown".into());
    assert!(
        r.out.contains(&format!("(commit {want};")),
        "{} vs HEAD {want}",
        r.out
    );
    assert!(
        r.out
            .starts_with(&format!("confmap {}", env!("CARGO_PKG_VERSION"))),
        "{}",
        r.out
    );
    assert!(
        r.out.contains(if cfg!(feature = "gpu") {
            "features: gpu"
        } else {
            "features: none"
        }),
        "{}",
        r.out
    );

    let r = confmap(d.path(), &["--help"]);
    assert_eq!(r.code, 0);
    assert!(
        r.out
            .contains("With no command, confmap runs `confmap build`")
            && r.out.contains("Examples:"),
        "{}",
        r.out
    );

    let r = confmap(d.path(), &["view", "--help"]);
    assert_eq!(r.out.matches("view.html").count(), 1, "{}", r.out);

    let r = confmap(d.path(), &["stats", s(file_5deg()), "--runs", "0"]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(r.err.contains("--runs"), "{}", r.err);
}

// ---- the stdout door: nothing prints a result past it ----

#[test]
fn only_the_stdout_door_prints_to_stdout() {
    let mut bad = Vec::new();
    for (rel, p) in walk(Path::new(ROOT), "src") {
        if !rel.ends_with(".rs") {
            continue;
        }
        let mut text = String::new();
        std::fs::File::open(&p)
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        for (i, l) in text.lines().enumerate() {
            let t = l.trim_start();
            if t.starts_with("//") {
                continue;
            }
            if t.contains("println!(") && !t.contains("eprintln!(")
                || t.contains("print!(") && !t.contains("eprint!(") && !t.contains("println!(")
                || t.contains("std::io::stdout()") && rel != "src/cli/stdout.rs"
            {
                bad.push(format!("{rel}:{}: {t}", i + 1));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "print through crate::cli::outln! (src/cli/stdout.rs):\n{}",
        bad.join("\n")
    );
}
