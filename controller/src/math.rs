//! The f64 functions `core` does not have, from `libm` (the only place that names it).
//!
//! `sqrt`, `floor`, `ceil` and `%` are exact (correctly rounded) in both libm and std, so they
//! give the bits std gives; `exp` and `pow` are not guaranteed to be correctly rounded by
//! either library. This crate calls them only while configuring (the plant's discrete gain,
//! the avoiding speed), never inside a step.

#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

#[inline]
pub fn floor(x: f64) -> f64 {
    libm::floor(x)
}

#[inline]
pub fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}

#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// std's `f64::rem_euclid`, operation for operation (`%` is exact).
#[inline]
pub fn rem_euclid(x: f64, m: f64) -> f64 {
    let r = x % m;
    if r < 0.0 {
        r + m.abs()
    } else {
        r
    }
}
