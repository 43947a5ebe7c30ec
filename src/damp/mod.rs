//! End Damping: jerk-limited collision avoidance on the speed reference (thesis ch. 4).
//!
//! The algorithm itself — Algorithm 4.1 and everything a control step calls (shaper, StopDis,
//! collision detection, look-ahead, braking guard, plant model, position loop) — lives in the
//! `no_std` crate `confmap-controller` (`controller/`), the one implementation that the turret
//! controller runs through its C library and that `confmap drive` simulates; its modules are
//! re-exported here under their old paths. This module keeps what needs `std`:
//! - [`grouping`] (Alg. 4.5) and [`master_slave`] (§4.4) on `.cspace` files
//! - [`scenario`] (contract §5), [`sim`] (`confmap drive`), [`noise`], [`random`], [`plot`],
//!   [`bench`]
//!
//! Angles in degrees, speeds in deg/s; index 0 is the traverse axis, 1 the elevation axis.

pub use confmap_controller::{
    collision_det, controller, conv_axis, end_damping, guard, lookahead, obstacle, plant,
    position_loop, shaper, stopdis,
};

pub mod bench;
pub mod grouping;
pub mod master_slave;
pub mod noise;
pub mod plot;
pub mod random;
pub mod scenario;
pub mod sim;

pub use confmap_controller::{
    avoiding_speed, max_lookahead, sgn, shape, speed_shaper, speed_shaper_settled, stop_dis,
    AxisLimits, AxisState, Config, Controller, EndDamping, Hang, Obstacle, Plant, PlantState, Rect,
    Status, StepInfo,
};
pub use scenario::Scenario;

/// Obstacles `confmap drive` holds (the two elevation limits included): the capacity of its
/// [`Controller`]. A scenario or a master grouping with more user obstacles is refused.
pub const DRIVE_CAPACITY: usize = 258;
