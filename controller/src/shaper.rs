//! SpeedShaper, thesis Algorithm 4.4: a discrete-time jerk-limited speed filter (after the
//! nonlinear filter of the thesis' reference [67]) with the speed and acceleration clips the
//! thesis adds. Implemented line by line as written, MATLAB `sign` semantics (`sgn(0) = 0`).

use crate::math::sqrt;
use crate::sgn;

/// Kinematic limits of one axis [deg/s, deg/s², deg/s³] (the same for both signs, as the
/// thesis assumes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisLimits {
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

/// Shaped speed and acceleration of one axis: `(ω'_c, a'_c)` of Algorithm 4.4.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisState {
    /// ω'_c [deg/s]
    pub w: f64,
    /// a'_c [deg/s²]
    pub a: f64,
}

/// One step of Algorithm 4.4: shape the raw command `w_c` from the previous shaped state `pre`.
///
/// # Returns
/// The new `(ω'_c, a'_c)`. Acceleration is clipped to ±`acceleration` (lines 8–11) and the jerk
/// `j_c` of line 6 is bounded by `jerk` by construction, so `|a'_c − a'_pre| ≤ jerk·t_s`.
/// Speed may overshoot the clipped command by rounding only; see `docs/damping.md` for the
/// measured bound.
#[inline]
pub fn speed_shaper(w_c: f64, pre: AxisState, lim: &AxisLimits, ts: f64) -> AxisState {
    // Alg. 4.4 lines 1–4: speed clip of the raw command.
    let w_c = if w_c > lim.velocity {
        lim.velocity
    } else if w_c < -lim.velocity {
        -lim.velocity
    } else {
        w_c
    };
    // Alg. 4.4 line 5 (all quantities in speed units: d = j·t_s², a_i = t_s·a').
    let w_dif = pre.w - w_c;
    let d = lim.jerk * ts * ts;
    let a_i = ts * pre.a;
    let y = a_i + w_dif;
    let a1 = sqrt(d * (d + 8.0 * y.abs()));
    let a2 = a_i + sgn(y) * (a1 - d) / 2.0;
    let sy = (sgn(y + d) - sgn(y - d)) / 2.0;
    let a = (a_i + y - a2) * sy + a2;
    let sa = (sgn(a + d) - sgn(a - d)) / 2.0;
    // Alg. 4.4 line 6: j_c = −j·sat(a/d).
    let j_c = -lim.jerk * sa * (a / d - sgn(a)) - lim.jerk * sgn(a);
    // Alg. 4.4 lines 7–11: integrate jerk, clip acceleration.
    let a_c = (pre.a + j_c * ts).clamp(-lim.acceleration, lim.acceleration);
    // Alg. 4.4 lines 12–13.
    AxisState {
        w: pre.w + a_c * ts,
        a: a_c,
    }
}

/// Algorithm 4.4 with a terminal settle (our fix, docs/damping.md): as written, the filter
/// never comes to rest; it ends in a limit cycle (|a'| ≤ j·t_s) whose mean speed is not exactly
/// the command, so a turret "at rest" creeps (measured up to 0.03° in 10 s at coarse steps).
/// When the command can be met exactly in this step within the jerk and acceleration limits
/// (`|ω_c − ω'_pre| ≤ j·t_s²` and `|(ω_c − ω'_pre)/t_s − a'_pre| ≤ j·t_s`), this does so; the next
/// step then zeroes the acceleration (`|a'| ≤ j·t_s`) and the state stays exactly on the command.
/// Otherwise it is Algorithm 4.4 as written.
#[inline]
pub fn speed_shaper_settled(w_c: f64, pre: AxisState, lim: &AxisLimits, ts: f64) -> AxisState {
    let w_c = w_c.clamp(-lim.velocity, lim.velocity);
    let d = lim.jerk * ts * ts;
    let dw = w_c - pre.w;
    if dw.abs() <= d {
        let a = dw / ts;
        if (a - pre.a).abs() <= lim.jerk * ts && a.abs() <= lim.acceleration {
            return AxisState { w: w_c, a };
        }
    }
    speed_shaper(w_c, pre, lim, ts)
}

/// The shaper End Damping uses: as written, or with the terminal settle.
#[inline]
pub fn shape(settle: bool, w_c: f64, pre: AxisState, lim: &AxisLimits, ts: f64) -> AxisState {
    if settle {
        speed_shaper_settled(w_c, pre, lim, ts)
    } else {
        speed_shaper(w_c, pre, lim, ts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaches_step_command_within_limits() {
        // Fig. 4.13: a 60 °/s command shaped with 57.3 °/s, 114.6 °/s², 343.8 °/s³.
        let lim = AxisLimits {
            velocity: 57.3,
            acceleration: 114.6,
            jerk: 343.8,
        };
        let ts = 1e-3;
        let mut s = AxisState::default();
        for _ in 0..3000 {
            let n = speed_shaper(60.0, s, &lim, ts);
            assert!(((n.a - s.a) / ts).abs() <= lim.jerk * (1.0 + 1e-9));
            assert!(n.a.abs() <= lim.acceleration);
            assert!(n.w <= lim.velocity + lim.jerk * ts * ts, "{}", n.w);
            s = n;
        }
        // at rest on the command, within the limit cycle of the algorithm as written
        assert!((s.w - 57.3).abs() <= lim.jerk * ts * ts, "{s:?}");
        assert!(s.a.abs() <= lim.jerk * ts, "{s:?}");
    }

    #[test]
    fn settled_comes_exactly_to_rest_within_limits() {
        let lim = AxisLimits {
            velocity: 57.3,
            acceleration: 114.6,
            jerk: 2000.0,
        };
        let ts = 2e-3;
        let mut s = AxisState { w: 40.0, a: -100.0 };
        for _ in 0..2000 {
            let n = speed_shaper_settled(0.0, s, &lim, ts);
            assert!(((n.a - s.a) / ts).abs() <= lim.jerk * (1.0 + 1e-9));
            assert!(n.a.abs() <= lim.acceleration);
            s = n;
        }
        assert_eq!(s, AxisState { w: 0.0, a: 0.0 });
    }
}
