//! `build --shard I/N` and `merge` (contract §9) through the real binary: N shards built as
//! separate processes in parallel merge (in a shuffled order) into sections and CRCs
//! bit-identical to the unsharded build; every refusal exits 2, names the files and writes
//! nothing.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use confmap::cspace::CSpaceFile;
use rand::seq::SliceRandom;
use rand::SeedableRng;

const W1: &str = "meshes/double_turret/scene.toml";
const W1_5DEG: &str = "meshes/double_turret/scene_5deg.toml";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_confmap"));
    c.current_dir(root());
    c
}

fn run(args: &[&str]) -> (i32, String) {
    let o = bin().args(args).output().expect("run confmap");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Build `scene` (cpu backend) unsharded into `dir/full.cspace`.
fn build_full(dir: &Path, scene: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join("full.cspace");
    let mut args = vec!["build", scene, "--backend", "cpu", "-o", s(&out)];
    args.extend_from_slice(extra);
    let (code, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    out
}

/// Build all `n` shards of `scene` as separate processes running at the same time.
fn build_shards(dir: &Path, scene: &str, n: usize, extra: &[&str]) -> Vec<PathBuf> {
    let parts: Vec<PathBuf> = (0..n)
        .map(|i| dir.join(format!("part-{i}.cspace")))
        .collect();
    let children: Vec<_> = parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let spec = format!("{i}/{n}");
            let mut args = vec![
                "build",
                scene,
                "--backend",
                "cpu",
                "--shard",
                &spec,
                "-o",
                s(p),
            ];
            args.extend_from_slice(extra);
            bin()
                .args(&args)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn shard")
        })
        .collect();
    for c in children {
        let Output { status, stderr, .. } = c.wait_with_output().unwrap();
        assert!(status.success(), "{}", String::from_utf8_lossy(&stderr));
    }
    parts
}

fn merge(parts: &[PathBuf], out: &Path) -> (i32, String) {
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| s(p)));
    args.extend(["-o", s(out)]);
    run(&args)
}

/// Sections and CRCs of the merged file equal the unsharded build's (contract §9).
fn assert_same_sections(full: &Path, merged: &Path) {
    let (a, b) = (
        CSpaceFile::read(full).unwrap(),
        CSpaceFile::read(merged).unwrap(),
    );
    assert_eq!(a.header.axes, b.header.axes);
    assert_eq!(
        a.header.sections, b.header.sections,
        "offsets, sizes and CRCs"
    );
    assert!(a.occupancy == b.occupancy, "occupancy bits");
    assert_eq!(
        a.clearance
            .as_ref()
            .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>()),
        b.clearance
            .as_ref()
            .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>()),
        "clearance"
    );
    assert_eq!(a.header.extra.get("band"), b.header.extra.get("band"));
}

fn shuffled(parts: &[PathBuf], seed: u64) -> Vec<PathBuf> {
    let mut v = parts.to_vec();
    v.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    v
}

#[test]
fn w1_four_and_seven_shards_merge_bit_identical() {
    let t = tempfile::tempdir().unwrap();
    let full = build_full(t.path(), W1, &[]);
    for (n, seed) in [(4usize, 41u64), (7, 73)] {
        let d = t.path().join(format!("n{n}"));
        std::fs::create_dir(&d).unwrap();
        let parts = build_shards(&d, W1, n, &[]);
        let merged = d.join("merged.cspace");
        let (code, err) = merge(&shuffled(&parts, seed), &merged);
        assert_eq!(code, 0, "{err}");
        assert_same_sections(&full, &merged);
        let h = CSpaceFile::read(&parts[n - 1]).unwrap().header;
        assert_eq!(
            h.extra["shard"],
            serde_json::json!({"index": n - 1, "count": n, "axis0_count": 180})
        );
        assert!(!h.scene_sha256.is_empty());
    }
}

#[test]
fn clearance_and_certified_shards_merge_bit_identical() {
    let t = tempfile::tempdir().unwrap();
    let opts = ["--clearance", "--certified"];
    let full = build_full(t.path(), W1_5DEG, &opts);
    let parts = build_shards(t.path(), W1_5DEG, 5, &opts);
    let merged = t.path().join("merged.cspace");
    let (code, err) = merge(&shuffled(&parts, 5), &merged);
    assert_eq!(code, 0, "{err}");
    assert_same_sections(&full, &merged);
    assert!(CSpaceFile::read(&merged).unwrap().header.certified);
}

/// `merge` streams the clearance: W1's merged clearance is 84 MB, and the merge runs under a
/// 100 MiB budget with a peak well below that, bit-identical to the unsharded build; a shard
/// whose clearance is corrupted is refused (exit 2, naming it) and nothing is written.
#[test]
fn clearance_merge_streams_and_refuses_a_corrupted_shard() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let full = build_full(d, W1, &["--clearance"]);
    let parts = build_shards(d, W1, 4, &["--clearance"]);
    let merged = d.join("merged.cspace");
    let mut args = vec!["merge", "--json"];
    args.extend(parts.iter().map(|p| s(p)));
    args.extend(["-o", s(&merged)]);
    let out = bin()
        .args(&args)
        .env("CONFMAP_MEMORY_LIMIT", "100MiB")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_same_sections(&full, &merged);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (est, peak) = (
        v["memory"]["estimate_bytes"].as_u64().unwrap(),
        v["memory"]["peak_rss_bytes"].as_u64().unwrap(),
    );
    let clearance_bytes = 2 * 41_990_400u64;
    eprintln!(
        "merge of W1 with clearance: estimate {:.1} MiB, peak {:.1} MiB, merged clearance {:.1} MiB",
        est as f64 / 1048576.0,
        peak as f64 / 1048576.0,
        clearance_bytes as f64 / 1048576.0
    );
    assert!(peak <= est, "peak {peak} over the estimate {est}");
    assert!(
        peak < clearance_bytes / 2,
        "peak {peak}: the merged clearance ({clearance_bytes} B) was held"
    );
    // One byte of shard 2's clearance flipped (in a copy): refused before anything is written.
    let bad = d.join("bad-2.cspace");
    let mut bytes = std::fs::read(&parts[2]).unwrap();
    let at = bytes.len() - 1000;
    bytes[at] ^= 0x40;
    std::fs::write(&bad, &bytes).unwrap();
    let out2 = d.join("merged2.cspace");
    let (code, err) = merge(
        &[
            parts[0].clone(),
            parts[1].clone(),
            bad.clone(),
            parts[3].clone(),
        ],
        &out2,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad-2.cspace") && err.contains("clearance"),
        "{err}"
    );
    assert!(!out2.exists(), "nothing written under the final name");
}

/// Refusals: exit 2, the message names the files, nothing is written.
#[test]
fn merge_refuses_mismatched_missing_duplicate() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let parts = build_shards(d, W1_5DEG, 3, &[]);
    let out = d.join("merged.cspace");
    let refused = |parts: &[PathBuf], want: &[&str]| {
        let (code, err) = merge(parts, &out);
        assert_eq!(code, 2, "{err}");
        for w in want {
            assert!(err.contains(w), "`{w}` not in: {err}");
        }
        assert!(!out.exists(), "nothing written on refusal");
    };
    let name = |p: &Path| p.file_name().unwrap().to_str().unwrap().to_string();

    // Missing shard 1.
    refused(
        &[parts[2].clone(), parts[0].clone()],
        &["shard(s) 1 of 3 missing"],
    );
    // Duplicate: the same shard under two names.
    let dup = d.join("copy-of-0.cspace");
    std::fs::copy(&parts[0], &dup).unwrap();
    refused(
        &[
            parts[0].clone(),
            parts[1].clone(),
            dup.clone(),
            parts[2].clone(),
        ],
        &["duplicate", &name(&parts[0]), &name(&dup)],
    );
    // Options: a certified shard among plain ones.
    let cert = d.join("cert-1.cspace");
    let (code, err) = run(&[
        "build",
        W1_5DEG,
        "--backend",
        "cpu",
        "--certified",
        "--shard",
        "1/3",
        "-o",
        s(&cert),
    ]);
    assert_eq!(code, 0, "{err}");
    refused(
        &[parts[0].clone(), cert.clone(), parts[2].clone()],
        &["different options", &name(&cert)],
    );
    // Grids: the 2° scene's shard against the 5° scene's.
    let w1 = d.join("w1-2.cspace");
    let (code, err) = run(&[
        "build",
        W1,
        "--backend",
        "cpu",
        "--shard",
        "2/3",
        "-o",
        s(&w1),
    ]);
    assert_eq!(code, 0, "{err}");
    refused(
        &[parts[0].clone(), parts[1].clone(), w1.clone()],
        &["different grids", &name(&w1)],
    );
    // Scenes: same grid and options, another scene text (a comment changes scene_sha256).
    let text = std::fs::read_to_string(root().join(W1_5DEG)).unwrap();
    let parts_dir = root().join("meshes/parts/");
    let text = text.replace("../parts/", parts_dir.to_str().unwrap());
    let other = d.join("other.toml");
    std::fs::write(&other, format!("{text}\n# another scene\n")).unwrap();
    let o = d.join("other-1.cspace");
    let (code, err) = run(&[
        "build",
        s(&other),
        "--backend",
        "cpu",
        "--shard",
        "1/3",
        "-o",
        s(&o),
    ]);
    assert_eq!(code, 0, "{err}");
    refused(
        &[parts[0].clone(), o.clone(), parts[2].clone()],
        &["different scenes", &name(&o)],
    );
    // Shard counts: a 1/2 shard among thirds.
    let half = d.join("half.cspace");
    let (code, err) = run(&[
        "build",
        W1_5DEG,
        "--backend",
        "cpu",
        "--shard",
        "1/2",
        "-o",
        s(&half),
    ]);
    assert_eq!(code, 0, "{err}");
    refused(
        &[parts[0].clone(), half.clone()],
        &["different shard counts", &name(&half)],
    );
    // Not a shard at all.
    let full = build_full(d, W1_5DEG, &[]);
    refused(std::slice::from_ref(&full), &["not a shard", &name(&full)]);
    // Output equal to an input.
    let (code, err) = merge(&parts, &parts[0]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("same file as the input"), "{err}");
    // And the good set still merges.
    let (code, err) = merge(&parts, &out);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn build_refuses_bad_shard_specs() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("x.cspace");
    for (spec, want) in [
        ("3/3", "not I/N"),
        ("a/2", "not I/N"),
        ("1", "not I/N"),
        ("0/0", "not I/N"),
        ("100/200", "leave this one empty"),
    ] {
        let (code, err) = run(&[
            "build",
            W1_5DEG,
            "--backend",
            "cpu",
            "--shard",
            spec,
            "-o",
            s(&out),
        ]);
        assert_eq!(code, 2, "{spec}: {err}");
        assert!(err.contains(want), "{spec}: `{want}` not in {err}");
        assert!(!out.exists());
    }
}

/// Shards built by binaries whose displacement bound differs (as before and after the line
/// reach) merge, and the merged header states, axis by axis, the largest value any shard was
/// built with, not the first shard's.
#[test]
fn merge_keeps_the_largest_displacement_per_step() {
    let t = tempfile::tempdir().unwrap();
    let parts = build_shards(t.path(), W1_5DEG, 3, &[]);
    let key = "displacement_per_step_mm";
    let built = CSpaceFile::read(&parts[0]).unwrap().header.extra[key].clone();
    let axes: Vec<String> = built.as_object().unwrap().keys().cloned().collect();
    assert!(axes.len() >= 2, "{built}");
    // Shard 1 as an older binary would have written it: a larger bound on the first axis.
    let mut f = CSpaceFile::read(&parts[1]).unwrap();
    let larger = built[&axes[0]].as_f64().unwrap() * 1.6;
    f.header.extra.get_mut(key).unwrap()[&axes[0]] = serde_json::json!(larger);
    f.write(&parts[1]).unwrap();
    let merged = t.path().join("merged.cspace");
    // Shard 0 first, so a merge that kept the first shard's header would show its value.
    let (code, err) = merge(&parts, &merged);
    assert_eq!(code, 0, "{err}");
    let got = CSpaceFile::read(&merged).unwrap().header.extra[key].clone();
    assert_eq!(got[&axes[0]].as_f64(), Some(larger), "{got}");
    for a in &axes[1..] {
        assert_eq!(got[a], built[a], "{a}: {got}");
    }
}
