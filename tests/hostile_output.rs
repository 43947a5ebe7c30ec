//! Hostile outputs and hostile `.cspace` files against the real binary (issue 15, output side):
//! one test per class, each asserting the exit code, the message, that nothing was written and
//! that no file outside the command's folder changed (a snapshot of the whole temp dir, which
//! holds a "victim" file standing for everything outside).
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

#[path = "common/arm.rs"]
mod arm;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use confmap::cspace::{Axis, Bitmap, CSpaceFile};

fn confmap_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn confmap(dir: &Path, args: &[&str]) -> (i32, String, String) {
    confmap_env(dir, args, &[])
}

const PLATE_STL: &str = "solid b
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 20 0 0
vertex 0 20 0
endloop
endfacet
endsolid b
";

/// A temp dir with `w/` (where commands run: scene, mesh) and `outside/victim` (must never
/// change).
struct Sandbox {
    root: tempfile::TempDir,
}

impl Sandbox {
    fn new() -> Self {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(root.path().join("w")).unwrap();
        std::fs::create_dir_all(root.path().join("outside")).unwrap();
        std::fs::write(root.path().join("outside/victim"), "precious\n").unwrap();
        let s = Sandbox { root };
        std::fs::write(s.w().join("plate.stl"), PLATE_STL).unwrap();
        s.scene("arm", "");
        s
    }
    fn w(&self) -> PathBuf {
        self.root.path().join("w")
    }
    fn victim(&self) -> PathBuf {
        self.root.path().join("outside/victim")
    }
    /// `w/scene.toml`: a two-joint arm named `name`; `extra` is appended.
    fn scene(&self, name: &str, extra: &str) -> PathBuf {
        let text = format!("{}{extra}", arm::arm_scene_named(name));
        let p = self.w().join("scene.toml");
        std::fs::write(&p, text).unwrap();
        p
    }
    /// Every entry under the root: kind and content (regular files) or target (symlinks).
    fn snapshot(&self) -> BTreeMap<PathBuf, String> {
        fn walk(d: &Path, m: &mut BTreeMap<PathBuf, String>) {
            use std::os::unix::fs::FileTypeExt;
            for e in std::fs::read_dir(d).unwrap() {
                let p = e.unwrap().path();
                let t = std::fs::symlink_metadata(&p).unwrap().file_type();
                let v = if t.is_symlink() {
                    format!("link {:?}", std::fs::read_link(&p).unwrap())
                } else if t.is_dir() {
                    walk(&p, m);
                    "dir".into()
                } else if t.is_fifo() {
                    "fifo".into()
                } else {
                    format!("file {:x}", crc32fast::hash(&std::fs::read(&p).unwrap()))
                };
                m.insert(p, v);
            }
        }
        let mut m = BTreeMap::new();
        walk(self.root.path(), &mut m);
        m
    }
    /// A small `.cspace` in `w/` with the given axes (all free but cell 1).
    fn cspace(&self, file: &str, axes: Vec<Axis>, scene: &str) -> PathBuf {
        let n: usize = axes.iter().map(|a| a.count).product();
        let mut bm = Bitmap::new(n);
        bm.set(1, true);
        let p = self.w().join(file);
        CSpaceFile::new(scene, "00", 5.0, Some(5.0), 100.0, axes, bm, None)
            .write(&p)
            .unwrap();
        p
    }
}

fn axis(name: &str, min: f64, step: f64, count: usize, wrap: bool) -> Axis {
    Axis {
        name: name.into(),
        min,
        step,
        count,
        wrap,
    }
}

fn small_axes() -> Vec<Axis> {
    vec![
        axis("t", 0.0, 30.0, 12, true),
        axis("e", -10.0, 10.0, 4, false),
    ]
}

/// Run `args` in `w/`, expect exit 2 with `want` in stderr and no change under the root.
fn refused(s: &Sandbox, args: &[&str], want: &str) -> String {
    let before = s.snapshot();
    let (code, out, err) = confmap(&s.w(), args);
    assert_eq!(code, 2, "{args:?}: exit {code}\nstdout {out}\nstderr {err}");
    assert!(err.contains(want), "{args:?}: want `{want}` in\n{err}");
    assert_eq!(s.snapshot(), before, "{args:?} changed files");
    assert_eq!(std::fs::read_to_string(s.victim()).unwrap(), "precious\n");
    err
}

#[test]
fn planted_symlink_outputs_are_refused_before_any_work() {
    let s = Sandbox::new();
    let link = s.w().join("arm.cspace");
    std::os::unix::fs::symlink(s.victim(), &link).unwrap();
    let err = refused(
        &s,
        &["build", "scene.toml", "-o", "arm.cspace"],
        "symbolic link",
    );
    assert!(err.contains("arm.cspace"), "{err}");
    assert!(
        !err.contains("build: scene"),
        "checked before the build: {err}"
    );
    // The default output path too (out/arm.cspace planted).
    std::fs::create_dir_all(s.w().join("out")).unwrap();
    std::os::unix::fs::symlink(s.victim(), s.w().join("out/arm.cspace")).unwrap();
    refused(&s, &["build", "scene.toml"], "symbolic link");
    // plan -o and export -o.
    s.cspace("f.cspace", small_axes(), "arm");
    std::os::unix::fs::symlink(s.victim(), s.w().join("path.csv")).unwrap();
    refused(
        &s,
        &[
            "plan", "f.cspace", "--start", "0,0", "--target", "90,10", "-o", "path.csv",
        ],
        "symbolic link",
    );
    std::os::unix::fs::symlink(s.victim(), s.w().join("pic.png")).unwrap();
    refused(
        &s,
        &["export", "f.cspace", "--format", "png", "-o", "pic.png"],
        "symbolic link",
    );
    std::fs::create_dir_all(s.w().join("c")).unwrap();
    std::os::unix::fs::symlink(s.victim(), s.w().join("c/confmap.h")).unwrap();
    refused(
        &s,
        &["export", "f.cspace", "--format", "c", "-o", "c"],
        "symbolic link",
    );
}

#[test]
fn device_fifo_and_folder_outputs_are_refused() {
    let s = Sandbox::new();
    // A FIFO stands for a device (never touch a real one): refused, not opened (no blocking).
    let fifo = s.w().join("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    refused(&s, &["build", "scene.toml", "-o", "pipe"], "a FIFO");
    s.cspace("f.cspace", small_axes(), "arm");
    refused(
        &s,
        &[
            "plan", "f.cspace", "--start", "0,0", "--target", "90,10", "-o", "pipe",
        ],
        "a FIFO",
    );
    refused(
        &s,
        &["export", "f.cspace", "--format", "png", "-o", "pipe"],
        "a FIFO",
    );
    std::fs::create_dir_all(s.w().join("d")).unwrap();
    refused(
        &s,
        &[
            "plan", "f.cspace", "--start", "0,0", "--target", "90,10", "-o", "d",
        ],
        "a folder",
    );
    // An output whose folder is a file: an I/O failure (exit 1, issue 22), and the message
    // names the final path, not a temp file.
    std::fs::write(s.w().join("afile"), "x").unwrap();
    let before = s.snapshot();
    let (code, _, err) = confmap(&s.w(), &["build", "scene.toml", "-o", "afile/x.cspace"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("afile/x.cspace") && !err.contains(".tmp"),
        "{err}"
    );
    assert_eq!(s.snapshot(), before);
}

#[test]
fn output_equal_to_an_input_is_refused() {
    let s = Sandbox::new();
    refused(
        &s,
        &["build", "scene.toml", "-o", "scene.toml"],
        "same file as the input",
    );
    refused(
        &s,
        &["build", "scene.toml", "-o", "./plate.stl"],
        "same file as the input",
    );
    // Another spelling and a hard link of the input are the same file.
    std::fs::hard_link(s.w().join("scene.toml"), s.w().join("hard.toml")).unwrap();
    refused(
        &s,
        &["build", "scene.toml", "-o", "hard.toml"],
        "same file as the input",
    );
    s.cspace("f.cspace", small_axes(), "arm");
    refused(
        &s,
        &[
            "plan",
            "f.cspace",
            "--start",
            "0,0",
            "--target",
            "90,10",
            "-o",
            "../w/f.cspace",
        ],
        "same file as the input",
    );
    refused(
        &s,
        &["export", "f.cspace", "--format", "png", "-o", "f.cspace"],
        "same file as the input",
    );
}

#[test]
fn names_never_lead_outside_out() {
    let s = Sandbox::new();
    for name in ["../../outside/evil", "../x", "a/../../b"] {
        s.scene(name, "");
        let before = s.snapshot();
        let (code, _, err) = confmap(&s.w(), &["build", "scene.toml", "--backend", "cpu"]);
        // The scene loader may refuse the name (contract §1); if it does not, the default
        // output must still land in out/.
        let after = s.snapshot();
        for (p, _) in after.iter().filter(|(p, _)| !before.contains_key(*p)) {
            assert!(
                p.starts_with(s.w().join("out")),
                "{name:?} wrote {p:?} (exit {code}: {err})"
            );
        }
        assert!(code == 0 || code == 2, "{err}");
        assert_eq!(std::fs::read_to_string(s.victim()).unwrap(), "precious\n");
    }
}

#[test]
fn names_from_files_never_reach_the_terminal_raw() {
    let s = Sandbox::new();
    for (scene, ax) in [
        ("x\u{1b}]0;pwned\u{7}", "t"),
        ("ok", "e\n[fake] line"),
        ("ok", "t\u{9b}2J"),
    ] {
        let mut axes = small_axes();
        axes[1].name = ax.into();
        s.cspace("bad.cspace", axes, scene);
        for args in [
            vec!["inspect", "bad.cspace"],
            vec!["query", "bad.cspace", "--at", "0,0,0"],
            vec!["export", "bad.cspace", "--format", "png", "-o", "p.png"],
        ] {
            let before = s.snapshot();
            let (code, out, err) = confmap(&s.w(), &args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(err.contains("control characters"), "{err}");
            for t in [&out, &err] {
                assert!(
                    !t.chars().any(|c| c.is_control() && c != '\n'),
                    "raw control character in {t:?}"
                );
                assert!(!t.contains("\n[fake]"), "forged line in {t:?}");
            }
            assert_eq!(s.snapshot(), before);
        }
    }
}

#[test]
fn huge_runs_are_refused_up_front() {
    let s = Sandbox::new();
    s.cspace("f.cspace", small_axes(), "arm");
    for runs in ["18446744073709551615", "1000000000"] {
        // Refused by the flag's own parser (the numbers door), before the file is read.
        let err = refused(&s, &["stats", "f.cspace", "--runs", runs], "--runs");
        assert!(err.contains("is not in 1..=10000000"), "{err}");
    }
    // A grid too large for stats' many queries.
    s.cspace(
        "big.cspace",
        vec![
            axis("a", 0.0, 1.0, 20000, false),
            axis("b", 0.0, 1.0, 20000, false),
        ],
        "big",
    );
    refused(
        &s,
        &["stats", "big.cspace", "--runs", "10"],
        "grid configurations for stats",
    );
}

#[test]
fn huge_grids_refuse_to_plan_and_to_draw() {
    let s = Sandbox::new();
    s.cspace(
        "big.cspace",
        vec![
            axis("a", 0.0, 1.0, 20000, false),
            axis("b", 0.0, 1.0, 20000, false),
        ],
        "big",
    );
    // Planner memory is estimated before anything is allocated (a small budget for the test).
    let before = s.snapshot();
    let (code, _, err) = confmap_env(
        &s.w(),
        &[
            "plan",
            "big.cspace",
            "--start",
            "0,0",
            "--target",
            "5,5",
            "-o",
            "p.csv",
        ],
        &[("CONFMAP_MEMORY_LIMIT", "300M")],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("needs about") && err.contains("--method full"),
        "{err}"
    );
    assert_eq!(s.snapshot(), before);
    // A short query on the same grid is fine within the budget and the work bound.
    let (code, _, err) = confmap(
        &s.w(),
        &[
            "plan",
            "big.cspace",
            "--start",
            "0,0",
            "--target",
            "5,5",
            "-o",
            "p.csv",
        ],
    );
    assert_eq!(code, 0, "{err}");
    std::fs::remove_file(s.w().join("p.csv")).unwrap();
    // Pictures: a side beyond 16384 pixels is refused, never aborts.
    refused(
        &s,
        &["export", "big.cspace", "--format", "png", "-o", "p.png"],
        "wider than 16384",
    );
    s.cspace(
        "ring.cspace",
        vec![
            axis("t", 0.0, 2.0, 180, true),
            axis("e", 0.0, 1.0, 20000, false),
        ],
        "ring",
    );
    refused(
        &s,
        &[
            "export",
            "ring.cspace",
            "--format",
            "png",
            "--circular",
            "-o",
            "p.png",
        ],
        "wider than 16384",
    );
    // Huge steps: an axis ending at inf is refused by the reader; a finite huge one draws or
    // refuses, but never panics.
    let (h, data) = {
        let mut f = CSpaceFile::new(
            "s",
            "00",
            5.0,
            None,
            100.0,
            vec![
                axis("a", 0.0, 1e308, 3, false),
                axis("b", 0.0, 1.0, 3, false),
            ],
            Bitmap::new(9),
            None,
        );
        let b = f.to_bytes();
        let n = u64::from_le_bytes(b[8..16].try_into().unwrap()) as usize;
        (
            String::from_utf8(b[16..16 + n].to_vec()).unwrap(),
            b[(16 + n).div_ceil(64) * 64..].to_vec(),
        )
    };
    let mut b = b"CSPACE01".to_vec();
    b.extend_from_slice(&(h.len() as u64).to_le_bytes());
    b.extend_from_slice(h.as_bytes());
    b.resize((16 + h.len()).div_ceil(64) * 64, 0);
    b.extend_from_slice(&data);
    std::fs::write(s.w().join("inf.cspace"), &b).unwrap();
    refused(
        &s,
        &["export", "inf.cspace", "--format", "png", "-o", "p.png"],
        "not a finite angle",
    );
    s.cspace(
        "steep.cspace",
        vec![
            axis("a", 0.0, 1e300, 3, false),
            axis("b", -1e300, 1e299, 3, false),
        ],
        "steep",
    );
    for args in [
        vec!["export", "steep.cspace", "--format", "png", "-o", "p.png"],
        vec!["stats", "steep.cspace", "--runs", "5"],
        vec!["inspect", "steep.cspace"],
    ] {
        let (code, _, err) = confmap_env(&s.w(), &args, &[("RUST_BACKTRACE", "1")]);
        assert!(code == 0 || code == 2, "{args:?}: exit {code}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn generated_c_compiles_for_hostile_names_and_reserved_prefixes_are_refused() {
    let s = Sandbox::new();
    let mut axes = small_axes();
    axes[0].name = "t/*x*/ ??/".into();
    axes[1].name = "e//*\\".into();
    s.cspace("n.cspace", axes, "scene /* a */ b*/ ??= c\\");
    let (code, _, err) = confmap(
        &s.w(),
        &[
            "export", "n.cspace", "--format", "c", "-o", "c", "--prefix", "cm",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let main = "#include \"cm.h\"\nint main(void) { float a[cm_AXES] = {0}; return cm_collides(a) < 0; }\n";
    std::fs::write(s.w().join("c/main.c"), main).unwrap();
    let o = Command::new("cc")
        .current_dir(s.w().join("c"))
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "main.c",
            "cm.c",
            "-lm",
            "-o",
            "probe",
        ])
        .output()
        .expect("the C compiler `cc` must be installed for this test");
    assert!(
        o.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for p in [
        "_",
        "_x",
        "_Cm",
        "a__b",
        "cm_",
        "int",
        "static",
        "abcdefghijklmnopqrstu",
    ] {
        let err = refused(
            &s,
            &[
                "export", "n.cspace", "--format", "c", "-o", "c2", "--prefix", p,
            ],
            "--prefix",
        );
        assert!(
            err.contains("reserved") || err.contains("keyword") || err.contains("longer"),
            "{err}"
        );
    }
}

#[test]
fn signals_remove_the_temporary_file() {
    let s = Sandbox::new();
    for (sig, signo, code) in [("TERM", libc::SIGTERM, 143), ("INT", libc::SIGINT, 130)] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_confmap"))
            .args([
                "build",
                "scene.toml",
                "--backend",
                "cpu",
                "-o",
                "arm.cspace",
            ])
            .env(confmap::error::SLOW_WRITE_ENV, "20000")
            .current_dir(s.w())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Wait for the temporary file, then signal while it exists.
        let t0 = std::time::Instant::now();
        let tmp = loop {
            let found = std::fs::read_dir(s.w())
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
                .find(|n| n.starts_with(".arm.cspace.") && n.ends_with(".tmp"));
            if let Some(n) = found {
                break n;
            }
            assert!(t0.elapsed().as_secs() < 120, "no temporary file appeared");
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        // The name is unpredictable: more than the old `.NAME.tmp-PID`.
        assert!(!tmp.contains(&format!("tmp-{}", child.id())), "{tmp}");
        // SAFETY: kill(2) on our own child's pid; no memory is involved.
        let k = unsafe { libc::kill(child.id() as libc::pid_t, signo) };
        assert_eq!(k, 0, "kill -{sig}");
        let st = child.wait().unwrap();
        assert_eq!(st.code(), Some(code), "SIG{sig}");
        let left: Vec<_> = std::fs::read_dir(s.w())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().contains("arm.cspace"))
            .collect();
        assert!(left.is_empty(), "SIG{sig} left {left:?}");
    }
}

#[test]
fn failed_writes_leave_nothing_and_name_the_final_path() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x.csv");
    std::fs::write(&out, "old\n").unwrap();
    let e = confmap::error::write_atomic_with(&out, |_| Err(std::io::Error::other("disk full")))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x.csv: cannot write: disk full") && !e.contains(".x.csv."),
        "{e}"
    );
    // The old file is untouched and no temporary file is left.
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old\n");
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    // A successful write replaces the file (a regular file is not refused).
    confmap::error::write_atomic(&out, b"new\n").unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "new\n");
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    // The write-time check refuses a symlink planted after the command's own check.
    let link = d.path().join("l.csv");
    std::os::unix::fs::symlink(&out, &link).unwrap();
    let e = confmap::error::write_atomic(&link, b"evil")
        .unwrap_err()
        .to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "new\n");
}

#[test]
fn drive_outputs_are_checked_before_the_simulation_and_speeds_are_bounded() {
    let s = Sandbox::new();
    let scen = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/adjoining.toml"),
    )
    .unwrap();
    std::fs::write(s.w().join("run.toml"), scen).unwrap();
    refused(
        &s,
        &["drive", "run.toml", "-o", "run.toml"],
        "same file as the input",
    );
    refused(
        &s,
        &["drive", "run.toml", "-o", "a.csv", "--plot", "a.csv"],
        "",
    );
    s.cspace("f.cspace", small_axes(), "arm");
    refused(
        &s,
        &[
            "plan", "f.cspace", "--start", "0,0", "--target", "90,10", "--speed", "1e-320",
        ],
        "--speed",
    );
}
