//! The closed speed loop ("closed box", thesis Fig. 4.2 block 3): ideal (the axis moves at the
//! shaped speed) or a first-order lag, integrated exactly over one control period.

use crate::math::exp;
use crate::obstacle::wrap180;

/// Model of both axes' closed speed loops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant {
    /// First-order lag [s]; 0 = ideal.
    pub lag: f64,
    /// Control period [s].
    pub dt: f64,
    /// Discrete gain `1 − e^{−dt/lag}` (1 when ideal).
    alpha: f64,
}

/// Plant state: position [deg] (traverse in [−180, 180)) and speed [deg/s] per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    pub pos: [f64; 2],
    pub vel: [f64; 2],
}

impl Plant {
    pub fn new(lag: f64, dt: f64) -> Self {
        let alpha = if lag > 0.0 { 1.0 - exp(-dt / lag) } else { 1.0 };
        Plant { lag, dt, alpha }
    }

    /// Discrete gain of the lag (1 when ideal).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// One control period with speed command `cmd`: speed follows the lag, position integrates
    /// the new speed; traverse wraps into [−180, 180).
    #[inline]
    pub fn step(&self, s: PlantState, cmd: [f64; 2]) -> PlantState {
        let v0 = s.vel[0] + self.alpha * (cmd[0] - s.vel[0]);
        let v1 = s.vel[1] + self.alpha * (cmd[1] - s.vel[1]);
        PlantState {
            pos: [wrap180(s.pos[0] + v0 * self.dt), s.pos[1] + v1 * self.dt],
            vel: [v0, v1],
        }
    }
}
