//! `--method rct`: thesis Algorithm 3.1 (4-D path planning by two 2-D sections) and
//! Algorithm 3.2 (RCT_PP: rectangular / circular / torus sections by tiling, Eq. 3.13/3.14),
//! with the converging options of §3.2.1.
//!
//! Generalisation beyond 4 axes of Table 3.2: a *sequence* splits the axes into a first and a
//! second driven group, each of at most two axes; the first group is planned on the section at
//! the other axes' start values, the second on the section at the first group's target values
//! (Alg. 3.1 line 3). For 4 axes the splits are Table 3.2's six sequences, numbered as there
//! (pairs with axis 1 in partner order, each followed by its mirror); for 3 axes a pair and a
//! single axis, in both orders (6 sequences); for 1 or 2 axes one sequence. More than 4 axes
//! cannot be split into two groups of at most two: use a chain (§3.3) or `--method full`.
//!
//! Converging options (§3.2.1, Alg. 3.1 line 8, Alg. 3.2 line 7):
//! - **fast** (`ConvOpt = 2`): within a section the first successful option ends the option
//!   loop; the first sequence whose two groups both succeed ends the sequence loop.
//! - **medium** (`ConvOpt = 1`): every option of a section is tried and the shortest kept; the
//!   first sequence whose two groups both succeed ends the sequence loop.
//! - **optimum** (`ConvOpt = 0`): every option of every sequence; the shortest total.
//!
//! Ordering guarantee: fast and medium stop at the same sequence (a section succeeds in fast
//! mode iff some option succeeds, which is medium's success test), where medium keeps per group
//! the shortest option and fast the first one; optimum minimises over a superset. A* is exact
//! on each tiled map, so per query `fast ≥ medium ≥ optimum` in moves.

use super::astar::AStar;
use super::path::Path;
use super::section::{Section, Shape};
use crate::cspace::{Bitmap, Grid};
use crate::error::{Error, Result};

/// Converging option (§3.2.1); the thesis's `ConvOpt` is 2, 1, 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Converge {
    Fast,
    Medium,
    Optimum,
}

impl Converge {
    /// All three, in the thesis's order.
    pub const ALL: [Converge; 3] = [Converge::Fast, Converge::Medium, Converge::Optimum];

    /// Parse `fast|medium|optimum`.
    pub fn parse(s: &str) -> Result<Converge> {
        match s {
            "fast" => Ok(Converge::Fast),
            "medium" => Ok(Converge::Medium),
            "optimum" => Ok(Converge::Optimum),
            _ => Err(Error::input(format!(
                "--converge: `{s}` is not one of fast, medium, optimum"
            ))),
        }
    }
    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Converge::Fast => "fast",
            Converge::Medium => "medium",
            Converge::Optimum => "optimum",
        }
    }
}

/// A sequence (Table 3.2): the first and second driven axis groups (0-based axis numbers).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sequence {
    /// 1-based number, as in Table 3.2 for 4 axes.
    pub number: usize,
    pub first: Vec<usize>,
    pub second: Vec<usize>,
}

/// The sequences of an `dims`-axis C-space (module docs), in their numbering order.
pub fn sequences(dims: usize) -> Result<Vec<Sequence>> {
    let mut out = Vec::new();
    let mut push = |first: Vec<usize>, second: Vec<usize>| {
        let number = out.len() + 1;
        out.push(Sequence {
            number,
            first,
            second,
        });
    };
    match dims {
        1 => push(vec![0], vec![]),
        2 => push(vec![0, 1], vec![]),
        3 => {
            for (p, q) in [([0, 1], 2), ([0, 2], 1), ([1, 2], 0)] {
                push(p.to_vec(), vec![q]);
                push(vec![q], p.to_vec());
            }
        }
        4 => {
            for partner in 1..4 {
                let p = vec![0, partner];
                let q: Vec<usize> = (1..4).filter(|&k| k != partner).collect();
                push(p.clone(), q.clone());
                push(q, p);
            }
        }
        _ => {
            return Err(Error::input(format!(
                "--method rct splits the axes into two driven groups of at most two (thesis \
                 §3.1.1); this C-space has {dims} axes: use --method full or a chain of pair files"
            )))
        }
    }
    Ok(out)
}

/// Orders of sequences and options (§3.2.1) and the converging option.
#[derive(Clone, Debug)]
pub struct RctOptions {
    pub converge: Converge,
    /// Sequence numbers in search order.
    pub sequence_order: Vec<usize>,
    /// Circular options 1..=3 in search order.
    pub circular_order: Vec<usize>,
    /// Torus options 1..=9 in search order.
    pub torus_order: Vec<usize>,
}

/// §3.2.1's sequence order from the random runs (4 axes): 1, 2, 5, 4, 3, 6.
pub const THESIS_SEQUENCE_ORDER: [usize; 6] = [1, 2, 5, 4, 3, 6];
/// §3.2.1's circular option order: 2, 1, 3.
pub const THESIS_CIRCULAR_ORDER: [usize; 3] = [2, 1, 3];
/// §3.2.1's torus option order: 5, 6, 2, 8, 4, 7, 3, 1, 9.
pub const THESIS_TORUS_ORDER: [usize; 9] = [5, 6, 2, 8, 4, 7, 3, 1, 9];

impl RctOptions {
    /// The thesis's orders (§3.2.1) for a `dims`-axis C-space; other axis counts search their
    /// sequences in numbering order.
    pub fn thesis(dims: usize, converge: Converge) -> RctOptions {
        let sequence_order = if dims == 4 {
            THESIS_SEQUENCE_ORDER.to_vec()
        } else {
            (1..=sequences(dims).map_or(0, |s| s.len())).collect()
        };
        RctOptions {
            converge,
            sequence_order,
            circular_order: THESIS_CIRCULAR_ORDER.to_vec(),
            torus_order: THESIS_TORUS_ORDER.to_vec(),
        }
    }

    /// Check that each order is a permutation of its range (`what` names the flag).
    pub fn validate(&self, dims: usize) -> Result<()> {
        let n = sequences(dims)?.len();
        perm(&self.sequence_order, n, "--sequences")?;
        perm(&self.circular_order, 3, "--circular-order")?;
        perm(&self.torus_order, 9, "--torus-order")
    }
}

fn perm(v: &[usize], n: usize, what: &str) -> Result<()> {
    let mut seen = vec![false; n + 1];
    for &x in v {
        if x == 0 || x > n || seen[x] {
            return Err(Error::input(format!(
                "{what}: {v:?} must list distinct numbers from 1 to {n}"
            )));
        }
        seen[x] = true;
    }
    if v.is_empty() {
        return Err(Error::input(format!("{what}: empty")));
    }
    Ok(())
}

/// One option of one section: its number (Alg. 3.2 loop order, `(i−1)·j_end + j`) and, when
/// A* succeeded, the path length in moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OptionRecord {
    pub option: usize,
    pub steps: Option<usize>,
}

/// RCT_PP's result for one driven group.
#[derive(Clone, Debug)]
pub struct GroupRecord {
    pub shape: Shape,
    /// Options tried, in search order.
    pub options: Vec<OptionRecord>,
    /// The chosen option and its section-cell path (section coordinates).
    pub chosen: Option<(usize, Vec<(usize, usize)>)>,
}

/// One sequence's outcome.
#[derive(Clone, Debug)]
pub struct SequenceRecord {
    pub number: usize,
    pub groups: Vec<GroupRecord>,
    /// Total moves when every group succeeded.
    pub steps: Option<usize>,
}

/// Alg. 3.1's result.
#[derive(Clone, Debug)]
pub struct RctResult {
    pub path: Option<Path>,
    /// The chosen sequence's number.
    pub sequence: Option<usize>,
    /// The chosen option per group of the chosen sequence.
    pub options: Vec<usize>,
    /// Every sequence tried, in search order.
    pub tried: Vec<SequenceRecord>,
    /// A* runs and expansions, for the benchmark.
    pub astar_runs: usize,
    pub expanded: usize,
}

/// Alg. 3.2 (RCT_PP) on one section from section cell `s` to `t`.
pub fn rct_pp(
    astar: &mut AStar,
    sec: &Section,
    s: (usize, usize),
    t: (usize, usize),
    opts: &RctOptions,
    runs: &mut (usize, usize),
) -> GroupRecord {
    let tiles = sec.tiles();
    let shape = sec.shape();
    let (s1, s2) = (sec.counts[0], sec.counts[1]);
    // Alg. 3.2 line 2, Eq. 3.13: the start lies in the middle tile.
    let st = (
        s.0 + s1 * ((tiles[0] - 1) / 2),
        s.1 + s2 * ((tiles[1] - 1) / 2),
    );
    let order: Vec<usize> = match shape {
        Shape::Rectangular => vec![1],
        Shape::Circular => opts.circular_order.clone(),
        Shape::Torus => opts.torus_order.clone(),
    };
    let mut options = Vec::with_capacity(order.len());
    let mut best: Option<(usize, Vec<(usize, usize)>)> = None;
    // Once an A* run has exhausted the start's component, later options whose target lies
    // outside it have no path either: A* is not re-run for them (same result, less time).
    let mut exhausted = false;
    astar.load(sec, tiles);
    for o in order {
        // Alg. 3.2 lines 3–5, Eq. 3.14: option o is the loop's (i, j), o = (i−1)·j_end + j.
        let (i, j) = ((o - 1) / tiles[1], (o - 1) % tiles[1]);
        let tt = (t.0 + s1 * i, t.1 + s2 * j);
        let found = if exhausted && !astar.in_component(tt) {
            None
        } else {
            let f = astar.run(st, tt);
            runs.0 += 1;
            runs.1 += astar.expanded;
            exhausted = f.is_none() && astar.exhausted;
            f
        };
        options.push(OptionRecord {
            option: o,
            steps: found.as_ref().map(|p| p.len() - 1),
        });
        if let Some(p) = found {
            if best.as_ref().is_none_or(|(_, b)| p.len() < b.len()) {
                let cells = p.into_iter().map(|(a, b)| (a % s1, b % s2)).collect();
                best = Some((o, cells));
            }
            // Alg. 3.2 line 7: fast stops at the first success.
            if opts.converge == Converge::Fast {
                break;
            }
        }
    }
    GroupRecord {
        shape,
        options,
        chosen: best,
    }
}

/// Section coordinates of the cell `c` on the group's axes.
fn sec_coords(c: &[usize], axes: &[usize]) -> (usize, usize) {
    (c[axes[0]], axes.get(1).map_or(0, |&b| c[b]))
}

/// Algorithm 3.1 on `grid`/`occ` (1 = collision) from `start` to `target` (grid indices).
pub fn plan(
    grid: &Grid,
    occ: &Bitmap,
    start: &[usize],
    target: &[usize],
    opts: &RctOptions,
) -> Result<RctResult> {
    opts.validate(grid.dims())?;
    ASTAR.with(|a| plan_with(&mut a.borrow_mut(), grid, occ, start, target, opts))
}

thread_local! {
    /// A* buffers reused across queries on this thread.
    static ASTAR: std::cell::RefCell<AStar> = std::cell::RefCell::new(AStar::new());
}

fn plan_with(
    astar: &mut AStar,
    grid: &Grid,
    occ: &Bitmap,
    start: &[usize],
    target: &[usize],
    opts: &RctOptions,
) -> Result<RctResult> {
    let seqs = sequences(grid.dims())?;
    let mut runs = (0usize, 0usize);
    let mut tried = Vec::new();
    for &n in &opts.sequence_order {
        let seq = &seqs[n - 1];
        // Alg. 3.1 lines 3–5: first group on the section at the start, second on the section
        // at the first group's target.
        let mut mid = start.to_vec();
        for &k in &seq.first {
            mid[k] = target[k];
        }
        let mut groups = Vec::new();
        for (axes, at) in [(&seq.first, start), (&seq.second, &mid[..])] {
            if axes.is_empty() {
                continue;
            }
            let sec = Section::extract(grid, occ, axes, at);
            let g = rct_pp(
                astar,
                &sec,
                sec_coords(at, axes),
                sec_coords(target, axes),
                opts,
                &mut runs,
            );
            groups.push(g);
        }
        let steps = groups
            .iter()
            .map(|g| g.chosen.as_ref().map(|(_, p)| p.len() - 1))
            .sum::<Option<usize>>();
        tried.push(SequenceRecord {
            number: n,
            groups,
            steps,
        });
        // Alg. 3.1 line 8: fast and medium stop at the first sequence that succeeds.
        if steps.is_some() && opts.converge != Converge::Optimum {
            break;
        }
    }
    // Alg. 3.1 line 11: the shortest successful sequence (first in search order on ties).
    let best = tried
        .iter()
        .filter_map(|r| r.steps.map(|s| (s, r)))
        .min_by_key(|(s, _)| *s)
        .map(|(_, r)| r);
    let (path, sequence, options) = match best {
        None => (None, None, vec![]),
        Some(r) => {
            let seq = &seqs[r.number - 1];
            (
                Some(assemble(start, target, seq, r)),
                Some(r.number),
                r.groups
                    .iter()
                    .map(|g| g.chosen.as_ref().map_or(0, |c| c.0))
                    .collect(),
            )
        }
    };
    Ok(RctResult {
        path,
        sequence,
        options,
        tried,
        astar_runs: runs.0,
        expanded: runs.1,
    })
}

/// Eq. 3.8–3.11: the first group moves along its path with the others at their start, then the
/// second group moves with the first at its target. The shared junction cell appears once.
fn assemble(start: &[usize], target: &[usize], seq: &Sequence, r: &SequenceRecord) -> Path {
    let mut cells = Vec::new();
    let mut cur = start.to_vec();
    cells.push(cur.clone());
    for (axes, g) in [&seq.first, &seq.second]
        .into_iter()
        .filter(|a| !a.is_empty())
        .zip(&r.groups)
    {
        let (_, p) = g.chosen.as_ref().expect("chosen group");
        for &(a, b) in p.iter().skip(1) {
            cur[axes[0]] = a;
            if let Some(&k) = axes.get(1) {
                cur[k] = b;
            }
            cells.push(cur.clone());
        }
    }
    debug_assert_eq!(cur, target);
    Path::new(cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_3_2_sequences() {
        let s = sequences(4).unwrap();
        let want: [(&[usize], &[usize]); 6] = [
            (&[0, 1], &[2, 3]),
            (&[2, 3], &[0, 1]),
            (&[0, 2], &[1, 3]),
            (&[1, 3], &[0, 2]),
            (&[0, 3], &[1, 2]),
            (&[1, 2], &[0, 3]),
        ];
        for (q, (f, g)) in s.iter().zip(want) {
            assert_eq!(
                (q.first.as_slice(), q.second.as_slice()),
                (f, g),
                "sequence {}",
                q.number
            );
        }
        assert_eq!(sequences(3).unwrap().len(), 6);
        assert!(sequences(5).is_err());
    }
}
