//! Row-major n-D grid over [`Axis`] values, last axis fastest (contract §2).

use super::Axis;

// Configuration indices are `usize` throughout (grid, bitmap, file, query, exports): grids past
// 2³² (the 0.5° double turret has 1.03·10¹⁰ configurations) need it to be 64 bits wide.
const _: () = assert!(usize::BITS >= 64, "confmap needs a 64-bit target");

/// The axes of a C-space with their strides.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub axes: Vec<Axis>,
    strides: Vec<usize>,
    len: usize,
}

impl Grid {
    /// Grid over `axes` (row-major, last axis fastest).
    pub fn new(axes: Vec<Axis>) -> Self {
        let mut strides = vec![1usize; axes.len()];
        for k in (0..axes.len().saturating_sub(1)).rev() {
            strides[k] = strides[k + 1] * axes[k + 1].count;
        }
        let len = axes.iter().map(|a| a.count).product();
        Grid { axes, strides, len }
    }
    /// Number of configurations.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when the grid has no configurations.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Number of axes.
    pub fn dims(&self) -> usize {
        self.axes.len()
    }
    /// Stride of axis `k`.
    pub fn stride(&self, k: usize) -> usize {
        self.strides[k]
    }
    /// Linear index of grid indices.
    pub fn index(&self, idx: &[usize]) -> usize {
        idx.iter().zip(&self.strides).map(|(i, s)| i * s).sum()
    }
    /// Grid indices of a linear index.
    pub fn unindex(&self, mut i: usize) -> Vec<usize> {
        let mut out = vec![0; self.axes.len()];
        for (k, s) in self.strides.iter().enumerate() {
            out[k] = i / s;
            i %= s;
        }
        out
    }
    /// Grid angles of grid indices [deg].
    pub fn angles(&self, idx: &[usize]) -> Vec<f64> {
        idx.iter()
            .zip(&self.axes)
            .map(|(&i, a)| a.value(i))
            .collect()
    }
    /// Snap angles to grid indices; `Err(k)` names the first axis whose angle is out of range.
    pub fn snap(&self, angles: &[f64]) -> Result<Vec<usize>, usize> {
        angles
            .iter()
            .zip(&self.axes)
            .enumerate()
            .map(|(k, (&a, ax))| ax.snap(a).ok_or(k))
            .collect()
    }
}
