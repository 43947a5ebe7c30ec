//! Aligned multi-turret chains (thesis §3.3/§3.4): `n − 1` fixed 4-D pair C-spaces
//! `(C_{i,i+1})^fix` over `[t_i, e_i, t_{i+1}, e_{i+1}]`, live C-spaces by superposition
//! (Alg. 3.3 SuperPos, Eq. 3.22–3.24) and uppersequences (Table 3.4, generalised).
//!
//! Uppersequences for `n` turrets: the turrets are split into consecutive blocks of one or two
//! turrets with as many pairs as possible (`⌊n/2⌋`), and every order of the blocks is one
//! uppersequence. The blocks of a split are listed pairs first, then the other orders in
//! lexicographic order; splits are listed by the position of their first pair. For 3 turrets
//! this is Table 3.4: (1-2, 3), (3, 1-2), (2-3, 1), (1, 2-3). A pair block is planned in 4-D
//! (Alg. 3.1, or `full`), a single turret in 2-D, each on its live C-space with the other
//! turrets where the blocks before left them (at their targets) or at their starts.
//!
//! Converging options across uppersequences mirror Alg. 3.1 line 8: fast and medium take the
//! first uppersequence whose blocks all succeed (each block planned with that option); optimum
//! and `full` try every uppersequence and keep the shortest. `full` is exact within each
//! block's live C-space; it does not search the joint 2n-D grid (1.3·10⁹ cells for three 5°
//! turrets).

use super::full::FullPlanner;
use super::path::Path;
use super::rct::{self, Converge, RctOptions};
use crate::cspace::{Axis, Bitmap, CSpaceFile, Grid};
use crate::error::{Error, Result};

/// A validated chain of pair files.
#[derive(Debug)]
pub struct Chain {
    /// The pair files, in chain order, with the names used in messages.
    pub files: Vec<(String, CSpaceFile)>,
    /// The full grid: `[t_1, e_1, t_2, e_2, …]`.
    pub grid: Grid,
}

/// One uppersequence: its 1-based number and its blocks of turrets (0-based).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UpperSequence {
    pub number: usize,
    pub blocks: Vec<Vec<usize>>,
}

/// How to plan each block.
#[derive(Clone, Debug)]
pub enum BlockMethod {
    Full,
    Rct {
        converge: Converge,
        orders: Option<RctOptions>,
    },
}

/// A block of turrets (0-based) and, for rct, the sequence its plan used.
pub type Block = (Vec<usize>, Option<usize>);

/// A chain plan's result.
#[derive(Clone, Debug)]
pub struct ChainResult {
    pub path: Option<Path>,
    pub upper_sequence: Option<usize>,
    /// Per block of the chosen uppersequence: turrets (0-based) and, for rct, the sequence.
    pub blocks: Vec<Block>,
    /// Uppersequences tried, with their total moves when they succeeded.
    pub tried: Vec<(usize, Option<usize>)>,
}

/// Same name and grid (min, step, count, wrap).
pub(crate) fn same_axis(a: &Axis, b: &Axis) -> bool {
    a.name == b.name
        && a.count == b.count
        && a.wrap == b.wrap
        && (a.min - b.min).abs() < 1e-9
        && (a.step - b.step).abs() < 1e-9
}

pub(crate) fn fmt_axes(a: &[Axis]) -> String {
    a.iter()
        .map(|x| {
            format!(
                "{}(min {}, step {}, count {}, wrap {})",
                x.name, x.min, x.step, x.count, x.wrap
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl Chain {
    /// Validate the chain: every file has 4 axes, file `i+1`'s first two axes are file `i`'s
    /// last two (same names and grids), and no axis name repeats elsewhere.
    pub fn new(files: Vec<(String, CSpaceFile)>) -> Result<Chain> {
        if files.len() < 2 {
            return Err(Error::input(
                "a chain needs at least two pair files (FILE_A,FILE_B,…)",
            ));
        }
        for (name, f) in &files {
            if f.header.axes.len() != 4 {
                return Err(Error::input(format!(
                    "{name}: a chain file is a 4-D pair C-space [t_i, e_i, t_i+1, e_i+1]; it has {} axes",
                    f.header.axes.len()
                )));
            }
        }
        let mut axes: Vec<Axis> = files[0].1.header.axes.clone();
        for w in files.windows(2) {
            let (an, a) = (&w[0].0, &w[0].1.header.axes);
            let (bn, b) = (&w[1].0, &w[1].1.header.axes);
            if !(same_axis(&a[2], &b[0]) && same_axis(&a[3], &b[1])) {
                return Err(Error::input(format!(
                    "chain files of different grids: the shared turret's axes differ: {an} ends with [{}], {bn} starts with [{}]",
                    fmt_axes(&a[2..]),
                    fmt_axes(&b[..2])
                )));
            }
            axes.extend_from_slice(&b[2..]);
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.name == a.name) {
                return Err(Error::input(format!(
                    "chain: axis name `{}` appears for two turrets",
                    a.name
                )));
            }
        }
        Ok(Chain {
            files,
            grid: Grid::new(axes),
        })
    }

    /// Number of turrets.
    pub fn turrets(&self) -> usize {
        self.files.len() + 1
    }

    /// Cell of pair file `p` (turrets p, p+1) from a full cell.
    fn pair_cell(cell: &[usize], p: usize) -> [usize; 4] {
        [
            cell[2 * p],
            cell[2 * p + 1],
            cell[2 * p + 2],
            cell[2 * p + 3],
        ]
    }

    /// Free in every pair file.
    pub fn is_free(&self, cell: &[usize]) -> bool {
        self.files.iter().enumerate().all(|(p, (_, f))| {
            let g = f.grid();
            !f.occupancy.get(g.index(&Self::pair_cell(cell, p)))
        })
    }

    /// Pair files (index, name) in which `cell` collides.
    pub fn colliding(&self, cell: &[usize]) -> Vec<usize> {
        (0..self.files.len())
            .filter(|&p| {
                let f = &self.files[p].1;
                f.occupancy.get(f.grid().index(&Self::pair_cell(cell, p)))
            })
            .collect()
    }

    /// Smallest clearance over the pair files at `cell`, when every file has a clearance section.
    pub fn clearance(&self, cell: &[usize]) -> Option<f32> {
        let mut m = f32::INFINITY;
        for (p, (_, f)) in self.files.iter().enumerate() {
            m = m.min(f.clearance_at(f.grid().index(&Self::pair_cell(cell, p)))?);
        }
        Some(m)
    }

    /// The uppersequences (module docs).
    pub fn upper_sequences(&self) -> Vec<UpperSequence> {
        upper_sequences(self.turrets())
    }

    /// Alg. 3.3 SuperPos: the live C-space of `block` (one turret or an adjacent pair) with the
    /// other turrets at `current`: the block's fixed C-space (a pair file, or for a single
    /// turret nothing) OR-ed with the 2-D sections of the neighbouring pair files at the
    /// neighbouring turrets' current positions.
    pub fn live(&self, block: &[usize], current: &[usize]) -> (Grid, Bitmap) {
        let first = block[0];
        let last = block[block.len() - 1];
        let axes: Vec<Axis> = block
            .iter()
            .flat_map(|&t| self.grid.axes[2 * t..2 * t + 2].to_vec())
            .collect();
        let grid = Grid::new(axes);
        let mut occ = if block.len() == 2 {
            self.files[first].1.occupancy.clone() // Alg. 3.3 line 3
        } else {
            Bitmap::new(grid.len())
        };
        // A 2-D section of pair file p over one of its turrets, the other fixed at `current`.
        let temp = |p: usize, free_turret_is_second: bool| -> Vec<bool> {
            let f = &self.files[p].1;
            let g = f.grid();
            let mut cell = Self::pair_cell(current, p);
            let (c0, c1) = (g.axes[0].count, g.axes[1].count);
            let (d0, d1) = (g.axes[2].count, g.axes[3].count);
            let mut out = Vec::new();
            if free_turret_is_second {
                for i in 0..d0 {
                    for j in 0..d1 {
                        cell[2] = i;
                        cell[3] = j;
                        out.push(f.occupancy.get(g.index(&cell)));
                    }
                }
            } else {
                for i in 0..c0 {
                    for j in 0..c1 {
                        cell[0] = i;
                        cell[1] = j;
                        out.push(f.occupancy.get(g.index(&cell)));
                    }
                }
            }
            out
        };
        // Alg. 3.3 lines 1, 4–8: the pair before the block, sectioned at turret first−1.
        let before = (first > 0).then(|| temp(first - 1, true));
        // Alg. 3.3 lines 2, 9–13: the pair after the block, sectioned at turret last+1.
        let after = (last + 1 < self.turrets()).then(|| temp(last, false));
        let per = grid.axes[grid.dims() - 2].count * grid.axes[grid.dims() - 1].count; // cells of the last turret
        for i in 0..grid.len() {
            let (hi, lo) = if block.len() == 2 {
                (i / per, i % per)
            } else {
                (i, i)
            };
            let hit =
                before.as_ref().is_some_and(|b| b[hi]) || after.as_ref().is_some_and(|a| a[lo]);
            if hit {
                occ.set(i, true);
            }
        }
        (grid, occ)
    }

    /// Plan from `start` to `target` (full cells) over the uppersequences.
    pub fn plan(
        &self,
        start: &[usize],
        target: &[usize],
        method: &BlockMethod,
    ) -> Result<ChainResult> {
        let mut best: Option<(usize, Path, Vec<Block>)> = None;
        let mut tried = Vec::new();
        let stop_first = matches!(
            method,
            BlockMethod::Rct {
                converge: Converge::Fast | Converge::Medium,
                ..
            }
        );
        for us in self.upper_sequences() {
            let mut cur = start.to_vec();
            let mut cells = vec![cur.clone()];
            let mut blocks = Vec::new();
            let mut ok = true;
            for block in &us.blocks {
                let (grid, occ) = self.live(block, &cur);
                let sub = |c: &[usize]| -> Vec<usize> {
                    block
                        .iter()
                        .flat_map(|&t| [c[2 * t], c[2 * t + 1]])
                        .collect()
                };
                let (s, t) = (sub(&cur), sub(target));
                let (path, seq) = match method {
                    BlockMethod::Full => (FullPlanner::new(&grid, &occ).plan(&s, &t).0, None),
                    BlockMethod::Rct { converge, orders } => {
                        let o = match orders {
                            Some(o) if grid.dims() == 4 => RctOptions {
                                converge: *converge,
                                ..o.clone()
                            },
                            _ => RctOptions::thesis(grid.dims(), *converge),
                        };
                        let r = rct::plan(&grid, &occ, &s, &t, &o)?;
                        (r.path, r.sequence)
                    }
                };
                let Some(path) = path else {
                    ok = false;
                    break;
                };
                for c in path.cells.iter().skip(1) {
                    for (n, &tur) in block.iter().enumerate() {
                        cur[2 * tur] = c[2 * n];
                        cur[2 * tur + 1] = c[2 * n + 1];
                    }
                    cells.push(cur.clone());
                }
                blocks.push((block.clone(), seq));
            }
            let steps = ok.then(|| cells.len() - 1);
            tried.push((us.number, steps));
            if let Some(st) = steps {
                if best.as_ref().is_none_or(|(_, p, _)| st < p.steps()) {
                    best = Some((us.number, Path::new(cells), blocks));
                }
                if stop_first {
                    break;
                }
            }
        }
        Ok(match best {
            Some((n, p, b)) => ChainResult {
                path: Some(p),
                upper_sequence: Some(n),
                blocks: b,
                tried,
            },
            None => ChainResult {
                path: None,
                upper_sequence: None,
                blocks: vec![],
                tried,
            },
        })
    }
}

/// Uppersequences of `n` turrets (module docs).
pub fn upper_sequences(n: usize) -> Vec<UpperSequence> {
    let pairs = n / 2;
    let mut splits: Vec<Vec<Vec<usize>>> = Vec::new();
    fn rec(
        i: usize,
        n: usize,
        pairs_left: usize,
        cur: &mut Vec<Vec<usize>>,
        out: &mut Vec<Vec<Vec<usize>>>,
    ) {
        if i == n {
            if pairs_left == 0 {
                out.push(cur.clone());
            }
            return;
        }
        if pairs_left > 0 && i + 1 < n {
            cur.push(vec![i, i + 1]);
            rec(i + 2, n, pairs_left - 1, cur, out);
            cur.pop();
        }
        cur.push(vec![i]);
        rec(i + 1, n, pairs_left, cur, out);
        cur.pop();
    }
    rec(0, n, pairs, &mut Vec::new(), &mut splits);
    let mut out = Vec::new();
    for split in splits {
        // Pairs first (stable), then every other order lexicographically.
        let mut base = split.clone();
        base.sort_by_key(|b| std::cmp::Reverse(b.len()));
        let mut idx: Vec<usize> = (0..base.len()).collect();
        loop {
            out.push(UpperSequence {
                number: out.len() + 1,
                blocks: idx.iter().map(|&k| base[k].clone()).collect(),
            });
            if !next_permutation(&mut idx) {
                break;
            }
        }
    }
    out
}

fn next_permutation(v: &mut [usize]) -> bool {
    let n = v.len();
    if n < 2 {
        return false;
    }
    let mut i = n - 1;
    while i > 0 && v[i - 1] >= v[i] {
        i -= 1;
    }
    if i == 0 {
        return false;
    }
    let mut j = n - 1;
    while v[j] <= v[i - 1] {
        j -= 1;
    }
    v.swap(i - 1, j);
    v[i..].reverse();
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_3_4_uppersequences() {
        let u = upper_sequences(3);
        let b: Vec<Vec<Vec<usize>>> = u.iter().map(|x| x.blocks.clone()).collect();
        assert_eq!(
            b,
            vec![
                vec![vec![0, 1], vec![2]],
                vec![vec![2], vec![0, 1]],
                vec![vec![1, 2], vec![0]],
                vec![vec![0], vec![1, 2]],
            ]
        );
        assert_eq!(upper_sequences(4).len(), 2);
        assert_eq!(upper_sequences(2).len(), 1);
        assert_eq!(upper_sequences(5).len(), 18);
    }

    #[test]
    fn superpos_live_space_is_exactly_the_chain_constraint() {
        use crate::plan::synth;
        let ax = |t: usize, c: usize| {
            [
                synth::axis(&format!("t{t}"), c, true),
                synth::axis(&format!("e{t}"), 3, false),
            ]
        };
        let counts = [5, 4, 6, 3];
        let files: Vec<(String, CSpaceFile)> = (0..3)
            .map(|p| {
                let axes: Vec<Axis> = ax(p, counts[p])
                    .into_iter()
                    .chain(ax(p + 1, counts[p + 1]))
                    .collect();
                let g = Grid::new(axes.clone());
                let occ = synth::blobs(&g, 0.3, (0.1, 0.4), p as u64 + 1);
                (
                    format!("p{p}"),
                    CSpaceFile::new("s", "", 5.0, None, 100.0, axes, occ, None),
                )
            })
            .collect();
        let chain = Chain::new(files).unwrap();
        let g = &chain.grid;
        let mut tested = 0;
        for (n, cur) in (0..g.len()).step_by(97).map(|i| g.unindex(i)).enumerate() {
            for block in [
                vec![0, 1],
                vec![1, 2],
                vec![2, 3],
                vec![0],
                vec![1],
                vec![3],
            ] {
                // Pairs that do not touch the block must be free at `cur`.
                let untouched =
                    (0..3).filter(|&p| !block.contains(&p) && !block.contains(&(p + 1)));
                let ok = untouched.into_iter().all(|p| {
                    let f = &chain.files[p].1;
                    !f.occupancy.get(f.grid().index(&Chain::pair_cell(&cur, p)))
                });
                if !ok {
                    continue;
                }
                let (lg, lo) = chain.live(&block, &cur);
                for i in 0..lg.len() {
                    let sub = lg.unindex(i);
                    let mut c = cur.clone();
                    for (k, &t) in block.iter().enumerate() {
                        c[2 * t] = sub[2 * k];
                        c[2 * t + 1] = sub[2 * k + 1];
                    }
                    assert_eq!(
                        lo.get(i),
                        !chain.is_free(&c),
                        "block {block:?} at {cur:?} cell {sub:?} (n {n})"
                    );
                    tested += 1;
                }
            }
        }
        assert!(tested > 1000);
    }
}
