//! `confmap stats JOINT --chain A,B` (issue 13): the exact joint plan against the aligned chain
//! on a small synthetic triple turret, through the real binary. The joint map is the union of
//! both pair maps and a turret-1-against-turret-3 obstacle the chain cannot see.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::Path;
use std::process::Command;

use confmap::cspace::{Axis, Bitmap, CSpaceFile, Grid};
use confmap::plan::synth;
use serde_json::Value;

fn axes(names: &[&str]) -> Vec<Axis> {
    names
        .iter()
        .map(|n| {
            if n.starts_with('t') {
                synth::axis(n, 12, true)
            } else {
                synth::axis(n, 4, false)
            }
        })
        .collect()
}

fn write(dir: &Path, name: &str, ax: Vec<Axis>, occ: Bitmap) -> String {
    let p = dir.join(name);
    CSpaceFile::new("synthetic", "", 5.0, Some(5.0), 100.0, ax, occ, None)
        .write(&p)
        .unwrap();
    p.display().to_string()
}

/// Pair files 12, 23 and the joint 6-D file (pair obstacles ∪ a 1–3 obstacle).
fn files(dir: &Path, seed: u64) -> (String, String, String) {
    let g4 = |n: [&str; 4]| Grid::new(axes(&n));
    let (ga, gb, gc) = (
        g4(["t1", "e1", "t2", "e2"]),
        g4(["t2", "e2", "t3", "e3"]),
        g4(["t1", "e1", "t3", "e3"]),
    );
    let (oa, ob, oc) = (
        synth::blobs(&ga, 0.12, (0.1, 0.25), seed),
        synth::blobs(&gb, 0.12, (0.1, 0.25), seed + 1),
        synth::blobs(&gc, 0.08, (0.1, 0.25), seed + 2),
    );
    let joint = Grid::new(axes(&["t1", "e1", "t2", "e2", "t3", "e3"]));
    let mut occ = Bitmap::new(joint.len());
    for i in 0..joint.len() {
        let c = joint.unindex(i);
        let hit = oa.get(ga.index(&c[0..4]))
            || ob.get(gb.index(&c[2..6]))
            || oc.get(gc.index(&[c[0], c[1], c[4], c[5]]));
        occ.set(i, hit);
    }
    (
        write(dir, "joint.cspace", joint.axes.clone(), occ),
        write(dir, "pair12.cspace", ga.axes.clone(), oa),
        write(dir, "pair23.cspace", gb.axes.clone(), ob),
    )
}

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .args(args)
        .output()
        .expect("run confmap");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

#[test]
fn joint_plan_never_longer_than_the_chain() {
    let dir = tempfile::tempdir().unwrap();
    let mut chain_hits = 0;
    for seed in [3u64, 17] {
        let (joint, a, b) = files(dir.path(), seed);
        let chain = format!("{a},{b}");
        let args = [
            "stats", &joint, "--chain", &chain, "--runs", "12", "--seed", "5",
        ];
        let (code, out, err) = run(&[&args[..], &["--json"]].concat());
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&out).expect("one JSON object");
        assert_eq!(v["runs"], 12);
        assert_eq!(v["queries"].as_array().unwrap().len(), 12);
        for key in ["full", "chain_rct", "chain_full"] {
            for k in [
                "found",
                "mean_steps",
                "std_steps",
                "mean_seconds",
                "max_seconds",
            ] {
                assert!(v["methods"][key].get(k).is_some(), "{key}.{k}");
            }
        }
        for q in v["queries"].as_array().unwrap() {
            let (f, r, c) = (
                q["full"].as_u64(),
                q["chain_rct"].as_u64(),
                q["chain_full"].as_u64(),
            );
            // Exact blocks are never longer than rct blocks on the same uppersequences.
            if let Some(r) = r {
                assert!(c.is_some_and(|c| c <= r), "{q}");
            }
            // A chain path free in the joint map is a joint path: full is at most as long.
            if let (Some(f), Some(c)) = (f, c) {
                assert!(f <= c, "{q}");
                chain_hits += 1;
            }
        }
        let free = v["chain_free_in_joint"]["chain_full"].as_u64().unwrap();
        assert!(free <= v["methods"]["chain_full"]["found"].as_u64().unwrap());
        if let Some(x) = v["moves_ratio_to_full"]["chain_full"].as_f64() {
            assert!(x >= 1.0, "{v}");
        }
        // The table on stdout without --json.
        let (code, out, err) = run(&args);
        assert_eq!(code, 0, "{err}");
        assert!(
            out.contains("chain_rct") && out.contains("mean_steps"),
            "{out}"
        );
    }
    assert!(
        chain_hits > 0,
        "some queries compare a joint and a chain path"
    );
}

#[test]
fn chain_of_another_grid_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, a, b) = files(dir.path(), 3);
    // A joint file whose last turret has 5 elevation values, not 4.
    let mut ax = axes(&["t1", "e1", "t2", "e2", "t3", "e3"]);
    ax[5] = synth::axis("e3", 5, false);
    let g = Grid::new(ax.clone());
    let joint = write(dir.path(), "other.cspace", ax, Bitmap::new(g.len()));
    let (code, out, err) = run(&["stats", &joint, "--chain", &format!("{a},{b}"), "--json"]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty());
    assert!(
        err.contains("other.cspace") && err.contains("not the chain"),
        "{err}"
    );
}
