//! `export --format c`: compile the generated C with the machine's `cc`, run it on random
//! configurations (in-range, half-step boundaries, range edges, wrap-arounds, out of range,
//! NaN/inf) and compare every answer with the Rust library (`export::c::lookup`, i.e. `query`).
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

mod export_common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use confmap::cspace::{Axis, CSpaceFile};
use confmap::export::c::lookup;
use export_common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MAIN_C: &str = r#"
#include <stdio.h>
#include <string.h>
#include "cm.h"
/* Reads lines of cm_AXES hex float bit patterns; prints 1/0/-1 per line. */
int main(int argc, char **argv) {
    unsigned int bits[cm_AXES];
    float a[cm_AXES];
    int k;
    if (argc > 1 && strcmp(argv[1], "info") == 0) {
        printf("%d %lu %d %lu\n", cm_AXES, (unsigned long)cm_CRC32, cm_WORD_BITS, (unsigned long)cm_CONFIGS);
        return 0;
    }
    for (;;) {
        for (k = 0; k < cm_AXES; ++k) {
            if (scanf("%x", &bits[k]) != 1) return 0;
            memcpy(&a[k], &bits[k], sizeof(float));
        }
        printf("%d\n", cm_collides(a));
    }
}
"#;

/// Angles for one axis: a mix that exercises every branch of the snapping.
fn sample_angle(rng: &mut ChaCha8Rng, a: &Axis, lattice: bool) -> f32 {
    let v: f64 = match rng.random_range(0..10) {
        // A grid value, possibly a turn away on a wrap axis.
        0 => {
            a.value(rng.random_range(0..a.count))
                + if a.wrap {
                    360.0 * rng.random_range(-3..=3) as f64
                } else {
                    0.0
                }
        }
        // Exactly half-way between grid values (the rounding boundary), and just off it.
        1 | 2 => {
            let h = a.min + (rng.random_range(-1..a.count as i64 + 1) as f64 + 0.5) * a.step;
            let h = if a.wrap {
                h + 360.0 * rng.random_range(-2..=2) as f64
            } else {
                h
            };
            if lattice {
                return ((h * 64.0).round() / 64.0) as f32;
            }
            let f = h as f32;
            return match rng.random_range(0..3) {
                0 => f,
                1 => f32::from_bits(f.to_bits().wrapping_add(1)),
                _ => f32::from_bits(f.to_bits().wrapping_sub(1)),
            };
        }
        // The range edges with the 1e-6 tolerance, and around them.
        3 => {
            let e = if rng.random_bool(0.5) { a.min } else { a.max() };
            let d =
                [0.0, 1e-6, -1e-6, 2e-6, -2e-6, 5e-7, -5e-7, 1e-3, -1e-3][rng.random_range(0..9)];
            e + d
        }
        // Far outside, and huge values.
        4 => [1e30, -1e30, 1e7, -1e7, 3.0e38, 720.0, -720.0][rng.random_range(0..7)],
        // Uniform around the range.
        _ => rng.random_range(a.min - 40.0..a.max() + 40.0 + a.step),
    };
    if lattice {
        // Round to a 1/64° lattice (exact in float and double snapping alike).
        return ((v * 64.0).round() / 64.0) as f32;
    }
    v as f32
}

fn special(rng: &mut ChaCha8Rng) -> Option<f32> {
    match rng.random_range(0..200) {
        0 => Some(f32::NAN),
        1 => Some(f32::INFINITY),
        2 => Some(f32::NEG_INFINITY),
        3 => Some(-0.0),
        _ => None,
    }
}

fn compile(dir: &Path, extra: &[&str]) -> std::path::PathBuf {
    std::fs::write(dir.join("main.c"), MAIN_C).unwrap();
    let exe = dir.join(if extra.is_empty() {
        "probe"
    } else {
        "probe_float"
    });
    let o = Command::new("cc")
        .current_dir(dir)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
        ])
        .args(extra)
        .args(["main.c", "cm.c", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("the C compiler `cc` must be installed for this test");
    assert!(
        o.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    exe
}

fn run_probe(exe: &Path, input: &str) -> Vec<i32> {
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = child.stdin.take().unwrap();
        let input = input.to_string();
        std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.trim().parse().unwrap())
        .collect()
}

fn check_file(name: &str, f: &mut CSpaceFile, word: u32, seed: u64) {
    let tmp = tempfile::tempdir().unwrap();
    let p = write(tmp.path(), "in.cspace", f);
    let f = CSpaceFile::read(&p).unwrap();
    let out = tmp.path().join("c");
    let o = confmap(
        tmp.path(),
        &[
            "export",
            "in.cspace",
            "--format",
            "c",
            "-o",
            "c",
            "--prefix",
            "cm",
            "--word",
            &word.to_string(),
            "--json",
        ],
    );
    expect_code(&o, 0);
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("one JSON object on stdout");
    assert_eq!(v["files"].as_array().unwrap().len(), 2);
    let exe = compile(&out, &[]);

    // Constants in the header.
    let info = Command::new(&exe).arg("info").output().unwrap();
    let info = String::from_utf8(info.stdout).unwrap();
    let crc = f.header.sections["occupancy"]["crc32"].as_u64().unwrap();
    assert_eq!(
        info.trim(),
        format!("{} {crc} {word} {}", f.header.axes.len(), f.configs()),
        "{name}"
    );

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = count(4000);
    for lattice in [false, true] {
        let mut input = String::new();
        let mut want = Vec::new();
        for _ in 0..n {
            let angles: Vec<f32> = f
                .header
                .axes
                .iter()
                .map(|a| special(&mut rng).unwrap_or_else(|| sample_angle(&mut rng, a, lattice)))
                .collect();
            for a in &angles {
                input.push_str(&format!("{:x} ", a.to_bits()));
            }
            input.push('\n');
            let r = lookup(&f, &angles.iter().map(|&a| a as f64).collect::<Vec<_>>());
            want.push((angles, r.map_or(-1, |b| b as i32)));
        }
        let exes = if lattice {
            vec![exe.clone(), compile(&out, &["-Dcm_SNAP_FLOAT"])]
        } else {
            vec![exe.clone()]
        };
        for e in exes {
            let got = run_probe(&e, &input);
            assert_eq!(got.len(), want.len());
            let (mut free, mut hit, mut outside) = (0, 0, 0);
            for ((angles, w), g) in want.iter().zip(&got) {
                assert_eq!(
                    g,
                    w,
                    "{name}, {word}-bit words, {}: angles {angles:?}",
                    e.display()
                );
                match w {
                    0 => free += 1,
                    1 => hit += 1,
                    _ => outside += 1,
                }
            }
            // The sample really covers all three answers.
            assert!(
                free > 0 && hit > 0 && outside > 0,
                "{name}: {free} free {hit} hit {outside} outside"
            );
        }
    }
}

#[test]
fn c_export_matches_library_32_and_64_bit() {
    let cases: Vec<(&str, Vec<Axis>)> = vec![
        ("double-turret 30deg", double_turret_axes(30.0)),
        (
            "odd steps",
            vec![
                axis("t", -180.0, 360.0 / 7.0, 7, true),
                axis("e", -12.5, 2.5, 11, false),
                axis("w", 1.5, 45.0, 8, true),
            ],
        ),
        ("1-D wrap", vec![axis("a", 0.0, 0.5, 720, true)]),
        (
            "2-D 5deg",
            vec![
                axis("t", 0.0, 5.0, 72, true),
                axis("e", -10.0, 5.0, 15, false),
            ],
        ),
        (
            "non-multiple of 32 bits",
            vec![
                axis("x", 0.0, 1.0, 37, false),
                axis("y", 0.0, 1.0, 3, false),
            ],
        ),
    ];
    for (k, (name, axes)) in cases.into_iter().enumerate() {
        for word in [32, 64] {
            let mut f = random_bits(axes.clone(), 100 + k as u64, false);
            check_file(name, &mut f, word, 7 + k as u64 * 13 + word as u64);
        }
    }
}

#[test]
fn c_export_refuses_bad_options_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let mut f = random_bits(vec![axis("t", 0.0, 30.0, 12, true)], 1, false);
    write(tmp.path(), "in.cspace", &mut f);
    for (args, needle) in [
        (vec!["--word", "16"], "--word"),
        (vec!["--prefix", "9lives"], "--prefix"),
        (vec!["--prefix", "a-b"], "--prefix"),
        (vec!["--axes", "t"], "--axes"),
        (vec!["--clearance"], "--clearance"),
    ] {
        let mut a = vec!["export", "in.cspace", "--format", "c", "-o", "out"];
        a.extend(args.iter());
        let err = expect_code(&confmap(tmp.path(), &a), 2);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!tmp.path().join("out").exists(), "{args:?} wrote something");
    }
    // Not a .cspace file: exit 2, named.
    std::fs::write(tmp.path().join("junk.cspace"), b"hello").unwrap();
    let err = expect_code(
        &confmap(
            tmp.path(),
            &["export", "junk.cspace", "--format", "c", "-o", "out"],
        ),
        2,
    );
    assert!(err.contains("junk.cspace"), "{err}");
    // -o names an existing file.
    std::fs::write(tmp.path().join("plain"), b"x").unwrap();
    let err = expect_code(
        &confmap(
            tmp.path(),
            &["export", "in.cspace", "--format", "c", "-o", "plain"],
        ),
        2,
    );
    assert!(err.contains("not a folder"), "{err}");
    assert_eq!(
        files_below(tmp.path()),
        vec!["in.cspace", "junk.cspace", "plain"]
    );
}
