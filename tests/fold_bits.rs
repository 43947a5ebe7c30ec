//! The bit fold (`engine::fold_bits`) against the byte fold it replaces (`combine::fold` +
//! `pack_codes`): same bits, band count and clearance, on seeded random tables over random
//! joint subsets of the 6-D triple-turret grid shrunk to small random counts, with tiny chunks
//! (rows, chunk seams and odometer carries all hit), and on the real pair tables of the 5°
//! double turret. `CONFMAP_TEST_CASES` scales the count.

mod common;

use confmap::engine::{self, combine, fold_bits, pairs::sub_grid, PairTable};
use confmap::scene::Scene;
use half::f16;
use rand::{Rng, SeedableRng};

fn compare(scene: &Scene, tables: Vec<PairTable>, cap: Option<f32>, chunk: usize, what: &str) {
    let all: Vec<usize> = (0..scene.joints.len()).collect();
    let want = combine::fold(scene, tables.clone(), &all, cap);
    let (want_bits, want_band) = engine::pack_codes(&want.codes);
    let got =
        fold_bits::fold_bits_chunked(scene, tables, cap, &indicatif::ProgressBar::hidden(), chunk);
    got.occupancy.check().unwrap();
    assert!(got.occupancy == want_bits, "{what}: bits");
    assert_eq!(got.band, want_band, "{what}: band");
    if let Some(cap) = cap {
        let w: Vec<u16> = want
            .clearance
            .unwrap()
            .iter()
            .map(|d| f16::from_f32(d.min(cap)).to_bits())
            .collect();
        let g: Vec<u16> = got.clearance.unwrap().iter().map(|x| x.to_bits()).collect();
        assert_eq!(g, w, "{what}: clearance");
    }
}

#[test]
fn random_tables_on_random_grids() {
    let base = Scene::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("meshes/triple_turret/scene_6d.toml"),
    )
    .unwrap();
    for seed in 0..common::cases(60) as u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut scene = base.clone();
        let dims = rng.random_range(1..=6usize);
        scene.joints.truncate(dims);
        for j in &mut scene.joints {
            j.axis.count = rng.random_range(1..=9);
        }
        let cap = rng.random_bool(0.5).then_some(50.0f32);
        let tables: Vec<PairTable> = (0..rng.random_range(1..8))
            .map(|_| {
                let joints: Vec<usize> = (0..dims).filter(|_| rng.random_bool(0.5)).collect();
                let n = sub_grid(&scene, &joints).len();
                PairTable {
                    joints,
                    codes: (0..n)
                        .map(|_| {
                            if rng.random_bool(0.2) {
                                rng.random_range(0..8)
                            } else {
                                0
                            }
                        })
                        .collect(),
                    clearance: cap.map(|c| (0..n).map(|_| rng.random_range(0.0..c)).collect()),
                    pair: None,
                }
            })
            .collect();
        let chunk = [1usize, 64, 100, 1 << 16][rng.random_range(0..4)];
        compare(&scene, tables, cap, chunk, &format!("seed {seed}"));
    }
}

#[test]
fn real_pair_tables_of_the_5deg_double_turret() {
    let scene = Scene::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("meshes/double_turret/scene_5deg.toml"),
    )
    .unwrap();
    let prep = engine::cpu::Prepared::new(&scene);
    for cap in [None, Some(scene.clearance_cap as f32)] {
        let opts = engine::BuildOptions {
            clearance: cap.is_some(),
            ..Default::default()
        };
        let tables: Vec<PairTable> = engine::jobs_for(&scene, &opts)
            .iter()
            .map(|j| engine::cpu::eval_pair(&scene, &prep, j, cap))
            .collect();
        for chunk in [64, 1 << 16] {
            compare(
                &scene,
                tables.clone(),
                cap,
                chunk,
                &format!("cap {cap:?} chunk {chunk}"),
            );
        }
    }
}
