//! One control step from what a controller has: the operator's (or position loop's) speed
//! command and the measured position. Every input is checked first, so no input makes a step
//! panic or produce NaN: a bad one is refused with a [`Status`] and the state is unchanged.
//!
//! The speed the braking guard predicts from is the plant model's response to the speeds this
//! controller sent (Fig. 4.2 block 3), kept here; `confmap drive` simulates the same plant, so
//! its speeds are these, bit for bit.

use crate::end_damping::{Config, EndDamping, StepInfo};
use crate::obstacle::Obstacle;
use crate::plant::{Plant, PlantState};
use crate::AxisLimits;

/// Largest n_c (Eq. 4.7) accepted: a step visits O(n_o) positions, but n_c must be a count.
pub const MAX_NC: u64 = 1 << 40;

/// Accepted ranges of the configuration and obstacles (`confmap drive`'s scenario file has the
/// same, contract §5): what keeps StopDis (Eq. 4.10–4.20), n_c (Eq. 4.7) and ω_a (Eq. 4.6)
/// finite. `tests/damp_core.rs` steps random configurations from these ranges' edges.
pub mod ranges {
    /// Angles [deg] (elevation limits, obstacles; also targets and starts in scenarios):
    /// ±100 turns.
    pub const ANGLE: f64 = 36_000.0;
    /// Speeds [deg/s] (limits.velocity; step commands in scenarios).
    pub const VELOCITY: (f64, f64) = (1e-6, 1e6);
    /// Acceleration limit [deg/s²].
    pub const ACCELERATION: (f64, f64) = (1e-6, 1e8);
    /// Jerk limit [deg/s³].
    pub const JERK: (f64, f64) = (1e-6, 1e10);
    /// Control period [s].
    pub const DT: (f64, f64) = (1e-6, 1.0);
    /// Virtual barriers [deg]: 0 to a full turn.
    pub const BARRIER: f64 = 360.0;
    /// Plant lag [s]: 0 (ideal) up to this.
    pub const LAG: f64 = 1e7;
}

/// Why an input was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Status {
    /// A command or measured position is NaN or infinite.
    NonFinite = 1,
    /// A limit, barrier, elevation range, lag or period is NaN, infinite, or outside
    /// [`ranges`].
    BadConfig = 2,
    /// An obstacle's rectangle is NaN, beyond ±[`ranges::ANGLE`] or inverted, or its
    /// `active_from` is NaN.
    BadObstacle = 3,
    /// More obstacles than the capacity (`N − 2`).
    TooManyObstacles = 4,
    /// n_c of Eq. 4.7 exceeds [`MAX_NC`] (narrow obstacles against long look-ahead distances).
    NcTooLarge = 5,
}

/// End Damping with its plant model and clock: what runs on the controller.
#[derive(Clone, Debug)]
pub struct Controller<const N: usize> {
    ed: EndDamping<N>,
    plant: Plant,
    /// The plant model's speed after the last step [deg/s].
    vel: [f64; 2],
    /// Steps taken: the time is `k·dt`.
    k: u64,
}

fn within(x: f64, (lo, hi): (f64, f64)) -> bool {
    lo <= x && x <= hi
}

fn bounded(x: f64, max: f64) -> bool {
    x.is_finite() && x.abs() <= max
}

/// Is `cfg` usable? (Every number within [`ranges`], barriers and lag not negative, the
/// elevation range increasing.)
pub fn check_config(cfg: &Config) -> Result<(), Status> {
    let lim_ok = |l: &AxisLimits| {
        within(l.velocity, ranges::VELOCITY)
            && within(l.acceleration, ranges::ACCELERATION)
            && within(l.jerk, ranges::JERK)
    };
    let [lo, hi] = cfg.elevation_range;
    let ok = cfg.limits.iter().all(lim_ok)
        && cfg
            .barrier
            .iter()
            .all(|b| bounded(*b, ranges::BARRIER) && *b >= 0.0)
        && bounded(lo, ranges::ANGLE)
        && bounded(hi, ranges::ANGLE)
        && lo < hi
        && within(cfg.plant.dt, ranges::DT)
        && bounded(cfg.plant.lag, ranges::LAG)
        && cfg.plant.lag >= 0.0;
    if ok {
        Ok(())
    } else {
        Err(Status::BadConfig)
    }
}

/// Are the obstacles usable? (Rectangles within ±[`ranges::ANGLE`] with `lo ≤ hi` on both
/// axes, `active_from` not NaN: −∞ means always, +∞ never.)
pub fn check_obstacles(obstacles: &[Obstacle]) -> Result<(), Status> {
    let ok = obstacles.iter().all(|o| {
        let r = &o.rect;
        r.t.iter().chain(&r.e).all(|v| bounded(*v, ranges::ANGLE))
            && r.t[0] <= r.t[1]
            && r.e[0] <= r.e[1]
            && !o.active_from.is_nan()
    });
    if ok {
        Ok(())
    } else {
        Err(Status::BadObstacle)
    }
}

impl<const N: usize> Controller<N> {
    /// A controller at rest at time 0 (plant speed 0) for `cfg` and `obstacles` (without the
    /// elevation limits: they are added).
    pub fn new(cfg: Config, obstacles: &[Obstacle]) -> Result<Self, Status> {
        check_config(&cfg)?;
        check_obstacles(obstacles)?;
        let ed = EndDamping::new(cfg, obstacles)?;
        if ed.n_c() > MAX_NC {
            return Err(Status::NcTooLarge);
        }
        Ok(Controller {
            ed,
            plant: cfg.plant,
            vel: [0.0; 2],
            k: 0,
        })
    }

    /// Replace the obstacles (master–slave regrouping, §4.4.2); on an error nothing changes.
    pub fn set_obstacles(&mut self, obstacles: &[Obstacle]) -> Result<(), Status> {
        check_obstacles(obstacles)?;
        let mut next = self.ed.clone();
        next.set_obstacles(obstacles)?;
        if next.n_c() > MAX_NC {
            return Err(Status::NcTooLarge);
        }
        self.ed = next;
        Ok(())
    }

    /// One control period: the command `cmd = [ω_t, ω_e]` [deg/s] and the measured position
    /// `pos` [deg] in; the shaped speeds `[ω'_t, ω'_e]` for the speed loops out (Alg. 4.1
    /// line 43), with what the algorithm decided.
    pub fn step(&mut self, cmd: [f64; 2], pos: [f64; 2]) -> Result<([f64; 2], StepInfo), Status> {
        if !cmd.iter().chain(&pos).all(|v| v.is_finite()) {
            return Err(Status::NonFinite);
        }
        let t = self.time();
        let p = PlantState { pos, vel: self.vel };
        let (w, info) = self.ed.step(cmd, p, t);
        self.vel = self.plant.step(p, w).vel;
        self.k = self.k.saturating_add(1);
        Ok((w, info))
    }

    /// Time of the next step [s]: `k·dt`.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.plant.dt
    }

    /// The End Damping state.
    pub fn end_damping(&self) -> &EndDamping<N> {
        &self.ed
    }

    /// n_c of Eq. 4.7 for the current obstacles.
    pub fn n_c(&self) -> u64 {
        self.ed.n_c()
    }

    /// The obstacles, elevation limits last.
    pub fn obstacles(&self) -> &[Obstacle] {
        self.ed.obstacles()
    }
}
