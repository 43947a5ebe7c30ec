//! End Damping: jerk-limited collision avoidance on the speed reference (thesis ch. 4).
//!
//! One file per algorithm stage:
//! - [`shaper`]: SpeedShaper, Algorithm 4.4
//! - [`stopdis`]: StopDis, Eq. 4.10–4.20; avoiding speed, Eq. 4.6; max look-ahead, Eq. 4.7
//!
//! Angles in degrees, speeds in deg/s; index 0 is the traverse axis, 1 the elevation axis.

pub mod shaper;
pub mod stopdis;

pub use shaper::{speed_shaper, AxisLimits, AxisState};
pub use stopdis::{avoiding_speed, max_lookahead, stop_dis};

/// MATLAB's `sign`: −1, 0 or +1 (`sgn(0) = 0`), as the thesis' algorithms use it.
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
