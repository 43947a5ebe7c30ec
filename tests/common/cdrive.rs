//! Helpers for the tests of the controller's C library (tests/controller_c.rs,
//! tests/export_controller.rs): build the static library (no_std profile), compile C against
//! it with the strict flags, and talk to `controller/capi/tests/drive.c`.
#![allow(clippy::disallowed_methods)]
// tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

use confmap::damp::scenario::Command as ScCommand;
use confmap::damp::sim::{self, Row};
use confmap::damp::{Hang, Scenario};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn capi() -> PathBuf {
    root().join("controller/capi")
}

pub fn work() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("controller-c")
}

/// `libconfmap_controller.a`, built once per test run with the `controller` profile (no_std).
pub fn library() -> PathBuf {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let target = work().join("target");
        let out = Command::new(cargo)
            .args([
                "build",
                "--profile",
                "controller",
                "-p",
                "confmap-controller-c",
            ])
            .arg("--target-dir")
            .arg(&target)
            .current_dir(root())
            .output()
            .expect("run cargo");
        assert!(
            out.status.success(),
            "cargo build -p confmap-controller-c failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        target.join("controller/libconfmap_controller.a")
    })
    .clone()
}

/// Compile C sources with the strict flags against the library; one build at a time.
pub fn compile(sources: &[PathBuf], name: &str) -> PathBuf {
    static LOCK: Mutex<()> = Mutex::new(());
    let lib = library();
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // Another test may be running the executable of the same name right now: write a new
    // file and rename it into place, so a spawn never meets a half-written (not yet
    // executable) file — that race was a flaky "Permission denied".
    let exe = work().join(name);
    let tmp = work().join(format!("{name}.{}.tmp", std::process::id()));
    let out = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
        ])
        .arg("-I")
        .arg(capi().join("include"))
        .args(sources)
        .arg(&lib)
        .args(["-lm", "-o"])
        .arg(&tmp)
        .output()
        .expect("run cc (a C compiler is required)");
    assert!(
        out.status.success(),
        "cc {sources:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::rename(&tmp, &exe).expect("rename the executable into place");
    exe
}

/// One scenario for drive.c (its input format is documented there).
pub fn encode(sc: &Scenario, guard: bool, full: bool, cmds: &[[f64; 2]], buf: &mut Vec<u8>) {
    let f = |buf: &mut Vec<u8>, v: f64| buf.extend_from_slice(&v.to_ne_bytes());
    let i = |buf: &mut Vec<u8>, v: i64| buf.extend_from_slice(&v.to_ne_bytes());
    let position = matches!(sc.command, ScCommand::Position { .. });
    i(buf, if position { 2 } else { 1 });
    i(buf, full as i64);
    for l in &sc.limits {
        for v in [l.velocity, l.acceleration, l.jerk] {
            f(buf, v);
        }
    }
    for v in sc.barrier.iter().chain(&sc.elevation_range) {
        f(buf, *v);
    }
    for v in [
        sc.plant_lag,
        sc.dt,
        guard as i64 as f64,
        sc.start[0],
        sc.start[1],
    ] {
        f(buf, v);
    }
    i(buf, sim::step_count(sc) as i64);
    i(buf, sc.obstacles.len() as i64);
    for o in &sc.obstacles {
        let hang = if o.hang == Hang::Lower { 0.0 } else { 1.0 };
        for v in [
            o.rect.t[0],
            o.rect.t[1],
            o.rect.e[0],
            o.rect.e[1],
            hang,
            o.active_from,
        ] {
            f(buf, v);
        }
    }
    match &sc.command {
        ScCommand::Position { targets } => {
            i(buf, targets.len() as i64);
            for v in targets.iter().flatten() {
                f(buf, *v);
            }
        }
        ScCommand::Steps { .. } => {
            assert_eq!(cmds.len(), sim::step_count(sc));
            for v in cmds.iter().flatten() {
                f(buf, *v);
            }
        }
    }
}

pub fn values(r: &Row) -> [f64; 9] {
    [
        r.t, r.cmd[0], r.cmd[1], r.vel[0], r.vel[1], r.acc[0], r.acc[1], r.pos[0], r.pos[1],
    ]
}

/// The digest drive.c prints: FNV-1a style over the bits of every row value.
pub fn digest<'a>(rows: impl Iterator<Item = &'a [f64; 9]>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for r in rows {
        for v in r {
            h = (h ^ v.to_bits()).wrapping_mul(0x100_0000_01b3);
        }
    }
    h
}

/// drive.c's "end" line: status, digest, collided, steps.
pub fn parse_end(line: &str) -> (i32, u64, bool, usize) {
    let w: Vec<&str> = line.split_whitespace().collect();
    assert!(w.len() == 5 && w[0] == "end", "drive.c printed {line:?}");
    (
        w[1].parse().unwrap(),
        u64::from_str_radix(w[2], 16).unwrap(),
        w[3] == "1",
        w[4].parse().unwrap(),
    )
}

pub fn parse_row(line: &str) -> [f64; 9] {
    let v: Vec<f64> = line
        .split(',')
        .map(|x| x.trim().parse().unwrap_or_else(|_| panic!("row {line:?}")))
        .collect();
    v.try_into().unwrap_or_else(|_| panic!("row {line:?}"))
}

/// Run drive.c on `input` (scenarios, the end marker appended here); its stdout.
pub fn run_drive_c(exe: &Path, mut input: Vec<u8>) -> String {
    use std::io::Write;
    use std::process::Stdio;
    input.extend_from_slice(&0i64.to_ne_bytes());
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&input));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(out.status.success(), "drive.c failed");
    String::from_utf8(out.stdout).unwrap()
}

/// `confmap drive SCENARIO -o CSV` through the binary; the CSV's rows.
pub fn drive_csv(scenario: &Path, csv: &Path) -> Vec<[f64; 9]> {
    let st = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .arg("drive")
        .arg(scenario)
        .arg("-o")
        .arg(csv)
        .output()
        .unwrap();
    assert!(st.status.success(), "drive {}: {st:?}", scenario.display());
    let text = std::fs::read_to_string(csv).unwrap();
    text.lines().skip(1).map(parse_row).collect()
}

/// drive.c's rows (full mode) equal `drive`'s, bit for bit; its end line is clean.
pub fn assert_rows_equal(name: &str, c_out: &str, drive: &[[f64; 9]]) {
    let lines: Vec<&str> = c_out.lines().collect();
    let (status, h, collided, steps) = parse_end(lines.last().unwrap());
    assert_eq!(status, 0, "{name}: C status");
    assert_eq!(steps, drive.len(), "{name}: steps");
    assert!(
        !collided,
        "{name}: the C run entered an obstacle or left the limits"
    );
    assert_eq!(lines.len() - 1, drive.len(), "{name}: rows");
    for (k, (c, d)) in lines.iter().map(|l| parse_row(l)).zip(drive).enumerate() {
        let same = c.iter().zip(d).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "{name} row {k}: C {c:?} vs drive {d:?}");
    }
    assert_eq!(h, digest(drive.iter()), "{name}: digest of all rows");
}
