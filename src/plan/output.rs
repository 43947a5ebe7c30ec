//! Path outputs (contract §3): the CSV of `plan -o` and the grid-angle vectors of `--json`.
//!
//! Time follows §3.2.2: at `speed` (deg/s) one grid step of `step` degrees takes `step/speed`
//! seconds (5°/s on the 5° grid: 1 s per move); a move that changes axes of different steps
//! takes as long as its largest change.

use super::path::Path;
use crate::cspace::Grid;
use crate::error::{Error, Result};

/// Slowest and fastest `--speed` accepted [deg/s]: times stay finite and meaningful for any
/// path a grid holds (a subnormal speed made every time `inf`).
pub const SPEED_RANGE: (f64, f64) = (1e-6, 1e9);

/// Check `--speed`: finite and within [`SPEED_RANGE`].
pub fn check_speed(speed: f64) -> Result<()> {
    if speed.is_finite() && (SPEED_RANGE.0..=SPEED_RANGE.1).contains(&speed) {
        Ok(())
    } else {
        Err(Error::input(format!(
            "--speed: {speed} must be a speed from {:e} to {:e} deg/s",
            SPEED_RANGE.0, SPEED_RANGE.1
        )))
    }
}

/// Seconds of each path point from the start at `speed` (deg/s).
pub fn times(grid: &Grid, path: &Path, speed: f64) -> Vec<f64> {
    let mut t = 0.0;
    let mut out = Vec::with_capacity(path.cells.len());
    for (n, c) in path.cells.iter().enumerate() {
        if n > 0 {
            let p = &path.cells[n - 1];
            let deg = grid
                .axes
                .iter()
                .enumerate()
                .map(|(k, a)| a.delta(p[k], c[k]).unsigned_abs() as f64 * a.step)
                .fold(0.0, f64::max);
            t += deg / speed;
        }
        out.push(t);
    }
    out
}

/// Angles per path point (deg): absolute grid values (full-turn axes in `[min, min+360)`,
/// Eq. 3.12 mod 360), or with `incremental` the change from the start, unwrapped (as the
/// thesis drives the turrets, §3.2.2: "resetting starting positions as zero").
pub fn positions(grid: &Grid, path: &Path, incremental: bool) -> Vec<Vec<f64>> {
    if !incremental {
        return path.angles(grid);
    }
    let mut acc = vec![0.0; grid.dims()];
    let mut out = Vec::with_capacity(path.cells.len());
    for (n, c) in path.cells.iter().enumerate() {
        if n > 0 {
            let p = &path.cells[n - 1];
            for (k, a) in grid.axes.iter().enumerate() {
                acc[k] += a.delta(p[k], c[k]) as f64 * a.step;
            }
        }
        out.push(acc.clone());
    }
    out
}

/// A number for CSV/JSON: rounded to 1e-9 so grid values print as written (`2.5`, not
/// `2.5000000000000004`).
pub fn tidy(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// The CSV text: header `t_s,<axis names>`, one row per path point.
pub fn csv(grid: &Grid, path: &Path, speed: f64, incremental: bool) -> String {
    let mut s = String::from("t_s");
    for a in &grid.axes {
        s.push(',');
        s.push_str(&a.name);
    }
    s.push('\n');
    for (t, row) in times(grid, path, speed)
        .into_iter()
        .zip(positions(grid, path, incremental))
    {
        s.push_str(&format!("{}", tidy(t)));
        for v in row {
            s.push_str(&format!(",{}", tidy(v)));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::synth::axis;

    #[test]
    fn csv_times_and_increments() {
        let g = Grid::new(vec![axis("t", 72, true), axis("e", 15, false)]);
        let p = Path::new(vec![vec![1, 0], vec![0, 1], vec![71, 2], vec![71, 3]]);
        let c = csv(&g, &p, 5.0, false);
        assert_eq!(c, "t_s,t,e\n0,5,-10\n1,0,-5\n2,355,0\n3,355,5\n");
        let c = csv(&g, &p, 2.5, true);
        assert_eq!(c, "t_s,t,e\n0,0,0\n2,-5,5\n4,-10,10\n6,-10,15\n");
    }
}
