//! End Damping for the turret controller (thesis ch. 4): the one implementation that
//! `confmap drive` simulates and the C library (`controller/capi`) runs.
//!
//! `#![no_std]`, no allocation (obstacle sets have a fixed capacity, a const generic), no
//! panics on any input (inputs are checked and rejected with a [`Status`]), f64 throughout.
//! The f64 functions `core` lacks come from `libm` ([`math`]).
//!
//! One file per algorithm stage, in the order of the thesis' Fig. 4.2:
//! - [`position_loop`]: the cascade position controller (Fig. 4.2 block 1, §4.2.4)
//! - [`end_damping`]: Algorithm 4.1, using
//!   [`lookahead`] (Eq. 4.1–4.5, 4.7, 4.8), [`collision_det`] (Alg. 4.2),
//!   [`conv_axis`] (Alg. 4.3, Eq. 4.9), [`shaper`] (Alg. 4.4), [`stopdis`] (Eq. 4.6, 4.10–4.20)
//!   and [`guard`] (the braking guard, our fix for the algorithm as written)
//! - [`plant`]: the closed speed loop (Fig. 4.2 block 3), which the guard predicts
//! - [`controller`]: one control step from the measured position, with every input checked
//! - [`grouping`] (Alg. 4.5) on a 2-D section with caller-provided scratch (master–slave, §4.4)
//!
//! Angles in degrees, speeds in deg/s; index 0 is the traverse axis, 1 the elevation axis.

#![cfg_attr(not(test), no_std)]

pub mod collision_det;
pub mod controller;
pub mod conv_axis;
pub mod end_damping;
pub mod grouping;
pub mod guard;
pub mod lookahead;
pub mod math;
pub mod obstacle;
pub mod plant;
pub mod position_loop;
pub mod shaper;
pub mod stopdis;

pub use controller::{Controller, Status};
pub use end_damping::{Config, EndDamping, StepInfo};
pub use obstacle::{Hang, Obstacle, Rect};
pub use plant::{Plant, PlantState};
pub use shaper::{shape, speed_shaper, speed_shaper_settled, AxisLimits, AxisState};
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
