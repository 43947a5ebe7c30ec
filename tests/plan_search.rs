//! Randomized acceptance tests of the planners on synthetic C-spaces (issue 4): every path
//! passes the invariant checker, `full` equals an independent BFS, `full` ≤ every rct option,
//! and fast ≥ medium ≥ optimum per query.
//!
//! Count: `CONFMAP_TEST_CASES` (default 40 C-spaces, each with several queries).

use std::collections::VecDeque;

use confmap::cspace::{Axis, Bitmap, Grid};
use confmap::plan::rct::{self, Converge, RctOptions};
use confmap::plan::{synth, FullPlanner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cases() -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40)
}

/// Plain queue BFS over linear indices with the contract's moves, written independently of
/// the planner: neighbours by explicit per-axis arithmetic.
fn bfs_len(grid: &Grid, occ: &Bitmap, s: &[usize], t: &[usize]) -> Option<usize> {
    let dims = grid.dims();
    let counts: Vec<i64> = grid.axes.iter().map(|a| a.count as i64).collect();
    let mut strides = vec![1i64; dims];
    for k in (0..dims - 1).rev() {
        strides[k] = strides[k + 1] * counts[k + 1];
    }
    let mut dist = vec![u32::MAX; grid.len()];
    let si = grid.index(s);
    let ti = grid.index(t);
    if occ.get(si) || occ.get(ti) {
        return None;
    }
    dist[si] = 0;
    let mut q = VecDeque::from([si]);
    let mut c = vec![0i64; dims];
    while let Some(u) = q.pop_front() {
        if u == ti {
            return Some(dist[u] as usize);
        }
        let mut r = u as i64;
        for k in 0..dims {
            c[k] = r / strides[k];
            r %= strides[k];
        }
        'offsets: for o in 0..3usize.pow(dims as u32) {
            let mut r = o;
            let mut i = 0i64;
            for k in 0..dims {
                let d = (r % 3) as i64 - 1;
                r /= 3;
                let mut v = c[k] + d;
                if grid.axes[k].wrap {
                    v = (v + counts[k]) % counts[k];
                } else if v < 0 || v >= counts[k] {
                    continue 'offsets;
                }
                i += v * strides[k];
            }
            let i = i as usize;
            if !occ.get(i) && dist[i] == u32::MAX {
                dist[i] = dist[u] + 1;
                q.push_back(i);
            }
        }
    }
    None
}

#[derive(Clone, Copy, Debug)]
enum Wraps {
    All,
    None,
    Mixed,
}

fn random_grid(rng: &mut ChaCha8Rng, dims: usize, wraps: Wraps) -> Grid {
    let max = match dims {
        2 => 24,
        3 => 12,
        _ => 8,
    };
    let axes: Vec<Axis> = (0..dims)
        .map(|k| {
            let wrap = match wraps {
                Wraps::All => true,
                Wraps::None => false,
                Wraps::Mixed => k % 2 == 0,
            };
            synth::axis(&format!("a{k}"), rng.random_range(2..=max), wrap)
        })
        .collect();
    Grid::new(axes)
}

#[test]
fn full_and_rct_on_random_cspaces() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x4_2025);
    let mut found = [0usize; 2];
    for case in 0..cases() {
        let dims = 2 + case % 3;
        let wraps = [Wraps::All, Wraps::None, Wraps::Mixed][(case / 3) % 3];
        let grid = random_grid(&mut rng, dims, wraps);
        let occ = synth::blobs(
            &grid,
            rng.random_range(0.05..0.45),
            (0.1, 0.35),
            rng.random(),
        );
        if occ.count_ones() == occ.len() {
            continue;
        }
        let full = FullPlanner::new(&grid, &occ);
        let cells = synth::random_free(&grid, &occ, &mut rng, 12);
        for q in cells.chunks(2) {
            let (s, t) = (&q[0], &q[1]);
            let counts: Vec<usize> = grid.axes.iter().map(|a| a.count).collect();
            let ctx = format!("case {case} dims {dims} {wraps:?} {counts:?} {s:?}→{t:?}");
            let want = bfs_len(&grid, &occ, s, t);
            let (p, _) = full.plan(s, t);
            assert_eq!(p.as_ref().map(|p| p.steps()), want, "full vs BFS, {ctx}");
            found[want.is_some() as usize] += 1;
            if let Some(p) = &p {
                p.assert_valid(&grid, &occ, s, t);
            }
            let mut lens = Vec::new();
            for c in Converge::ALL {
                let r = rct::plan(&grid, &occ, s, t, &RctOptions::thesis(dims, c)).unwrap();
                if let Some(rp) = &r.path {
                    rp.check_bitmap(&grid, &occ, s, t)
                        .unwrap_or_else(|e| panic!("rct {c:?}: {e}, {ctx}"));
                    let w = want.expect("rct found a path BFS did not");
                    assert!(
                        w <= rp.steps(),
                        "full {w} > rct {c:?} {}, {ctx}",
                        rp.steps()
                    );
                    // Every successful sequence tried, too.
                    for seq in &r.tried {
                        if let Some(st) = seq.steps {
                            assert!(w <= st, "{ctx}");
                        }
                    }
                }
                lens.push(r.path.map(|p| p.steps()));
            }
            let same =
                lens[0].is_some() == lens[1].is_some() && lens[1].is_some() == lens[2].is_some();
            assert!(
                same,
                "all options find a path or none does: {lens:?}, {ctx}"
            );
            if let [Some(f), Some(m), Some(o)] = lens[..] {
                assert!(f >= m && m >= o, "fast {f} medium {m} optimum {o}, {ctx}");
            }
        }
    }
    assert!(
        found[1] > 0 && found[0] > 0,
        "the mix has reachable and unreachable queries: {found:?}"
    );
}

#[test]
fn full_on_thesis_shaped_grid() {
    // 72×15×72×15 with ~20 % blob obstacles, against the independent BFS on a few queries.
    let grid = Grid::new(synth::double_turret_axes());
    let occ = synth::blobs(&grid, 0.2, (0.05, 0.2), 7);
    let full = FullPlanner::new(&grid, &occ);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = (cases() / 20).max(2);
    for q in synth::random_free(&grid, &occ, &mut rng, 2 * n).chunks(2) {
        let want = bfs_len(&grid, &occ, &q[0], &q[1]);
        let (p, _) = full.plan(&q[0], &q[1]);
        assert_eq!(p.as_ref().map(|p| p.steps()), want);
        if let Some(p) = p {
            p.assert_valid(&grid, &occ, &q[0], &q[1]);
        }
    }
}

#[test]
fn chains_of_random_pair_files() {
    use confmap::cspace::CSpaceFile;
    use confmap::plan::chain::{BlockMethod, Chain};
    let mut rng = ChaCha8Rng::seed_from_u64(0xC4A1);
    let mut checked = 0;
    for case in 0..(cases() / 4).max(3) {
        let turrets = 3 + case % 2;
        let counts: Vec<(usize, usize)> = (0..turrets)
            .map(|_| (rng.random_range(3..=9), rng.random_range(2..=4)))
            .collect();
        let files: Vec<(String, CSpaceFile)> = (0..turrets - 1)
            .map(|p| {
                let ax = |t: usize| -> [Axis; 2] {
                    [
                        synth::axis(&format!("t{t}"), counts[t].0, true),
                        synth::axis(&format!("e{t}"), counts[t].1, false),
                    ]
                };
                let axes: Vec<Axis> = ax(p).into_iter().chain(ax(p + 1)).collect();
                let g = Grid::new(axes.clone());
                let occ = synth::blobs(&g, rng.random_range(0.05..0.3), (0.1, 0.4), rng.random());
                (
                    format!("pair{p}"),
                    CSpaceFile::new("s", "", 5.0, None, 100.0, axes, occ, None),
                )
            })
            .collect();
        let chain = Chain::new(files).unwrap();
        let grid = chain.grid.clone();
        for _ in 0..4 {
            let pick = |rng: &mut ChaCha8Rng| -> Option<Vec<usize>> {
                (0..200)
                    .map(|_| grid.unindex(rng.random_range(0..grid.len())))
                    .find(|c| chain.is_free(c))
            };
            let (Some(s), Some(t)) = (pick(&mut rng), pick(&mut rng)) else {
                continue;
            };
            let full = chain.plan(&s, &t, &BlockMethod::Full).unwrap();
            let mut lens = vec![];
            for c in Converge::ALL {
                let r = chain
                    .plan(
                        &s,
                        &t,
                        &BlockMethod::Rct {
                            converge: c,
                            orders: None,
                        },
                    )
                    .unwrap();
                if let Some(p) = &r.path {
                    p.check(&grid, |c| chain.is_free(c), &s, &t)
                        .unwrap_or_else(|e| panic!("chain rct {c:?}: {e}"));
                    let f = full
                        .path
                        .as_ref()
                        .expect("full finds what rct finds")
                        .steps();
                    assert!(f <= p.steps());
                }
                lens.push(r.path.map(|p| p.steps()));
            }
            if let Some(p) = &full.path {
                p.check(&grid, |c| chain.is_free(c), &s, &t).unwrap();
                checked += 1;
            }
            assert!(lens.iter().all(|l| l.is_some() == lens[0].is_some()));
            if let [Some(f), Some(m), Some(o)] = lens[..] {
                assert!(f >= m && m >= o, "{f} {m} {o}");
            }
        }
    }
    assert!(checked > 0);
}

#[test]
fn full_on_multi_block_grids() {
    // Grids of tens of thousands of cells: many activity blocks of the bit-parallel search,
    // with wrap and non-wrap axes at every position, against the independent BFS.
    let mut rng = ChaCha8Rng::seed_from_u64(0xB10C);
    for case in 0..(cases() / 4).max(4) {
        let dims = 2 + case % 3;
        let (lo, hi) = match dims {
            2 => (60, 220),
            3 => (12, 40),
            _ => (6, 16),
        };
        let axes: Vec<Axis> = (0..dims)
            .map(|k| {
                synth::axis(
                    &format!("a{k}"),
                    rng.random_range(lo..=hi),
                    rng.random_bool(0.5),
                )
            })
            .collect();
        let grid = Grid::new(axes);
        let occ = synth::blobs(&grid, rng.random_range(0.1..0.4), (0.05, 0.3), rng.random());
        let full = FullPlanner::new(&grid, &occ);
        for q in synth::random_free(&grid, &occ, &mut rng, 8).chunks(2) {
            let want = bfs_len(&grid, &occ, &q[0], &q[1]);
            let (p, _) = full.plan(&q[0], &q[1]);
            let counts: Vec<usize> = grid.axes.iter().map(|a| a.count).collect();
            assert_eq!(
                p.as_ref().map(|p| p.steps()),
                want,
                "case {case} {counts:?} {:?}→{:?}",
                q[0],
                q[1]
            );
            if let Some(p) = p {
                p.assert_valid(&grid, &occ, &q[0], &q[1]);
            }
        }
    }
}

#[test]
fn slab_layout_equals_flat_and_bfs() {
    // The slab layout of large grids (full.rs `Slabs`) forced on small random 3-D to 6-D grids
    // whose trailing axes fill whole words: the same path as the flat layout, of BFS length.
    let mut rng = ChaCha8Rng::seed_from_u64(0x51AB);
    // Slabs of one or two words, and of 12 to 16 words, where a short wrap shift is fused into
    // the one pass of its axis (full.rs `dilate_words`).
    let inners: [&[usize]; 9] = [
        &[64],
        &[8, 8],
        &[4, 16],
        &[2, 4, 8],
        &[2, 4, 2, 4],
        &[4, 32],
        &[16, 64],
        &[3, 5, 64],
        &[32, 24],
    ];
    let mut checked = [0usize; 2];
    for case in 0..cases() {
        let inner = inners[case % inners.len()];
        let n_outer = 1 + rng.random_range(0..(6 - inner.len()).clamp(1, 3));
        let mut counts: Vec<usize> = (0..n_outer).map(|_| rng.random_range(1..=6)).collect();
        counts.extend_from_slice(inner);
        let axes: Vec<Axis> = counts
            .iter()
            .enumerate()
            .map(|(k, &c)| synth::axis(&format!("a{k}"), c, rng.random_bool(0.5)))
            .collect();
        let grid = Grid::new(axes);
        let occ = synth::blobs(&grid, rng.random_range(0.05..0.6), (0.1, 0.4), rng.random());
        if occ.count_ones() == occ.len() {
            continue;
        }
        let flat = FullPlanner::with_layout(&grid, &occ, None);
        let slab = FullPlanner::with_layout(&grid, &occ, Some(inner.len()));
        for q in synth::random_free(&grid, &occ, &mut rng, 8).chunks(2) {
            let (s, t) = (&q[0], &q[1]);
            let ctx = format!("case {case} {:?} {s:?}→{t:?}", grid.axes);
            let want = bfs_len(&grid, &occ, s, t);
            let (pf, sf) = flat.plan(s, t);
            let (ps, ss) = slab.plan(s, t);
            assert_eq!(ps.as_ref().map(|p| p.steps()), want, "slab vs BFS, {ctx}");
            assert_eq!(
                pf.as_ref().map(|p| &p.cells),
                ps.as_ref().map(|p| &p.cells),
                "slab vs flat path, {ctx}"
            );
            assert_eq!(sf.layers, ss.layers, "{ctx}");
            if let Some(p) = &ps {
                p.assert_valid(&grid, &occ, s, t);
            }
            checked[want.is_some() as usize] += 1;
        }
    }
    // Reachable and unreachable queries both occur in the mix.
    assert!(checked[1] > 0 && checked[0] > 0, "{checked:?}");
}
