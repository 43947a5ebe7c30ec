//! Path planning on C-space sections and the full grid (thesis ch. 3).
//!
//! - [`grid_map`]: angles ↔ grid indices (Eq. 3.6/3.7, Eq. 3.12).
//! - [`section`]: 2-D sections of an n-D occupancy bitmap (§3.1.2).
//! - [`path`]: the [`Path`] type and its invariant checker, used by every test.
//! - [`full`]: `--method full`, an exact minimum-move search over the whole n-D grid
//!   (bit-parallel bidirectional BFS wavefront); not in the thesis.
//! - [`astar`], [`rct`]: `--method rct`, thesis Alg. 3.1/3.2 with rectangular / circular /
//!   torus sections (Eq. 3.13/3.14) and the converging options of §3.2.1.
//! - [`chain`]: aligned multi-turret chains (§3.3/§3.4, Alg. 3.3 SuperPos, Table 3.4).
//! - [`compare`]: the exact joint plan against the aligned chain on the same pairs (`stats --chain`).
//! - [`stats`]: the §3.2.1 random runs; [`bench`](mod@bench): timings beside thesis Table 3.3.
//!
//! Moves (contract, thesis-map "A* connectivity"): one move changes every axis by −1, 0 or +1
//! grid step at once (Chebyshev neighbourhood: 8 neighbours in 2-D, 80 in 4-D), wrap-aware on
//! full-turn axes; a path's cost is its number of moves.
//!
//! # Example
//! ```
//! use confmap::cspace::{Bitmap, Grid};
//! use confmap::plan::rct::{self, Converge, RctOptions};
//! use confmap::plan::{synth, FullPlanner};
//!
//! // t (full turn, 12 × 30°) × e (bounded, −10° to 5°): a wall at t = 90° except at e = 5°.
//! let grid = Grid::new(vec![synth::axis("t", 12, true), synth::axis("e", 4, false)]);
//! let mut occ = Bitmap::new(grid.len());
//! for e in 0..3 {
//!     occ.set(grid.index(&[3, e]), true);
//! }
//! let (start, target) = ([1, 0], [5, 0]);
//! let (exact, _) = FullPlanner::new(&grid, &occ).plan(&start, &target);
//! let exact = exact.unwrap();
//! exact.assert_valid(&grid, &occ, &start, &target);
//! let r = rct::plan(&grid, &occ, &start, &target, &RctOptions::thesis(2, Converge::Optimum)).unwrap();
//! let thesis = r.path.unwrap();
//! thesis.assert_valid(&grid, &occ, &start, &target);
//! assert!(exact.steps() <= thesis.steps());
//! // Over the wall's top: (1,0) (2,1) (2,2) (3,3) (4,2) (5,1) (5,0); round the other way is 8.
//! assert_eq!(exact.steps(), 6);
//! ```

pub mod astar;
pub mod bench;
pub mod budget;
pub mod chain;
pub mod compare;
pub mod full;
pub mod grid_map;
pub mod output;
pub mod path;
pub mod rct;
pub mod section;
pub mod stats;
pub mod synth;

pub use full::FullPlanner;
pub use path::Path;
pub use rct::{Converge, RctOptions, RctResult};
