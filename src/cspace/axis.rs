//! One grid axis of a C-space: thesis Eq. 3.1–3.7 (angle → grid) and Eq. 3.12 (grid → angle).

use serde::{Deserialize, Serialize};

/// Tolerance [deg] for "on the axis range" and for whole-number grid checks.
pub const ANGLE_EPS: f64 = 1e-6;

/// A C-space axis: `count` grid values `min + i·step`, `i = 0..count`.
/// A `wrap` axis is a full turn: `count·step == 360` and index `count` is index 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub name: String,
    pub min: f64,
    pub step: f64,
    pub count: usize,
    pub wrap: bool,
}

impl Axis {
    /// Grid value of index `i` [deg] (Eq. 3.12; for a wrap axis within `[min, min+360)`).
    pub fn value(&self, i: usize) -> f64 {
        self.min + i as f64 * self.step
    }

    /// Last grid value [deg].
    pub fn max(&self) -> f64 {
        self.value(self.count.saturating_sub(1))
    }

    /// Snap an angle to the nearest grid index, as `query`, the planner and the C export do:
    /// `i = floor((a − min)/step + 0.5)`; on a wrap axis `a` is first reduced mod 360 and the
    /// index taken mod `count`. Returns `None` for an angle outside a non-wrap axis's range
    /// `[min, max]` (with [`ANGLE_EPS`] tolerance) or a non-finite angle.
    pub fn snap(&self, a: f64) -> Option<usize> {
        if !a.is_finite() {
            return None;
        }
        if self.wrap {
            let r = (a - self.min).rem_euclid(360.0);
            let i = (r / self.step + 0.5).floor() as usize;
            Some(i % self.count)
        } else {
            if a < self.min - ANGLE_EPS || a > self.max() + ANGLE_EPS {
                return None;
            }
            let i = ((a - self.min) / self.step + 0.5).floor();
            Some((i.max(0.0) as usize).min(self.count - 1))
        }
    }

    /// Signed shortest index difference `to − from` (wrap-aware).
    pub fn delta(&self, from: usize, to: usize) -> isize {
        let d = to as isize - from as isize;
        if self.wrap {
            let n = self.count as isize;
            let d = d.rem_euclid(n);
            if d > n / 2 {
                d - n
            } else {
                d
            }
        } else {
            d
        }
    }

    /// Move index `i` by `d` steps: wraps on a wrap axis, `None` past the end of a non-wrap one.
    pub fn offset(&self, i: usize, d: isize) -> Option<usize> {
        let j = i as isize + d;
        if self.wrap {
            Some(j.rem_euclid(self.count as isize) as usize)
        } else if j < 0 || j >= self.count as isize {
            None
        } else {
            Some(j as usize)
        }
    }

    /// Check internal consistency (count ≥ 1, finite min, finite positive step, finite end, full
    /// turn for wrap).
    pub fn check(&self) -> Result<(), String> {
        if self.count == 0 {
            return Err(format!("axis `{}`: count is 0", self.name));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.min.is_finite()) {
            return Err(format!(
                "axis `{}`: min = {}, step = {}: both must be finite and step > 0",
                self.name, self.min, self.step
            ));
        }
        let end = self.max();
        if !end.is_finite() {
            return Err(format!(
                "axis `{}`: ends at min + (count-1)·step = {end}, not a finite angle",
                self.name
            ));
        }
        if self.wrap && (self.count as f64 * self.step - 360.0).abs() > 1e-6 {
            return Err(format!(
                "axis `{}`: wrap needs count·step = 360, got {}·{}",
                self.name, self.count, self.step
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    fn wrap() -> Axis {
        Axis {
            name: "t".into(),
            min: 0.0,
            step: 2.0,
            count: 180,
            wrap: true,
        }
    }
    #[test]
    fn snap_wraps() {
        let a = wrap();
        assert_eq!(a.snap(359.0), Some(0));
        assert_eq!(a.snap(-2.0), Some(179));
        assert_eq!(a.snap(720.9), Some(0));
        assert_eq!(a.snap(3.0), Some(2));
        assert_eq!(a.delta(179, 1), 2);
        assert_eq!(a.offset(0, -1), Some(179));
    }
    #[test]
    fn snap_bounded() {
        let e = Axis {
            name: "e".into(),
            min: -10.0,
            step: 2.0,
            count: 36,
            wrap: false,
        };
        assert_eq!(e.snap(-10.0), Some(0));
        assert_eq!(e.snap(60.0), Some(35));
        assert_eq!(e.snap(60.5), None);
        assert_eq!(e.snap(-11.0), None);
        assert_eq!(e.offset(35, 1), None);
    }
}
