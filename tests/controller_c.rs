//! The C library of the End Damping controller (`controller/capi`) is the simulator of
//! `confmap drive`, bit for bit (issue 24):
//! - the committed header is what cbindgen writes now;
//! - the library builds `no_std` (`--profile controller`) and links with C code compiled by
//!   `cc -std=c99 -Wall -Wextra -Werror -pedantic`;
//! - `controller/capi/tests/drive.c` runs the closed loop through the library: on the bundled
//!   contract §5 scenarios its rows equal `confmap drive -o`'s CSV to the last bit, and on the
//!   seeded random scenarios of the damping tests (`CONFMAP_DAMP_CASES`, default 10 000; the
//!   ignored soak 10⁶) the hash of every row's bits equals the simulator's, with no collision;
//! - bad input gives status codes (`controller/capi/tests/status.c`), and the README's example
//!   (`controller/capi/examples/minimal.c`) runs.
//!
//! Needs `cc` (CI has gcc). The library is built by a nested `cargo build` into this test
//! target's temp folder.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc;

use confmap::damp::sim::{self, RunOptions};
use confmap::damp::{random, Scenario};

#[path = "common/cdrive.rs"]
mod cdrive;
use cdrive::{
    assert_rows_equal, capi, compile, digest, drive_csv, encode, parse_end, root, run_drive_c,
    values,
};

#[test]
fn header_is_what_cbindgen_writes() {
    let cfg = cbindgen::Config::from_file(capi().join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(cfg)
        .with_src(capi().join("src/lib.rs"))
        .generate()
        .expect("cbindgen parses controller/capi/src/lib.rs");
    let mut now = Vec::new();
    bindings.write(&mut now);
    let path = capi().join("include/confmap_controller.h");
    if std::env::var_os("CONFMAP_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == now,
        "{} is not what cbindgen writes from controller/capi/src/lib.rs; rerun this test with \
         CONFMAP_BLESS=1 and commit the header",
        path.display()
    );
}

#[test]
fn bad_input_gives_status_codes() {
    let exe = compile(&[capi().join("tests/status.c")], "status");
    let out = Command::new(&exe).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("0 failures"), "{text}");
}

#[test]
fn readme_example_stops_short_of_the_wall() {
    let exe = compile(&[capi().join("examples/minimal.c")], "minimal");
    let out = Command::new(&exe).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.starts_with("status 0, entered the wall 0"), "{text}");
}

fn scenarios_dir() -> PathBuf {
    root().join("scenarios")
}

#[test]
fn bundled_scenarios_equal_drive_csv_bit_for_bit() {
    let exe = compile(&[capi().join("tests/drive.c")], "drive");
    let tmp = tempfile::tempdir().unwrap();
    let mut names: Vec<PathBuf> = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        // master–slave needs a 4-D .cspace: tests/export_controller.rs drives it from the
        // exported section
        .filter(|p| !p.ends_with("master_slave.toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 20, "{names:?}");
    for path in &names {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let drive = drive_csv(path, &tmp.path().join(format!("{name}.csv")));
        let sc = Scenario::load(path).unwrap();
        let cmds: Vec<[f64; 2]> = drive.iter().map(|r| [r[1], r[2]]).collect();
        // the long noisy run is compared by digest (10⁶ rows), the others row by row
        let full = drive.len() <= 200_000;
        let mut input = Vec::new();
        encode(&sc, true, full, &cmds, &mut input);
        let text = run_drive_c(&exe, input);
        if full {
            assert_rows_equal(&name, &text, &drive);
            std::fs::write(tmp.path().join(format!("{name}.c.csv")), &text).unwrap();
        } else {
            let (status, h, collided, steps) = parse_end(text.trim_end());
            assert_eq!((status, steps, collided), (0, drive.len(), false), "{name}");
            assert_eq!(h, digest(drive.iter()), "{name}: digest of all rows");
        }
    }
    eprintln!(
        "{} bundled scenarios: C rows = drive CSV bit for bit",
        names.len()
    );
}

fn cases() -> u64 {
    std::env::var("CONFMAP_DAMP_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

/// The random scenarios of tests/damp_random.rs through the simulator and through drive.c,
/// streamed: a thread simulates and writes, this one reads and compares.
fn random_through_c(n: u64) {
    let exe = compile(&[capi().join("tests/drive.c")], "drive");
    let mut child = Command::new(&exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = std::io::BufWriter::new(child.stdin.take().unwrap());
    let (tx, rx) = mpsc::sync_channel::<(u64, bool, u64, usize)>(64);
    let writer = std::thread::spawn(move || -> std::io::Result<()> {
        let mut buf = Vec::new();
        for case in 0..n {
            let sc = random::scenario(0xDA3F, case);
            // Algorithm 4.1 as written too, on every tenth case
            for guard in [true, false] {
                if !guard && case % 10 != 0 {
                    continue;
                }
                let mut rows: Vec<[f64; 9]> = Vec::with_capacity(sim::step_count(&sc));
                let s = sim::run(&sc, RunOptions { guard }, |r| rows.push(values(r)))
                    .expect("random scenario runs");
                let cmds: Vec<[f64; 2]> = rows.iter().map(|r| [r[1], r[2]]).collect();
                buf.clear();
                encode(&sc, guard, false, &cmds, &mut buf);
                stdin.write_all(&buf)?;
                stdin.flush()?;
                if tx
                    .send((case, guard, digest(rows.iter()), rows.len()))
                    .is_err()
                {
                    return Ok(());
                }
                assert!(
                    !guard || !s.collided,
                    "case {case} collided in the simulator"
                );
            }
        }
        stdin.write_all(&0i64.to_ne_bytes())?;
        stdin.flush()
    });
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut compared = 0usize;
    for (case, guard, h, steps) in rx {
        let line = lines.next().expect("drive.c ended early").unwrap();
        let (status, hc, collided, steps_c) = parse_end(&line);
        assert_eq!(status, 0, "case {case} guard {guard}: C status");
        assert_eq!(steps_c, steps, "case {case} guard {guard}: steps");
        assert_eq!(
            hc, h,
            "case {case} guard {guard}: C rows differ from the simulator's"
        );
        assert!(!guard || !collided, "case {case}: the C run collided");
        compared += 1;
    }
    writer.join().unwrap().unwrap();
    assert!(child.wait().unwrap().success());
    eprintln!("{n} random scenarios ({compared} runs): C = simulator bit for bit, no collision");
}

#[test]
fn random_scenarios_equal_the_simulator_bit_for_bit() {
    random_through_c(cases());
}

/// ≥ 10⁶ scenarios: `cargo test --release --test controller_c soak -- --ignored`.
#[test]
#[ignore]
fn soak_one_million_through_c() {
    random_through_c(cases().max(1_000_000));
}
