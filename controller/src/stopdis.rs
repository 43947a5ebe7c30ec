//! StopDis, thesis Eq. 4.10–4.20: the signed distance an axis travels from speed ω₀ and
//! acceleration a₀ until it is at rest, time-optimally within the acceleration and jerk
//! limits; its inverse for the avoiding speed (Eq. 4.6); and the maximum look-ahead distance of
//! Eq. 4.7.
//!
//! Thesis-as-printed correction: Eq. 4.15 prints the last term of B₁'s numerator as `3j·A₃²`,
//! which is not a distance (deg³/s⁵ against deg⁴/s⁸ for the other terms); the derivation
//! (plateau phase `ω₁·T₂ − a_max·T₂²/2`, `T₂ = A₃/a_max`) gives `3j²·A₃²`, used here. The unit
//! tests check the closed form against a phase-by-phase integration and against the discrete
//! shaper.

use crate::math::{powf, sqrt};
use crate::{sgn, AxisLimits};

/// Eq. 4.10–4.20: signed stopping distance [deg] from `(w0, a0)` under `lim`'s acceleration and
/// jerk limits (the speed limit plays no part).
#[inline]
pub fn stop_dis(w0: f64, a0: f64, lim: &AxisLimits) -> f64 {
    let j = lim.jerk;
    let a_max = lim.acceleration;
    let j_p2 = j * j;
    let a0_p2 = a0 * a0;
    let a0_p3 = a0_p2 * a0;
    let s_w0 = sgn(w0);
    // Eq. 4.10: speed change while the acceleration is brought to zero.
    let w_i = sgn(a0) * a0_p2 / (2.0 * j);
    let s_wi = sgn(w0 + w_i);
    // Eq. 4.11: peak acceleration of the stopping profile.
    let a_x = if s_w0 == s_wi {
        // case sgn(ω₀) = sgn(ω₀ + ω_i): decelerate through a negative peak
        -s_w0 * sqrt(2.0 * a0_p2 + (4.0 * j * w0).abs()) / 2.0
    } else {
        // case sgn(ω₀) ≠ sgn(ω₀ + ω_i): the speed crosses zero; come back
        -s_wi * sqrt((j * (w0 + w_i)).abs())
    };
    if a_max <= a_x.abs() {
        // Eq. 4.12 case d₁ (Eq. 4.13): the acceleration saturates at a_max.
        let a_max_p2 = a_max * a_max;
        let a_max_p4 = a_max_p2 * a_max_p2;
        let a1 = a0 + a_max * s_w0; // Eq. 4.17
        let a1_p2 = a1 * a1;
        let a1_p3 = a1_p2 * a1;
        let a2 = s_w0 * a1_p2 / (2.0 * j); // Eq. 4.18
                                           // Eq. 4.19
        let a3 =
            ((s_w0 * (2.0 * a0 * a1 - a_max_p2) + 2.0 * j * w0 - 2.0 * j * a2) / (2.0 * j)).abs();
        let a3_p2 = a3 * a3;
        // Eq. 4.15 (with 3j²·A₃², see the module note)
        let b1 = s_w0
            * (a_max_p4 + 6.0 * j * w0 * a1 * a_max + 6.0 * j * a0 * a1 * a3 - 3.0 * j_p2 * a3_p2)
            / (6.0 * j_p2 * a_max);
        // Eq. 4.16
        let b2 = (6.0 * j_p2 * w0 * a3 - 6.0 * j_p2 * a3 * a2 + 3.0 * a0 * a1_p2 * a_max
            - a1_p3 * a_max)
            / (6.0 * j_p2 * a_max);
        b1 + b2
    } else {
        // Eq. 4.12 case d₂ (Eq. 4.14): triangular acceleration profile.
        let a4 = s_wi; // Eq. 4.20
        let a_x_p2 = a_x * a_x;
        let a_x_p3 = a_x_p2 * a_x;
        (a0_p3 - 3.0 * a0_p2 * a_x + 3.0 * j * w0 * a0 * a4 + 3.0 * a_x_p3
            - 6.0 * j * w0 * a_x * a4)
            / (3.0 * j_p2)
    }
}

/// Eq. 4.6: the avoiding speed ω_a ≥ 0 whose stopping distance from zero acceleration is
/// `delta` (the virtual barrier δ_e), i.e. the inverse of [`stop_dis`] at `a₀ = 0`.
///
/// From `a₀ = 0` Eq. 4.14 reduces to `ω^{3/2}/√j` (when `√(jω) < a_max`) and Eq. 4.13 to
/// `ω²/(2a_max) + ω·a_max/(2j)`; both are inverted in closed form.
pub fn avoiding_speed(delta: f64, lim: &AxisLimits) -> f64 {
    if delta <= 0.0 {
        return 0.0;
    }
    let j = lim.jerk;
    let a_max = lim.acceleration;
    let a_max_p2 = a_max * a_max;
    // boundary between the two cases: ω* = a_max²/j, StopDis(ω*, 0) = a_max³/j²
    if delta < a_max_p2 * a_max / (j * j) {
        // inverse of d₂: δ = ω^{3/2}/√j
        powf(delta * sqrt(j), 2.0 / 3.0)
    } else {
        // inverse of d₁: ω² + ω·a_max²/j − 2a_max·δ = 0
        let b = a_max_p2 / j;
        (-b + sqrt(b * b + 8.0 * a_max * delta)) / 2.0
    }
}

/// Eq. 4.7: `max(Δ_t^la) = StopDis(ω_max − a_max²/(2j_max), a_max)`, the longest traverse
/// look-ahead distance (without the barrier).
pub fn max_lookahead(lim: &AxisLimits) -> f64 {
    let w = lim.velocity - lim.acceleration * lim.acceleration / (2.0 * lim.jerk);
    stop_dis(w.max(0.0), lim.acceleration, lim)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Phase-by-phase integration of the time-optimal stop (an independent oracle for the
    /// closed form): jerk −σj to the peak, optional plateau, +σj back to zero.
    fn stop_dis_phases(w0: f64, a0: f64, lim: &AxisLimits) -> f64 {
        let (j, am) = (lim.jerk, lim.acceleration);
        let mut s = 0.0;
        let (mut w, mut a) = (w0, a0);
        let mut run = |jerk: f64, t: f64, w: &mut f64, a: &mut f64| {
            s += *w * t + *a * t * t / 2.0 + jerk * t * t * t / 6.0;
            *w += *a * t + jerk * t * t / 2.0;
            *a += jerk * t;
        };
        // direction σ of the peak acceleration: against the speed left after zeroing a₀
        let w_after = w0 + a0 * a0.abs() / (2.0 * j);
        let sig = if w_after > 0.0 {
            -1.0
        } else if w_after < 0.0 {
            1.0
        } else {
            return {
                let t = a0.abs() / j;
                run(-a0.signum() * j, t, &mut w, &mut a);
                s
            };
        };
        // peak a_p (signed σ|a_p|): w + (a² − a_p²)/(2σ j)·... solved directly
        // speed change from a to peak p with jerk σj: (p² − a²)/(2σj); from p to 0: −p²/(2σj)
        // total: w + (p² − a²)/(2σj) − p²/(2σj) ... with plateau when |p| > am.
        let p2 = (a0 * a0 / 2.0 - sig * j * w0).max(0.0);
        let p = sig * p2.sqrt();
        if p.abs() <= am {
            run(sig * j, (p - a0).abs() / j, &mut w, &mut a);
            run(-sig * j, p.abs() / j, &mut w, &mut a);
        } else {
            let pm = sig * am;
            run(sig * j, (pm - a0).abs() / j, &mut w, &mut a);
            // plateau removes the speed left beyond the final ramp's am²/(2j)
            let w_end_ramp = -sig * am * am / (2.0 * j);
            let t2 = ((w - w_end_ramp) / am).abs();
            run(0.0, t2, &mut w, &mut a);
            run(-sig * j, am / j, &mut w, &mut a);
        }
        s
    }

    fn lim() -> AxisLimits {
        AxisLimits {
            velocity: 57.3,
            acceleration: 114.6,
            jerk: 2000.0,
        }
    }

    #[test]
    fn closed_form_matches_phases() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..20_000 {
            let l = AxisLimits {
                velocity: rng.random_range(1.0..100.0),
                acceleration: rng.random_range(5.0..300.0),
                jerk: rng.random_range(50.0..5000.0),
            };
            let w0 = rng.random_range(-l.velocity..l.velocity);
            let a0 = rng.random_range(-l.acceleration..l.acceleration);
            let c = stop_dis(w0, a0, &l);
            let r = stop_dis_phases(w0, a0, &l);
            assert!(
                (c - r).abs() <= 1e-9 * (1.0 + r.abs()),
                "w0={w0} a0={a0} {l:?}: {c} vs {r}"
            );
        }
    }

    #[test]
    fn avoiding_speed_round_trips() {
        let l = lim();
        for k in 1..2000 {
            let delta = k as f64 * 0.005;
            let w = avoiding_speed(delta, &l);
            assert!(
                (stop_dis(w, 0.0, &l) - delta).abs() < 1e-9 * (1.0 + delta),
                "{delta}"
            );
        }
    }

    #[test]
    fn symmetric_and_zero() {
        let l = lim();
        assert_eq!(stop_dis(0.0, 0.0, &l), 0.0);
        for &(w, a) in &[(10.0, 3.0), (40.0, -100.0), (2.0, -114.0), (0.0, 50.0)] {
            assert!((stop_dis(w, a, &l) + stop_dis(-w, -a, &l)).abs() < 1e-12);
        }
    }
}
