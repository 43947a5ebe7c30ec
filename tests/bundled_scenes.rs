//! The bundled scenes are what the issue asks for: Table 2.2 point counts (±30 %), a double
//! turret whose turrets turn fully at a suitable elevation but not at 0°, guns that can reach
//! each other, and the case-study configurations free.

use std::path::Path;

use confmap::cspace::Grid;
use confmap::engine::{self, cpu, BuildOptions};
use confmap::scene::Scene;

fn load(p: &str) -> Scene {
    Scene::load(Path::new(p)).unwrap()
}

#[test]
fn point_counts_follow_table_2_2() {
    let s = load("meshes/double_turret/scene.toml");
    let want = [
        ("O1", 4065),
        ("O2", 4065),
        ("O3", 4065),
        ("O5", 4065),
        ("O4", 18831),
        ("H1", 5614),
        ("H2", 5614),
        ("G1", 3624),
        ("G2", 3624),
    ];
    for (name, n) in want {
        let b = s.bodies.iter().find(|b| b.name == name).unwrap();
        let r = b.points.len() as f64 / n as f64;
        eprintln!(
            "{name}: {} points, Table 2.2 {n} ({:+.1} %)",
            b.points.len(),
            (r - 1.0) * 100.0
        );
        assert!(
            (0.7..=1.3).contains(&r),
            "{name}: {} points vs {n}",
            b.points.len()
        );
    }
    assert_eq!(
        s.axes().iter().map(|a| a.count).product::<usize>(),
        41_990_400
    );
}

#[test]
fn double_turret_geometry_is_as_the_thesis_describes() {
    let s = load("meshes/double_turret/scene_5deg.toml");
    let out = engine::build_cpu(&s, &BuildOptions::default());
    let g = Grid::new(s.axes());
    let free = |a: [f64; 4]| !out.occupancy.get(g.index(&g.snap(&a).unwrap()));
    // Turret 2 points away (+x); turret 1 turns fully at 45° elevation but not at 0°.
    let full_turn = |e1: f64| (0..72).all(|k| free([k as f64 * 5.0, e1, 90.0, 0.0]));
    assert!(full_turn(45.0), "turret 1 cannot turn fully at 45°");
    assert!(
        !full_turn(0.0),
        "turret 1 turns fully at 0°: obstacles too low"
    );
    // Symmetric for turret 2 with turret 1 pointing away (−x).
    assert!((0..72).all(|k| free([270.0, 0.0, k as f64 * 5.0, 45.0])));
    assert!(!(0..72).all(|k| free([270.0, 0.0, k as f64 * 5.0, 0.0])));
    // The guns reach each other: the G1–G2 pair collides somewhere.
    let prep = cpu::Prepared::new(&s);
    let jobs = engine::jobs_for(&s, &BuildOptions::default());
    let gg = jobs
        .iter()
        .find(|j| s.bodies[j.a].name == "G1" && s.bodies[j.b].name == "G2")
        .unwrap();
    let t = cpu::eval_pair(&s, &prep, gg, None);
    assert!(
        t.codes.iter().any(|c| c & engine::CODE_COLLIDE != 0),
        "guns never meet"
    );
    // Thesis case-study configurations (Eq. 2.18/2.19, 3.16/3.17) are free.
    for a in [
        [40.0, -10.0, 160.0, 16.0],
        [264.0, 0.0, 10.0, -10.0],
        [40.0, -10.0, 320.0, 50.0],
        [300.0, 55.0, 50.0, -5.0],
    ] {
        assert!(free(a), "{a:?} collides");
    }
}

#[test]
fn scara_and_triple_case_studies_are_free() {
    let s = load("meshes/dual_arm_scara/scene.toml");
    assert_eq!(
        s.axes().iter().map(|a| a.count).collect::<Vec<_>>(),
        vec![22, 26, 22, 26]
    );
    let out = engine::build_cpu(&s, &BuildOptions::default());
    let g = Grid::new(s.axes());
    for a in [[95.0, -70.0, 70.0, 120.0], [110.0, -120.0, 85.0, 80.0]] {
        assert!(
            !out.occupancy.get(g.index(&g.snap(&a).unwrap())),
            "SCARA {a:?} collides (Eq. 3.20/3.21)"
        );
    }
    assert!(out.occupancy.count_ones() > 0);
    let t = load("meshes/triple_turret/scene.toml");
    assert_eq!(t.groups.len(), 2);
    // Eq. 3.25/3.26 on the two pair files.
    for (gi, cfgs) in [
        (0, [[0.0, 0.0, 0.0, 0.0], [60.0, 40.0, 240.0, 10.0]]),
        (1, [[0.0, 0.0, 0.0, 0.0], [240.0, 10.0, 240.0, 0.0]]),
    ] {
        let sub = t.group_scene(&t.groups[gi]);
        let out = engine::build_cpu(&sub, &BuildOptions::default());
        let g = Grid::new(sub.axes());
        for a in cfgs {
            assert!(
                !out.occupancy.get(g.index(&g.snap(&a).unwrap())),
                "{} {a:?} collides",
                sub.name
            );
        }
        assert!(out.occupancy.count_ones() > 0);
    }
}
