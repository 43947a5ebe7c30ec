//! SpeedShaper, thesis Algorithm 4.4: a discrete-time jerk-limited speed filter (after the
//! nonlinear filter of the thesis' reference [67]) with the speed and acceleration clips the
//! thesis adds. Implemented line by line as written, MATLAB `sign` semantics (`sgn(0) = 0`).

use super::sgn;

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
    let a1 = (d * (d + 8.0 * y.abs())).sqrt();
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
}
