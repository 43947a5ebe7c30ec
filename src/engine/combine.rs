//! Folding pair tables into the full C-space: a configuration collides iff some pair does
//! (OR of codes), and its clearance is the minimum over pairs (contract §1).
//!
//! A table on joints `S` is broadcast into a table on `T ⊇ S` row by row along `T`'s last
//! axis: the row is either a contiguous run of the `S` table (when `S` has that axis too) or a
//! single value repeated. Tables are folded into their smallest superset first, so the big
//! full-grid pass happens only for the maximal joint sets.

use rayon::prelude::*;

use super::pairs::sub_grid;
use super::PairTable;
use crate::scene::Scene;

/// Broadcast `src` (joints ⊆ `dst.joints`) into `dst`: codes OR, clearance min.
pub fn broadcast_into(scene: &Scene, src: &PairTable, dst: &mut PairTable) {
    let dj = &dst.joints;
    if dj.is_empty() {
        // 0-D tables: a single configuration.
        dst.codes[0] |= src.codes[0];
        if let (Some(d), Some(s)) = (dst.clearance.as_mut(), src.clearance.as_ref()) {
            d[0] = d[0].min(s[0]);
        }
        return;
    }
    let last = *dj.last().unwrap();
    let row_len = scene.joints[last].axis.count;
    let prefix: Vec<usize> = dj[..dj.len() - 1].to_vec();
    let has_last = src.joints.contains(&last);
    // A dst row is one configuration of the prefix joints; `row_src` maps it to the index of
    // its row start in src (stride 0 for prefix joints src does not have).
    let pg = sub_grid(scene, &prefix);
    let src_strides: Vec<usize> = {
        let sg = sub_grid(scene, &src.joints);
        prefix
            .iter()
            .map(|j| {
                src.joints
                    .iter()
                    .position(|x| x == j)
                    .map_or(0, |k| sg.stride(k))
            })
            .collect()
    };
    let row_src = |r: usize| -> usize {
        if prefix.is_empty() {
            return 0;
        }
        let mut rem = r;
        let mut o = 0;
        #[allow(clippy::needless_range_loop)]
        for k in 0..prefix.len() {
            let s = pg.stride(k);
            o += (rem / s) * src_strides[k];
            rem %= s;
        }
        o
    };
    dst.codes
        .par_chunks_mut(row_len)
        .enumerate()
        .for_each(|(r, row)| {
            let o = row_src(r);
            if has_last {
                for (d, s) in row.iter_mut().zip(&src.codes[o..o + row_len]) {
                    *d |= *s;
                }
            } else {
                let s = src.codes[o];
                if s != 0 {
                    row.iter_mut().for_each(|d| *d |= s);
                }
            }
        });
    if let (Some(dc), Some(sc)) = (dst.clearance.as_mut(), src.clearance.as_ref()) {
        dc.par_chunks_mut(row_len).enumerate().for_each(|(r, row)| {
            let o = row_src(r);
            if has_last {
                for (d, s) in row.iter_mut().zip(&sc[o..o + row_len]) {
                    *d = d.min(*s);
                }
            } else {
                let s = sc[o];
                row.iter_mut().for_each(|d| *d = d.min(s));
            }
        });
    }
}

/// Fold all pair tables into one table over `all` joints (sorted, the full grid), one code
/// byte a configuration (the builds use [`super::fold_bits`], which never holds that table).
pub fn fold(scene: &Scene, tables: Vec<PairTable>, all: &[usize], cap: Option<f32>) -> PairTable {
    let mut merged = reduce(scene, tables);
    let full_idx = merged.iter().position(|t| t.joints.as_slice() == all);
    let mut full = match full_idx {
        Some(k) => merged.remove(k),
        None => {
            let n = all.iter().map(|&j| scene.joints[j].axis.count).product();
            PairTable {
                joints: all.to_vec(),
                codes: vec![0; n],
                clearance: cap.map(|c| vec![c; n]),
                pair: None,
            }
        }
    };
    for t in &merged {
        broadcast_into(scene, t, &mut full);
    }
    full
}

/// Merge tables on identical joint sets, then fold each into its smallest proper superset:
/// what is left are the tables on maximal joint sets, the only ones the full-grid pass reads.
pub fn reduce(scene: &Scene, tables: Vec<PairTable>) -> Vec<PairTable> {
    reduce_into(scene, tables, |_| true)
}

/// [`reduce`], except that nothing is folded into a table over every joint of the scene: the
/// fold into bits ([`super::fold_bits`]) reads such sources chunk by chunk, where broadcasting
/// them into the full-grid table first costs a pass over all of it and the first touch of
/// every page it had left untouched (W1: two passes over the 42 MB gun–gun table, most of it
/// settled free by blocks and never written: 55–60 ms of the 70 ms fold).
pub fn reduce_below_full(scene: &Scene, tables: Vec<PairTable>) -> Vec<PairTable> {
    let dims = scene.joints.len();
    reduce_into(scene, tables, |t| t.joints.len() < dims)
}

/// [`reduce`] folding only into supersets `absorbs` accepts.
fn reduce_into(
    scene: &Scene,
    mut tables: Vec<PairTable>,
    absorbs: impl Fn(&PairTable) -> bool,
) -> Vec<PairTable> {
    tables.sort_by(|a, b| a.joints.cmp(&b.joints));
    let mut merged: Vec<PairTable> = Vec::new();
    for t in tables {
        match merged.last_mut() {
            Some(m) if m.joints == t.joints => {
                m.pair = None;
                m.codes
                    .par_iter_mut()
                    .zip(&t.codes)
                    .for_each(|(a, b)| *a |= *b);
                if let (Some(a), Some(b)) = (m.clearance.as_mut(), t.clearance.as_ref()) {
                    a.par_iter_mut().zip(b).for_each(|(x, y)| *x = x.min(*y));
                }
            }
            _ => merged.push(t),
        }
    }
    // Smallest first; fold each into its smallest proper superset.
    merged.sort_by_key(|t| t.codes.len());
    let mut i = 0;
    while i < merged.len() {
        let sup = (i + 1..merged.len())
            .filter(|&k| {
                absorbs(&merged[k])
                    && merged[i]
                        .joints
                        .iter()
                        .all(|j| merged[k].joints.contains(j))
            })
            .min_by_key(|&k| merged[k].codes.len());
        match sup {
            Some(k) => {
                let src = merged.remove(i);
                let k = k - 1;
                merged[k].pair = None;
                broadcast_into(scene, &src, &mut merged[k]);
            }
            _ => i += 1,
        }
    }
    merged
}
