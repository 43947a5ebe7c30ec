//! Shards (contract §9): shard `I` of `N` is the build over the first-axis index range
//! `[⌊I·n₀/N⌋, ⌊(I+1)·n₀/N⌋)`, an ordinary `.cspace` file over that sub-range with a header key
//! `shard` = `{index, count, axis0_count}`. `cspace::merge` puts the shards back together.
//!
//! Row-major order with the first axis slowest makes a shard a contiguous run of the full
//! grid's configurations, so merging is a concatenation of bits and clearances.

use serde_json::{json, Value};

use crate::cspace::Axis;
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Header key of the shard description (contract §9).
pub const KEY: &str = "shard";
/// Header key holding the unsharded first axis, so `merge` restores it (wrap flag included).
pub const KEY_AXIS0: &str = "shard_axis0";

/// Shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = Error;
    /// Parse `I/N` with `0 ≤ I < N`.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::input(format!(
                "--shard: `{s}` is not I/N with whole numbers 0 ≤ I < N (e.g. 0/4)"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// First-axis index range `[lo, hi)` of this shard on an axis of `n0` values.
    pub fn range(&self, n0: usize) -> (usize, usize) {
        let at = |i: usize| (i as u128 * n0 as u128 / self.count as u128) as usize;
        (at(self.index), at(self.index + 1))
    }

    /// This shard of `scene` (its unsharded first axis); call after [`Shard::scene`] succeeded.
    pub fn of(&self, scene: &Scene) -> ShardOf {
        ShardOf {
            shard: *self,
            axis0: scene.joints[0].axis.clone(),
        }
    }

    /// The shard's first axis: values `full.value(lo) … full.value(hi − 1)`, never wrapping.
    ///
    /// Refuses (exit 2) an empty range (`N > n₀`) and a grid whose split values are not the
    /// same `f64`s as the unsharded grid's (`min + i·step` rounds differently when restarted
    /// at `lo`): every backend turns these values into rotations, so equal values are what
    /// makes the merged bits identical to an unsharded build.
    pub fn sub_axis(&self, full: &Axis) -> Result<Axis> {
        let (lo, hi) = self.range(full.count);
        if lo == hi {
            return Err(Error::input(format!(
                "--shard {}/{}: axis `{}` has {} values, so {} shards would leave this one empty; use at most {} shards",
                self.index, self.count, full.name, full.count, self.count, full.count
            )));
        }
        let sub = range_axis(full, lo, hi);
        if let Some(j) = first_inexact(full, &sub, lo) {
            return Err(Error::input(format!(
                "--shard {}/{}: axis `{}` (min {}, step {}): the value at index {} is {} when the grid restarts at index {lo}, {} unsharded; \
                 this grid cannot be split bit-exactly (use a step and min that are exact in binary, e.g. 0.5, 1, 2, 5)",
                self.index, self.count, full.name, full.min, full.step, lo + j,
                sub.value(j), full.value(lo + j)
            )));
        }
        Ok(sub)
    }

    /// `scene` restricted to this shard's sub-range of its first axis.
    pub fn scene(&self, scene: &Scene) -> Result<Scene> {
        let Some(j0) = scene.joints.first() else {
            return Err(Error::input(format!(
                "{}: --shard needs a scene with joints",
                crate::term::shown(&scene.path)
            )));
        };
        let sub = self
            .sub_axis(&j0.axis)
            .map_err(|e| e.context(crate::term::shown(&scene.path)))?;
        let mut s = scene.clone();
        s.joints[0].axis = sub;
        Ok(s)
    }
}

/// Values `lo .. hi` of `full` as an axis of their own (never wrapping); check it with
/// [`first_inexact`] (shards and build slabs both cut the first axis this way).
pub fn range_axis(full: &Axis, lo: usize, hi: usize) -> Axis {
    Axis {
        name: full.name.clone(),
        min: full.value(lo),
        step: full.step,
        count: hi - lo,
        wrap: false,
    }
}

/// The first index `j` where `sub` (values `lo ..` of `full`) gives another `f64` than `full`
/// at `lo + j`, if any.
pub fn first_inexact(full: &Axis, sub: &Axis, lo: usize) -> Option<usize> {
    (0..sub.count).find(|&j| sub.value(j).to_bits() != full.value(lo + j).to_bits())
}

/// A shard together with the unsharded first axis it splits.
#[derive(Clone, Debug)]
pub struct ShardOf {
    pub shard: Shard,
    pub axis0: Axis,
}

impl ShardOf {
    /// The header value `{"index", "count", "axis0_count"}` (contract §9).
    pub fn header_value(&self) -> Value {
        json!({"index": self.shard.index, "count": self.shard.count, "axis0_count": self.axis0.count})
    }
}

/// The shard key of a header's extra keys, parsed: `(index, count, axis0_count)`.
pub fn parse_key(v: &Value) -> Option<(usize, usize, usize)> {
    let g = |k: &str| v.get(k)?.as_u64().map(|x| x as usize);
    Some((g("index")?, g("count")?, g("axis0_count")?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(count: usize, step: f64, min: f64) -> Axis {
        Axis {
            name: "t1".into(),
            min,
            step,
            count,
            wrap: true,
        }
    }

    #[test]
    fn ranges_tile_the_axis() {
        for n0 in [1usize, 7, 72, 180, 720] {
            for n in 1..=n0.min(13) {
                let mut next = 0;
                for i in 0..n {
                    let (lo, hi) = Shard { index: i, count: n }.range(n0);
                    assert_eq!(lo, next);
                    assert!(hi > lo);
                    next = hi;
                }
                assert_eq!(next, n0);
            }
        }
    }

    #[test]
    fn parse_and_refuse() {
        assert_eq!(
            "2/7".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 7 }
        );
        for bad in ["7/7", "1", "a/2", "-1/3", "0/0", "1/2/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let s = Shard { index: 5, count: 9 };
        assert!(s.sub_axis(&axis(4, 90.0, 0.0)).is_err());
        let sub = Shard { index: 1, count: 4 }
            .sub_axis(&axis(180, 2.0, 0.0))
            .unwrap();
        assert_eq!((sub.min, sub.count, sub.wrap), (90.0, 45, false));
        // 0.1 is not exact in binary: restarting the sum at lo changes some values.
        assert!(Shard { index: 1, count: 3 }
            .sub_axis(&axis(3600, 0.1, 0.0))
            .is_err());
    }
}
