//! End Damping: jerk-limited collision avoidance on the speed reference (thesis ch. 4).
//!
//! One file per algorithm stage, in the order of the thesis' Fig. 4.2:
//! - [`position_loop`]: the cascade position controller (Fig. 4.2 block 1, §4.2.4)
//! - [`end_damping`]: Algorithm 4.1, using
//!   [`lookahead`] (Eq. 4.1–4.5, 4.7, 4.8), [`collision_det`] (Alg. 4.2),
//!   [`conv_axis`] (Alg. 4.3, Eq. 4.9), [`shaper`] (Alg. 4.4), [`stopdis`] (Eq. 4.6, 4.10–4.20)
//!   and [`guard`] (the braking guard, our fix for the algorithm as written)
//! - [`plant`]: the closed speed loop (Fig. 4.2 block 3)
//! - [`grouping`] (Alg. 4.5) and [`master_slave`] (§4.4)
//! - [`scenario`] (contract §5), [`sim`] (`confmap drive`), [`bench`]
//!
//! Angles in degrees, speeds in deg/s; index 0 is the traverse axis, 1 the elevation axis.

pub mod bench;
pub mod collision_det;
pub mod conv_axis;
pub mod end_damping;
pub mod grouping;
pub mod guard;
pub mod lookahead;
pub mod master_slave;
pub mod noise;
pub mod obstacle;
pub mod plant;
pub mod plot;
pub mod position_loop;
pub mod random;
pub mod scenario;
pub mod shaper;
pub mod sim;
pub mod stopdis;

pub use end_damping::{Config, EndDamping, StepInfo};
pub use obstacle::{Hang, Obstacle, Rect};
pub use plant::{Plant, PlantState};
pub use scenario::Scenario;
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
