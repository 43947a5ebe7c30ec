//! Grids past 2³² configurations (issue 13 item 3, W6): 64-bit index arithmetic, a generated
//! sparse `.cspace` file of 4.39·10⁹ configurations read by `inspect` and `query` (bits set at
//! and past 2³², where a 32-bit index would wrap to configuration 0), the C export's refusal
//! above its limit, and slab builds (`build --slab`, `CONFMAP_SLAB`) bit-identical to whole
//! builds. No test builds the 0.5° grid itself (minutes): see README *Grids past 2³²*.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use confmap::cspace::{Axis, CSpaceFile, Grid};
use confmap::engine::{self, slab, BuildOptions};
use confmap::scene::Scene;
use rand::{Rng, SeedableRng};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn confmap(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_confmap"));
    c.current_dir(root()).args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().expect("run confmap");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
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

/// The 0.5° double turret's axes (W6), 720 × 141 × 720 × 141.
fn w6_axes() -> Vec<Axis> {
    vec![
        axis("t1", 0.0, 0.5, 720, true),
        axis("e1", -10.0, 0.5, 141, false),
        axis("t2", 0.0, 0.5, 720, true),
        axis("e2", -10.0, 0.5, 141, false),
    ]
}

#[test]
fn index_and_unindex_past_2_pow_32() {
    let g = Grid::new(w6_axes());
    assert_eq!(g.len(), 10_306_310_400);
    assert!(g.len() as u64 > 1 << 32);
    assert_eq!(g.index(&[719, 140, 719, 140]), g.len() - 1);
    assert_eq!(g.stride(0), 141 * 720 * 141);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x6_0005);
    for _ in 0..10_000 {
        let i = rng.random_range(0..g.len());
        let idx = g.unindex(i);
        assert_eq!(g.index(&idx), i);
        // Grid angles snap back to the same indices (what `query --at` does).
        assert_eq!(g.snap(&g.angles(&idx)).unwrap(), idx);
    }
    for i in [(1usize << 32) - 1, 1 << 32, (1 << 32) + 1] {
        assert_eq!(g.index(&g.unindex(i)), i);
    }
    // The shard/slab cut at 0.5° restarts the first axis on the same f64 values.
    let a = &g.axes[0];
    for lo in (0..720).step_by(18) {
        let sub = engine::shard::range_axis(a, lo, (lo + 18).min(720));
        assert_eq!(engine::shard::first_inexact(a, &sub, lo), None, "lo {lo}");
    }
}

/// A `.cspace` file of `axes` whose occupancy is all zero except the bits `set`, written
/// sparsely (the file's holes read as zeros), without a `header_crc32` (optional, contract §2).
fn sparse_file(path: &Path, axes: &[Axis], set: &[usize]) {
    let n: usize = axes.iter().map(|a| a.count).product();
    let words = n.div_ceil(64);
    let bytes = 8 * words as u64;
    let mut nz: Vec<(usize, u64)> = Vec::new();
    for &i in set {
        match nz.iter_mut().find(|(w, _)| *w == i / 64) {
            Some((_, v)) => *v |= 1 << (i % 64),
            None => nz.push((i / 64, 1 << (i % 64))),
        }
    }
    nz.sort();
    // CRC over the logical bytes, 8 MiB of zeros at a time with the set words patched in.
    let mut h = crc32fast::Hasher::new();
    let chunk_words = 1 << 20;
    let mut buf = vec![0u64; chunk_words];
    for w0 in (0..words).step_by(chunk_words) {
        let len = chunk_words.min(words - w0);
        buf[..len].iter_mut().for_each(|x| *x = 0);
        for &(w, v) in nz.iter().filter(|(w, _)| (w0..w0 + len).contains(w)) {
            buf[w - w0] = v;
        }
        let b: Vec<u8> = buf[..len].iter().flat_map(|x| x.to_le_bytes()).collect();
        h.update(&b);
    }
    let header = serde_json::json!({
        "format": "cspace", "version": 1, "scene": "sparse-big", "scene_sha256": "",
        "safe_distance": 5.0, "clearance_cap": 100.0, "axes": axes,
        "sections": {"occupancy": {"offset": 0, "bytes": bytes, "dtype": "bits-u64le",
                                    "crc32": h.finalize()}},
    });
    let json = serde_json::to_vec(&header).unwrap();
    let data_start = (16 + json.len() as u64).div_ceil(64) * 64;
    let mut f = std::fs::File::create(path).unwrap();
    f.write_all(b"CSPACE01").unwrap();
    f.write_all(&(json.len() as u64).to_le_bytes()).unwrap();
    f.write_all(&json).unwrap();
    f.set_len(data_start + bytes).unwrap();
    for (w, v) in nz {
        f.seek(SeekFrom::Start(data_start + 8 * w as u64)).unwrap();
        f.write_all(&v.to_le_bytes()).unwrap();
    }
}

#[test]
fn inspect_query_and_c_export_on_a_grid_past_2_pow_32() {
    let d = tempfile::tempdir().unwrap();
    // 720 × 141 × 720 × 60 = 4 385 894 400 configurations (548 MB of bits, a sparse file).
    let mut axes = w6_axes();
    axes[3].count = 60;
    let g = Grid::new(axes.clone());
    assert!(g.len() as u64 > 1 << 32);
    let set = [1usize << 32, (1 << 32) + 65, g.len() - 1];
    let p = d.path().join("big.cspace");
    sparse_file(&p, &axes, &set);
    let ps = p.to_str().unwrap();

    let (code, out, err) = confmap(&["inspect", ps, "--json"], &[]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["configs"], g.len() as u64);
    assert_eq!(v["colliding"], 3);

    let query = |i: usize| -> (bool, Vec<usize>) {
        let idx = g.unindex(i);
        let at = g
            .angles(&idx)
            .iter()
            .map(|a| a.to_string())
            .collect::<Vec<_>>()
            .join(",");
        let (code, out, err) = confmap(&["query", ps, "--at", &at, "--json"], &[]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let got: Vec<usize> = serde_json::from_value(v["index"].clone()).unwrap();
        (v["collision"].as_bool().unwrap(), got)
    };
    for &i in &set {
        assert_eq!(query(i), (true, g.unindex(i)), "configuration {i}");
    }
    // Where a 32-bit index would have landed (i mod 2³²), and the neighbours: free.
    for i in [0usize, 65, (1 << 32) - 1, (1 << 32) + 1, g.len() - 2] {
        assert_eq!(query(i), (false, g.unindex(i)), "configuration {i}");
    }

    // The C export refuses above 2³² − 1 configurations, naming the file and the limit.
    let o = d.path().join("c");
    let (code, _, err) = confmap(
        &["export", ps, "--format", "c", "-o", o.to_str().unwrap()],
        &[],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("big.cspace") && err.contains("2^32 - 1") && err.contains("npy"),
        "{err}"
    );
    assert!(!o.exists(), "nothing is written");
}

#[test]
fn w6_scene_loads_past_2_pow_32_and_a_clearance_build_is_refused_by_the_budget() {
    let p = root().join("meshes/double_turret/scene_0p5deg.toml");
    let sc = Scene::load(&p).unwrap();
    let n: u64 = sc.axes().iter().map(|a| a.count as u64).product();
    assert_eq!(n, 10_306_310_400);
    let opts = BuildOptions::default();
    // Past 2³²: slabs of 18 t1 values (256 MiB of gun–gun codes each), 40 slabs.
    assert_eq!(slab::SlabMode::Auto.rows(&sc, &opts), Some(18));
    let need = slab::memory_needed(&sc, &opts, 18, engine::MemoryFor::Cpu);
    assert!(need < 3 << 30, "{need}");
    // The same scene at 2° stays unsliced.
    let w1 = Scene::load(&root().join("meshes/double_turret/scene.toml")).unwrap();
    assert_eq!(slab::SlabMode::Auto.rows(&w1, &opts), None);
    // Clearance is 2 bytes a configuration (20.6 GB): refused before any work.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x.cspace");
    let w6c = |extra: &[&str]| {
        let mut args = vec![
            "build",
            "meshes/double_turret/scene_0p5deg.toml",
            "--backend",
            "cpu",
            "--clearance",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        confmap(&args, &[("CONFMAP_MEMORY_LIMIT", "8G")])
    };
    let (code, _, err) = w6c(&[]);
    assert_eq!(code, 2, "{err}");
    assert!(!out.exists());
    assert!(
        err.contains("scene_0p5deg.toml") && err.contains("clearance") && err.contains("GiB"),
        "{err}"
    );
    // The refusal says how to need less: shards fit, and so does merging them (merge streams
    // the clearance: about a quarter byte a configuration).
    assert!(
        err.contains("to lower it: ")
            && err.contains("shards (`--shard 1/")
            && err.contains("`confmap merge` then needs about 2.5 GiB)")
            && !err.contains("more than this budget"),
        "{err}"
    );
    // Under `--shard 1/4` the shard count named is of the whole grid (a multiple of 4), and
    // merging the whole grid is what merge needs.
    let (code, _, err) = w6c(&["--shard", "1/4"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("16 shards (`--shard 1/16` … `--shard 16/16`")
            && err.contains("`confmap merge` then needs about 2.5 GiB)"),
        "{err}"
    );
}

#[test]
fn slab_builds_are_bit_identical_to_whole_builds() {
    let sc = Scene::load(&root().join("meshes/double_turret/scene_5deg.toml")).unwrap();
    for opts in [
        BuildOptions::default(),
        BuildOptions {
            clearance: true,
            ..Default::default()
        },
        BuildOptions {
            certified: true,
            ..Default::default()
        },
    ] {
        let whole = engine::build_cpu(&sc, &opts);
        // 72 t1 values: one value a slab, slabs that cut words anywhere (7 × 16 200 is not a
        // multiple of 64), and a last slab shorter than the rest.
        for rows in [1usize, 7, 50] {
            let s =
                slab::build_slabbed(&sc, &opts, rows, |s, o| Ok(engine::build_cpu(s, o))).unwrap();
            assert!(
                s.occupancy == whole.occupancy,
                "rows {rows}, {opts:?}: bits differ"
            );
            assert_eq!(s.band, whole.band);
            assert_eq!(
                s.clearance, whole.clearance,
                "rows {rows}: clearance differs"
            );
            // The cpu evaluator that reuses the pairs without t1 across slabs.
            let c = slab::build_slabbed(&sc, &opts, rows, slab::cpu_eval(&sc, &opts)).unwrap();
            assert!(
                c.occupancy == whole.occupancy,
                "cpu_eval rows {rows}: bits differ"
            );
            assert_eq!((c.band, &c.clearance), (whole.band, &whole.clearance));
        }
    }
}

#[test]
fn cli_slab_option_and_env_give_the_same_file() {
    let d = tempfile::tempdir().unwrap();
    let scene = "meshes/double_turret/scene_5deg.toml";
    let build = |name: &str, extra: &[&str], env: &[(&str, &str)]| -> Vec<u8> {
        let out = d.path().join(name);
        let mut args = vec![
            "build",
            scene,
            "--backend",
            "cpu",
            "--clearance",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, _, err) = confmap(&args, env);
        assert_eq!(code, 0, "{err}");
        std::fs::read(out).unwrap()
    };
    let whole = build("whole.cspace", &[], &[]);
    let by_flag = build("flag.cspace", &["--slab", "11"], &[]);
    let by_env = build("env.cspace", &[], &[("CONFMAP_SLAB", "5")]);
    assert!(whole == by_flag, "--slab 11 changed the file");
    assert!(whole == by_env, "CONFMAP_SLAB=5 changed the file");
    let f = CSpaceFile::from_bytes(&by_env).unwrap();
    assert_eq!(f.configs(), 72 * 15 * 72 * 15);
    // A bad value is bad usage.
    let x = d.path().join("x.cspace");
    let (code, _, err) = confmap(
        &[
            "build",
            scene,
            "--backend",
            "cpu",
            "--slab",
            "many",
            "-o",
            x.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--slab") && err.contains("many"), "{err}");
    let (code, _, err) = confmap(
        &[
            "build",
            scene,
            "--backend",
            "cpu",
            "-o",
            d.path().join("x.cspace").to_str().unwrap(),
        ],
        &[("CONFMAP_SLAB", "many")],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("CONFMAP_SLAB") && err.contains("many"),
        "{err}"
    );
    assert!(!d.path().join("x.cspace").exists());
}

#[test]
fn an_inexact_first_axis_is_refused_in_slabs() {
    let d = tempfile::tempdir().unwrap();
    let parts = root().join("meshes/parts");
    let text = std::fs::read_to_string(root().join("meshes/double_turret/scene_5deg.toml"))
        .unwrap()
        .replace("../parts/", &format!("{}/", parts.display()))
        // t1 (the first joint) on a 0.1° grid: min + i·0.1 restarted at a slab's first index
        // rounds differently somewhere.
        .replacen(
            "max = 355.0\nstep = 5.0\nwrap = true",
            "max = 359.9\nstep = 0.1\nwrap = true",
            1,
        );
    assert!(text.contains("step = 0.1"));
    let p = d.path().join("scene.toml");
    std::fs::write(&p, text).unwrap();
    let out = d.path().join("x.cspace");
    let (code, _, err) = confmap(
        &[
            "build",
            p.to_str().unwrap(),
            "--backend",
            "cpu",
            "--slab",
            "7",
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("scene.toml") && err.contains("bit-exactly") && err.contains("t1"),
        "{err}"
    );
    assert!(!out.exists());
}

/// W6 itself (minutes, 1.5 GiB): `cargo test --release --test big_grids -- --ignored`.
#[test]
#[ignore = "builds the 0.5° double turret: about 2 minutes on 2 cores, 1.5 GiB"]
fn w6_builds_in_slabs() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w6.cspace");
    let (code, stdout, err) = confmap(
        &[
            "build",
            "meshes/double_turret/scene_0p5deg.toml",
            "--backend",
            "cpu",
            "--json",
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("40 slabs of 18 `t1` values"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["configs"], 10_306_310_400u64);
    let (code, q, err) = confmap(
        &[
            "query",
            out.to_str().unwrap(),
            "--at",
            "40,-10,160,16",
            "--json",
        ],
        &[],
    );
    assert_eq!(code, 0, "{err}");
    // A thesis case-study configuration (Eq. 3.16) is free at 0.5° too.
    let q: serde_json::Value = serde_json::from_str(&q).unwrap();
    assert_eq!(q["collision"], false);
}
