//! Look-ahead positions, thesis Eq. 4.1–4.5, and the equivalent look-ahead positions,
//! Eq. 4.7/4.8.
//!
//! Eq. 4.8 as printed keeps the elevation of every equivalent position at p_e^i, which makes
//! the n = 1 position equal to the traverse look-ahead p_t^la (so Alg. 4.1 line 11 could never
//! flag it) and contradicts Fig. 4.4/4.8, where the equivalent position is "caused by both
//! axes" and lies on the vector from p^i to (p_t^i + Δ_t^la, p_e^i + Δ_e^la). We place the
//! n-th position at the fraction (n_c − n + 1)/n_c of that vector, on both axes.

use super::obstacle::wrap180;
use super::{sgn, stop_dis, AxisLimits, AxisState};

/// Eq. 4.2/4.3: `Δ^la = StopDis(ω, a) + sgn(ω)·δ`.
#[inline]
pub fn lookahead_distance(s: AxisState, lim: &AxisLimits, barrier: f64) -> f64 {
    stop_dis(s.w, s.a, lim) + sgn(s.w) * barrier
}

/// Eq. 4.7: `n_c = ⌈max(Δ_t^la) / w_t^o⌉`, with `max(Δ_t^la)` from
/// [`super::max_lookahead`] and `w_t^o` the narrowest obstacle's traverse width. At least 1.
pub fn equivalent_count(max_lookahead: f64, min_width: f64) -> usize {
    if !(min_width > 0.0) || !min_width.is_finite() {
        return 1;
    }
    ((max_lookahead / min_width).ceil() as usize).max(1)
}

/// All look-ahead positions of one control step (Alg. 4.1 line 1).
#[derive(Clone, Debug, Default)]
pub struct LookAhead {
    /// p^i, Eq. 4.1
    pub cur: [f64; 2],
    /// p_e^la, Eq. 4.4
    pub elv: [f64; 2],
    /// p_t^la, Eq. 4.5
    pub tra: [f64; 2],
    /// (p_c^la)_{n=1…n_c}, Eq. 4.8 (see the module note)
    pub equiv: Vec<[f64; 2]>,
}

impl LookAhead {
    /// Fill in the positions for position `p` (traverse in [−180, 180)) and the shaped states.
    pub fn update(&mut self, p: [f64; 2], d_t: f64, d_e: f64, n_c: usize) {
        self.cur = p;
        self.elv = [p[0], p[1] + d_e];
        self.tra = [wrap180(p[0] + d_t), p[1]];
        self.equiv.clear();
        for n in 1..=n_c {
            let f = (n_c - n + 1) as f64 / n_c as f64;
            self.equiv.push([wrap180(p[0] + d_t * f), p[1] + d_e * f]);
        }
    }
}
