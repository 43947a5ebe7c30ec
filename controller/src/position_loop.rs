//! Position loop in front of End Damping (thesis Fig. 4.2 block 1, §4.2.4): turns a target
//! position into speed commands. The traverse direction (CW or CCW on the circle) is chosen
//! when a target is set, the shorter way round, and kept until the turret is within 90° of the
//! target, so a target near the antipode does not make it flip back and forth. Targets may
//! change at any time.

use crate::math::sqrt;
use crate::obstacle::wrap180;
use crate::AxisLimits;

/// Proportional gain [1/s] of the position loop.
pub const KP: f64 = 2.0;

/// The position controller's state.
#[derive(Clone, Debug, Default)]
pub struct PositionLoop {
    /// The target the direction was chosen for.
    pub target: Option<[f64; 2]>,
    /// +1 CCW (increasing traverse), −1 CW.
    pub dir: f64,
}

impl PositionLoop {
    /// Speed commands `[ω_t, ω_e]` toward `target` from position `pos`.
    pub fn command(&mut self, target: [f64; 2], pos: [f64; 2], lim: &[AxisLimits; 2]) -> [f64; 2] {
        let err_t = wrap180(target[0] - pos[0]);
        if self.target != Some(target) {
            self.target = Some(target);
            self.dir = if err_t >= 0.0 { 1.0 } else { -1.0 };
        }
        // keep the chosen direction while far from the target
        let e_t = if err_t.abs() > 90.0 && err_t.signum() != self.dir {
            err_t + self.dir * 360.0
        } else {
            err_t
        };
        let e_e = target[1] - pos[1];
        [law(e_t, &lim[0]), law(e_e, &lim[1])]
    }

    /// The traverse direction chosen for the current target (+1 CCW, −1 CW).
    pub fn direction(&self) -> f64 {
        self.dir
    }
}

/// `ω = sgn(e)·min(ω_max, K_P|e|, √(a_max|e|))`: proportional near the target, a braking curve
/// at half the deceleration limit further out, the speed limit far away.
fn law(e: f64, lim: &AxisLimits) -> f64 {
    let m = e.abs();
    e.signum() * lim.velocity.min(KP * m).min(sqrt(lim.acceleration * m))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> [AxisLimits; 2] {
        [AxisLimits {
            velocity: 57.3,
            acceleration: 114.6,
            jerk: 2000.0,
        }; 2]
    }

    #[test]
    fn chooses_the_shorter_way_and_keeps_it() {
        let mut pl = PositionLoop::default();
        // 0° → 170°: CCW (positive), 0° → −170°: CW
        assert!(pl.command([170.0, 0.0], [0.0, 0.0], &lim())[0] > 0.0);
        assert_eq!(pl.direction(), 1.0);
        assert!(pl.command([-170.0, 0.0], [0.0, 0.0], &lim())[0] < 0.0);
        assert_eq!(pl.direction(), -1.0);
        // target at 179° from −10°: CCW would be 189°, so CW; halfway round, past the
        // antipode (error now reads +), it keeps going CW
        let mut pl = PositionLoop::default();
        assert!(pl.command([179.0, 0.0], [-10.0, 0.0], &lim())[0] < 0.0);
        assert!(pl.command([179.0, 0.0], [-100.0, 0.0], &lim())[0] < 0.0);
        // near the target it converges from either side
        assert!(pl.command([179.0, 0.0], [-178.0, 0.0], &lim())[0] < 0.0);
        assert!(pl.command([179.0, 0.0], [178.0, 0.0], &lim())[0] > 0.0);
        // elevation toward the target, speed-limited
        let c = pl.command([179.0, 50.0], [179.0, 0.0], &lim());
        assert!(c[1] > 0.0 && c[1] <= 57.3);
    }
}
