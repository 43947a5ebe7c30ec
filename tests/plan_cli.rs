//! `confmap plan` / `confmap stats` through the real binary on synthetic `.cspace` files, each
//! test in a fresh temp dir: JSON keys, CSV format, exit codes 0/1/2 and error messages.
//!
//! [`check_plan`] takes file paths, so scenes built elsewhere (the bundled triple-turret pair
//! files, Eq. 3.25/3.26) can be run through the same checks.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::Command;

use confmap::cspace::{Axis, Bitmap, CSpaceFile, Grid};
use confmap::plan::synth;
use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_confmap"))
}

/// Run the binary; (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let o = bin().args(args).output().expect("run confmap");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

fn e_axis(name: &str, count: usize) -> Axis {
    Axis {
        name: name.into(),
        min: -10.0,
        step: 5.0,
        count,
        wrap: false,
    }
}

/// A 4-D 5° pair file [ta, ea, tb, eb] (72 × 8 × 72 × 8) with blob obstacles, optionally a
/// clearance section (a made-up smooth field, only its minimum along the path is checked).
fn pair_file(dir: &Path, name: &str, axes: [&str; 4], seed: u64, clearance: bool) -> PathBuf {
    let ax = vec![
        synth::axis(axes[0], 72, true),
        e_axis(axes[1], 8),
        synth::axis(axes[2], 72, true),
        e_axis(axes[3], 8),
    ];
    let grid = Grid::new(ax.clone());
    let mut occ = synth::blobs(&grid, 0.15, (0.05, 0.2), seed);
    // Keep the fixed queries' ends free: (0,0,0,0), (60,20,240,-5), (240,-5,240,0).
    for c in [[0, 2, 0, 2], [12, 6, 48, 1], [48, 1, 48, 2]] {
        occ.set(grid.index(&c), false);
    }
    let clr = clearance.then(|| {
        (0..grid.len())
            .map(|i| half::f16::from_f32(10.0 + (i % 97) as f32 * 0.5))
            .collect()
    });
    let p = dir.join(name);
    CSpaceFile::new("synthetic", "", 5.0, Some(5.0), 100.0, ax, occ, clr)
        .write(&p)
        .unwrap();
    p
}

/// Is `angles` a free grid cell of every file (pair file `p` sees angles `2p..2p+4`)?
fn free_everywhere(files: &[CSpaceFile], angles: &[f64]) -> bool {
    files.iter().enumerate().all(|(p, f)| {
        let g = f.grid();
        let sub = if files.len() == 1 {
            angles
        } else {
            &angles[2 * p..2 * p + 4]
        };
        let idx = g.snap(sub).expect("path angle on the grid");
        !f.occupancy.get(g.index(&idx))
    })
}

/// Run `plan --json` on `files` (comma-separated) and check everything the contract promises:
/// exit 0, the JSON keys, a path from the snapped start to the snapped target whose points are
/// grid values, free in every file, one grid step at most per axis (wrap-aware). Returns the JSON.
pub fn check_plan(files: &str, start: &str, target: &str, extra: &[&str]) -> Value {
    let mut args = vec![
        "plan", files, "--start", start, "--target", target, "--json",
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "plan {args:?}: stderr {err}");
    let v: Value =
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("one JSON object: {e}: {out}"));
    for k in [
        "found",
        "method",
        "converge",
        "sequence",
        "grid_steps",
        "seconds",
        "min_clearance_mm",
        "path",
    ] {
        assert!(v.get(k).is_some(), "key {k} missing: {v}");
    }
    assert_eq!(v["found"], true);
    let paths: Vec<&str> = files.split(',').collect();
    if paths.len() > 1 {
        assert!(v.get("upper_sequence").is_some_and(|u| u.is_u64()), "{v}");
    }
    let loaded: Vec<CSpaceFile> = paths
        .iter()
        .map(|p| CSpaceFile::read(Path::new(p)).unwrap())
        .collect();
    let mut axes: Vec<Axis> = loaded[0].header.axes.clone();
    for f in &loaded[1..] {
        axes.extend_from_slice(&f.header.axes[2..]);
    }
    let grid = Grid::new(axes);
    let path: Vec<Vec<f64>> = serde_json::from_value(v["path"].clone()).unwrap();
    assert_eq!(path.len() as u64, v["grid_steps"].as_u64().unwrap() + 1);
    let parse = |s: &str| -> Vec<f64> { s.split(',').map(|x| x.parse().unwrap()).collect() };
    let snap = |a: &[f64]| grid.angles(&grid.snap(a).unwrap());
    assert_eq!(path[0], snap(&parse(start)), "starts at the snapped start");
    assert_eq!(
        *path.last().unwrap(),
        snap(&parse(target)),
        "ends at the snapped target"
    );
    for (n, p) in path.iter().enumerate() {
        assert_eq!(p.len(), grid.dims());
        assert!(free_everywhere(&loaded, p), "point {n} {p:?} collides");
        for (a, &x) in grid.axes.iter().zip(p) {
            assert!(x >= a.min && x <= a.max() + 1e-9, "{x} on axis {}", a.name);
        }
        if n > 0 {
            let (i, j) = (grid.snap(&path[n - 1]).unwrap(), grid.snap(p).unwrap());
            let d: Vec<isize> = grid
                .axes
                .iter()
                .enumerate()
                .map(|(k, a)| a.delta(i[k], j[k]))
                .collect();
            assert!(
                d.iter().all(|x| x.abs() <= 1) && d.iter().any(|&x| x != 0),
                "move {n}: {d:?}"
            );
        }
    }
    v
}

#[test]
fn plan_json_full_default_and_rct_options() {
    let dir = tempfile::tempdir().unwrap();
    let f = pair_file(dir.path(), "a.cspace", ["t1", "e1", "t2", "e2"], 5, true);
    let f = f.to_str().unwrap();
    let (s, t) = ("0,0,0,0", "60,20,240,-5");
    let full = check_plan(f, s, t, &[]);
    assert_eq!(full["method"], "full", "full is the default");
    assert!(full["converge"].is_null() && full["sequence"].is_null());
    assert!(full["min_clearance_mm"].as_f64().unwrap() >= 10.0);
    let mut lens = vec![];
    for c in ["fast", "medium", "optimum"] {
        let v = check_plan(f, s, t, &["--method", "rct", "--converge", c]);
        assert_eq!(
            (v["method"].as_str(), v["converge"].as_str()),
            (Some("rct"), Some(c))
        );
        assert!((1..=6).contains(&v["sequence"].as_u64().unwrap()));
        lens.push(v["grid_steps"].as_u64().unwrap());
    }
    let fl = full["grid_steps"].as_u64().unwrap();
    assert!(
        lens[0] >= lens[1] && lens[1] >= lens[2] && lens[2] >= fl,
        "{lens:?} full {fl}"
    );
    // Orders are overridable; the sequence actually used is reported.
    let (only3, _, _) = run(&[
        "plan",
        f,
        "--start",
        s,
        "--target",
        t,
        "--method",
        "rct",
        "--sequences",
        "3",
    ]);
    let v = check_plan(
        f,
        s,
        t,
        &[
            "--method",
            "rct",
            "--converge",
            "fast",
            "--sequences",
            "3,1,2,4,5,6",
        ],
    );
    let seq = v["sequence"].as_u64().unwrap();
    assert_eq!(
        seq == 3,
        only3 == 0,
        "fast takes sequence 3 iff it succeeds alone"
    );
    let (code, _, err) = run(&[
        "plan",
        f,
        "--start",
        s,
        "--target",
        t,
        "--method",
        "rct",
        "--sequences",
        "1,1,2",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--sequences"), "{err}");
}

#[test]
fn plan_csv_absolute_and_incremental() {
    let dir = tempfile::tempdir().unwrap();
    let f = pair_file(dir.path(), "a.cspace", ["t1", "e1", "t2", "e2"], 5, false);
    let f = f.to_str().unwrap();
    let csv = dir.path().join("path.csv");
    let c = csv.to_str().unwrap();
    let v = check_plan(f, "0,0,0,0", "60,20,240,-5", &["-o", c]);
    assert!(
        v["min_clearance_mm"].is_null(),
        "no clearance section → null"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t_s,t1,e1,t2,e2"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let path: Vec<Vec<f64>> = serde_json::from_value(v["path"].clone()).unwrap();
    assert_eq!(rows.len(), path.len());
    for (n, (r, p)) in rows.iter().zip(&path).enumerate() {
        assert_eq!(r[0], n as f64, "5° steps at 5 °/s: one second per move");
        assert_eq!(&r[1..], &p[..]);
        assert!((0.0..360.0).contains(&r[1]) && (0.0..360.0).contains(&r[3]));
    }
    // Incremental at 10 °/s: start at zeros, half a second per move, unwrapped deltas.
    run(&[
        "plan",
        f,
        "--start",
        "0,0,0,0",
        "--target",
        "60,20,240,-5",
        "-o",
        c,
        "--incremental",
        "--speed",
        "10",
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows[0], vec![0.0; 5]);
    for w in rows.windows(2) {
        assert_eq!(w[1][0] - w[0][0], 0.5);
        assert!(w[0][1..]
            .iter()
            .zip(&w[1][1..])
            .all(|(a, b)| (a - b).abs() <= 5.0 + 1e-9));
    }
    let last = rows.last().unwrap();
    let abs = path.last().unwrap();
    for k in 0..4 {
        assert_eq!(
            (path[0][k] + last[k + 1]).rem_euclid(360.0),
            abs[k].rem_euclid(360.0)
        );
    }
}

#[test]
fn plan_bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let f = pair_file(dir.path(), "a.cspace", ["t1", "e1", "t2", "e2"], 5, false);
    let fs = f.to_str().unwrap();
    let csv = dir.path().join("p.csv");
    let c = csv.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--start", "0,0,0", "--target", "0,0,0,0"], "3 angles"),
        (
            vec!["--start", "0,70,0,0", "--target", "0,0,0,0"],
            "outside axis `e1`",
        ),
        (
            vec!["--start", "0,0,0,0", "--target", "0,0,0,-11"],
            "outside axis `e2`",
        ),
        (
            vec![
                "--start", "0,0,0,0", "--target", "0,0,0,0", "--method", "astar",
            ],
            "--method",
        ),
        (
            vec![
                "--start",
                "0,0,0,0",
                "--target",
                "0,0,0,0",
                "--converge",
                "slow",
            ],
            "--converge",
        ),
        (
            vec!["--start", "0,0,0,0", "--target", "0,0,0,0", "--speed", "0"],
            "--speed",
        ),
        (vec!["--start", "0,x,0,0", "--target", "0,0,0,0"], "--start"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["plan", fs, "-o", c];
        args.extend(extra);
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(want),
            "{args:?}: `{err}` should mention `{want}`"
        );
        assert!(!csv.exists());
    }
    // Start / target in collision: say which, and the nearest free cell.
    let file = CSpaceFile::read(&f).unwrap();
    let g = file.grid();
    let hit = (0..g.len()).find(|&i| file.occupancy.get(i)).unwrap();
    let a = g
        .angles(&g.unindex(hit))
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    for (which, s, t) in [
        ("start", a.as_str(), "0,0,0,0"),
        ("target", "0,0,0,0", a.as_str()),
    ] {
        let (code, _, err) = run(&["plan", fs, "--start", s, "--target", t, "-o", c]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(&format!("{which} ["))
                && err.contains("in collision")
                && err.contains("nearest free cell"),
            "{err}"
        );
        assert!(!csv.exists());
    }
    let (code, _, err) = run(&[
        "plan",
        "/nonexistent/x.cspace",
        "--start",
        "0",
        "--target",
        "0",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/x.cspace"), "{err}");
}

#[test]
fn plan_no_path_exits_1_with_found_false() {
    let dir = tempfile::tempdir().unwrap();
    // 2-D: a full wall at t = 180° on a wrap axis and another at 0° cut the circle in two.
    let ax = vec![synth::axis("t", 72, true), e_axis("e", 8)];
    let grid = Grid::new(ax.clone());
    let mut occ = Bitmap::new(grid.len());
    for e in 0..8 {
        occ.set(grid.index(&[0, e]), true);
        occ.set(grid.index(&[36, e]), true);
    }
    let p = dir.path().join("wall.cspace");
    CSpaceFile::new("wall", "", 5.0, None, 100.0, ax, occ, None)
        .write(&p)
        .unwrap();
    let csv = dir.path().join("p.csv");
    for m in ["full", "rct"] {
        let (code, out, err) = run(&[
            "plan",
            p.to_str().unwrap(),
            "--start",
            "90,0",
            "--target",
            "270,0",
            "--json",
            "--method",
            m,
            "-o",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["found"], false);
        assert!(v["message"]
            .as_str()
            .unwrap()
            .contains("no collision-free path"));
        assert!(v["path"].as_array().unwrap().is_empty() && v["grid_steps"].is_null());
        assert!(!csv.exists());
    }
    // The same file plans fine on one side of the walls, both ways round the free arc.
    let v = check_plan(p.to_str().unwrap(), "10,0", "170,25", &["--method", "rct"]);
    assert_eq!(v["grid_steps"], 32);
}

#[test]
fn plan_chain_of_pair_files() {
    let dir = tempfile::tempdir().unwrap();
    let a = pair_file(dir.path(), "p12.cspace", ["t1", "e1", "t2", "e2"], 21, true);
    let b = pair_file(dir.path(), "p23.cspace", ["t2", "e2", "t3", "e3"], 22, true);
    let files = format!("{},{}", a.display(), b.display());
    let (s, t) = ("0,0,0,0,0,0", "60,20,240,-5,240,0");
    let full = check_plan(&files, s, t, &[]);
    let mut lens = vec![];
    for c in ["fast", "medium", "optimum"] {
        let v = check_plan(&files, s, t, &["--method", "rct", "--converge", c]);
        assert!(
            (1..=4).contains(&v["upper_sequence"].as_u64().unwrap()),
            "Table 3.4 has 4: {v}"
        );
        lens.push(v["grid_steps"].as_u64().unwrap());
    }
    assert!(
        lens[0] >= lens[1] && lens[1] >= lens[2] && lens[2] >= full["grid_steps"].as_u64().unwrap(),
        "{lens:?}"
    );
    // A chain whose shared turret's grid differs is refused.
    let ax = vec![
        synth::axis("t2", 36, true),
        e_axis("e2", 8),
        synth::axis("t3", 72, true),
        e_axis("e3", 8),
    ];
    let g = Grid::new(ax.clone());
    let bad = dir.path().join("bad.cspace");
    CSpaceFile::new("bad", "", 5.0, None, 100.0, ax, Bitmap::new(g.len()), None)
        .write(&bad)
        .unwrap();
    let (code, _, err) = run(&[
        "plan",
        &format!("{},{}", a.display(), bad.display()),
        "--start",
        s,
        "--target",
        t,
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("different grids"), "{err}");
    let (code, _, err) = run(&["plan", &files, "--start", "0,0,0,0", "--target", t]);
    assert_eq!(code, 2);
    assert!(err.contains("4 angles") && err.contains("6 axes"), "{err}");
}

/// The lead's hook for real pair files: `CONFMAP_CHAIN_FILES=A,B` (and optionally
/// `CONFMAP_CHAIN_START` / `_TARGET`, default thesis Eq. 3.25/3.26) runs every method through
/// [`check_plan`]. Without the variable the test has nothing to check and says so.
#[test]
fn stats_json_is_seeded() {
    let dir = tempfile::tempdir().unwrap();
    let f = pair_file(dir.path(), "a.cspace", ["t1", "e1", "t2", "e2"], 5, false);
    let f = f.to_str().unwrap();
    let go = || {
        let (code, out, err) = run(&["stats", f, "--runs", "12", "--seed", "4", "--json"]);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<Value>(&out).unwrap()
    };
    let (a, b) = (go(), go());
    for k in [
        "sequences",
        "options",
        "optimum_multiplicity",
        "connected",
        "rct_found",
    ] {
        assert_eq!(a[k], b[k], "{k} is deterministic in the seed");
    }
    for m in ["fast", "medium", "optimum", "full"] {
        for k in ["found", "mean_steps", "std_steps", "mean_seconds"] {
            assert!(a["converge"][m].get(k).is_some(), "{m}.{k}");
        }
    }
    assert_eq!(a["sequences"].as_array().unwrap().len(), 6);
    assert_eq!(a["options"]["torus"].as_array().unwrap().len(), 9);
    let (code, _, _) = run(&["stats", f, "--runs", "5", "--sequences", "7"]);
    assert_eq!(code, 2);
    let (code, out, _) = run(&["stats", f, "--runs", "5"]);
    assert_eq!(code, 0);
    assert!(out.contains("sequence") && out.contains("optimum"));
}

/// The lead's hook for real files: `CONFMAP_PLAN_CASES="FILES|START|TARGET;…"` (FILES one
/// file or a comma-separated chain) runs full and every rct option of each case through
/// [`check_plan`] and checks `fast ≥ medium ≥ optimum ≥ full`. `CONFMAP_PLAN_FILE` alone
/// runs the thesis case study Eq. 3.16/3.17 on that file. Unset: nothing to check.
/// The thesis's case-study queries on the bundled scenes, built here by the real binary:
/// Eq. 2.18/2.19 (2° double turret), 3.16/3.17 (5°), 3.20/3.21 (dual-arm SCARA) and the aligned
/// triple-turret chain of Eq. 3.25/3.26. Every method returns a valid path, and
/// fast ≥ medium ≥ optimum ≥ full.
#[test]
fn thesis_case_studies_on_bundled_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    for (scene, o) in [
        ("meshes/double_turret/scene.toml", out("dt2.cspace")),
        ("meshes/double_turret/scene_5deg.toml", out("dt5.cspace")),
        ("meshes/dual_arm_scara/scene.toml", out("scara.cspace")),
        ("meshes/triple_turret/scene.toml", out("triple.cspace")),
    ] {
        let scene = root.join(scene);
        let (code, _, err) = run(&[
            "build",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--clearance",
            "-o",
            &o,
        ]);
        assert_eq!(code, 0, "build {scene:?}: {err}");
    }
    let chain = format!(
        "{},{}",
        out("triple-pair12.cspace"),
        out("triple-pair23.cspace")
    );
    let cases = [
        (out("dt2.cspace"), "40,-10,160,16", "264,0,10,-10"),
        (out("dt5.cspace"), "40,-10,320,50", "300,55,50,-5"),
        (out("scara.cspace"), "95,-70,70,120", "110,-120,85,80"),
        (chain, "0,0,0,0,0,0", "60,40,240,10,240,0"),
    ];
    for (file, s, t) in cases {
        let full = check_plan(&file, s, t, &[])["grid_steps"].as_u64().unwrap();
        let l: Vec<u64> = ["fast", "medium", "optimum"]
            .iter()
            .map(|c| {
                check_plan(&file, s, t, &["--method", "rct", "--converge", c])["grid_steps"]
                    .as_u64()
                    .unwrap()
            })
            .collect();
        eprintln!(
            "{file}: {s} → {t}: fast {} medium {} optimum {} full {full} moves",
            l[0], l[1], l[2]
        );
        assert!(
            l[0] >= l[1] && l[1] >= l[2] && l[2] >= full,
            "{file}: {l:?} full {full}"
        );
    }
}
