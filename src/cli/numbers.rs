//! The one door for numbers on the command line (issue 25): every count, size and rate a flag
//! takes has its range here, in its clap parser, so it is checked before any work and a value
//! out of range is a usage error (exit 2) naming the flag. The ranges are the ones the work
//! needs; where the library has a tighter rule (e.g. `--font-scale` 1 to 4) it still says so.

use clap::builder::RangedU64ValueParser;

/// Largest count any flag takes: beyond it every loop of ours would run for days.
pub const MAX_COUNT: u64 = 1_000_000_000;

/// A whole number in `min..=max` (`usize`).
pub fn count(min: u64, max: u64) -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(min..=max)
}

/// A whole number in `min..=max` (`u32`).
pub fn small(min: u64, max: u64) -> RangedU64ValueParser<u32> {
    RangedU64ValueParser::<u32>::new().range(min..=max)
}

/// A whole number in `min..=max` (`u64`).
pub fn big(min: u64, max: u64) -> RangedU64ValueParser<u64> {
    RangedU64ValueParser::<u64>::new().range(min..=max)
}

/// `collision-matrix --step` [deg]: [`crate::matrix::STEP_RANGE`].
pub fn matrix_step(s: &str) -> Result<f64, String> {
    let (lo, hi) = crate::matrix::STEP_RANGE;
    real_in(s, lo, hi)
}

/// `--max-obstacles` n_o (thesis Eq. 4.7): 3 to 65 535; the two elevation limits count.
pub fn obstacles(s: &str) -> Result<usize, String> {
    match s.trim().parse::<u64>() {
        Ok(n @ 3..=65_535) => Ok(n as usize),
        Ok(n) => Err(format!(
            "{n}: n_o counts the two elevation limits, so 3 to 65535"
        )),
        Err(_) => Err(format!("`{}` is not a whole number", crate::term::esc(s))),
    }
}

/// A finite number in `[lo, hi]`, from text; the message names the range.
fn real_in(s: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{}` is not a number", crate::term::esc(s)))?;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v:e} is not in {lo:e} to {hi:e}"))
    }
}

/// `plan --speed` [deg/s]: [`crate::plan::output::SPEED_RANGE`].
pub fn speed(s: &str) -> Result<f64, String> {
    let (lo, hi) = crate::plan::output::SPEED_RANGE;
    real_in(s, lo, hi)
}

/// `bench --growth` steps [deg]: 0.05° to 90°.
pub fn step_deg(s: &str) -> Result<f64, String> {
    real_in(s, 0.05, 90.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn reals_refuse_nan_infinity_and_out_of_range() {
        assert_eq!(speed("5"), Ok(5.0));
        for bad in ["NaN", "inf", "-1", "0", "1e308", "x", ""] {
            assert!(speed(bad).is_err(), "{bad}");
        }
        assert!(step_deg("0.5").is_ok() && step_deg("0.01").is_err());
    }
}
