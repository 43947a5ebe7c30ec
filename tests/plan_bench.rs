//! The planner benchmark function and the stats experiment on a synthetic thesis-shaped grid:
//! structure and consistency (never wall-clock limits). `make_synthetic_files` (ignored) writes
//! the synthetic 5° and 2° grids used for docs/planner.md to `$CONFMAP_SYNTH_DIR`.

use confmap::cspace::{Axis, CSpaceFile, Grid};
use confmap::plan::{bench, stats, synth};

fn file(axes: Vec<Axis>, occupied: f64, seed: u64) -> CSpaceFile {
    let grid = Grid::new(axes.clone());
    let occ = synth::blobs(&grid, occupied, (0.05, 0.2), seed);
    CSpaceFile::new("synthetic", "", 5.0, Some(5.0), 100.0, axes, occ, None)
}

#[test]
fn bench_reports_every_method_beside_table_3_3() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.cspace");
    let axes = vec![
        synth::axis("t1", 24, true),
        synth::axis("e1", 6, false),
        synth::axis("t2", 24, true),
        synth::axis("e2", 6, false),
    ];
    file(axes, 0.2, 11).write(&p).unwrap();
    let v = bench::run(&p, 20, 5).unwrap();
    let rows = v["results"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(names, ["rct fast", "rct medium", "rct optimum", "full"]);
    assert_eq!(rows[0]["thesis_mean_seconds"], 0.0517);
    assert_eq!(rows[2]["thesis_mean_seconds"], 23.5874);
    for r in rows {
        assert!(r["mean_seconds"].as_f64().unwrap() > 0.0);
    }
    // Lengths: fast ≥ medium ≥ optimum ≥ full on average over the same queries.
    let m: Vec<f64> = rows
        .iter()
        .map(|r| r["mean_steps"].as_f64().unwrap())
        .collect();
    assert!(m[0] >= m[1] && m[1] >= m[2] && m[2] >= m[3], "{m:?}");
}

#[test]
fn stats_tallies_are_consistent() {
    let axes = vec![
        synth::axis("t1", 18, true),
        synth::axis("e1", 6, false),
        synth::axis("t2", 18, true),
        synth::axis("e2", 6, false),
    ];
    let f = file(axes, 0.25, 2);
    let r = stats::random_runs(&f.grid(), &f.occupancy, 30, 9, None).unwrap();
    let v = &r.json;
    let found = v["rct_found"].as_u64().unwrap();
    assert!(found > 0 && found <= v["connected"].as_u64().unwrap());
    // A query is counted as optimal for at least one sequence iff rct found it.
    let mult: u64 = v["optimum_multiplicity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["queries"].as_u64().unwrap())
        .sum();
    assert_eq!(mult, found);
    let seq = v["sequences"].as_array().unwrap();
    assert_eq!(seq.len(), 6);
    for s in seq {
        assert!(s["optimal"].as_u64() <= s["success"].as_u64());
    }
    // Every optimum query tries all options: circular tried = 4 circular sequences × 2 groups.
    let circ = v["options"]["circular"].as_array().unwrap();
    assert!(circ.iter().all(|o| o["tried"].as_u64().unwrap() == 8 * 30));
    let torus = v["options"]["torus"].as_array().unwrap();
    assert!(torus.iter().all(|o| o["tried"].as_u64().unwrap() == 2 * 30));
    assert_eq!(r.full.steps.len(), 30);
}

#[test]
#[ignore]
fn make_synthetic_files() {
    let dir = std::path::PathBuf::from(
        std::env::var("CONFMAP_SYNTH_DIR").unwrap_or_else(|_| "out".into()),
    );
    for (name, occ, seed) in [
        ("synth5-10", 0.10, 1),
        ("synth5-20", 0.20, 2),
        ("synth5-30", 0.30, 3),
    ] {
        file(synth::double_turret_axes(), occ, seed)
            .write(&dir.join(format!("{name}.cspace")))
            .unwrap();
    }
    let axes2 = vec![
        synth::axis("t1", 180, true),
        Axis {
            name: "e1".into(),
            min: -10.0,
            step: 2.0,
            count: 36,
            wrap: false,
        },
        synth::axis("t2", 180, true),
        Axis {
            name: "e2".into(),
            min: -10.0,
            step: 2.0,
            count: 36,
            wrap: false,
        },
    ];
    file(axes2, 0.2, 4)
        .write(&dir.join("synth2-20.cspace"))
        .unwrap();
}
