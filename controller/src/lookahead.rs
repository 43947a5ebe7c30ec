//! Look-ahead positions, thesis Eq. 4.1–4.5, and the equivalent look-ahead positions,
//! Eq. 4.7/4.8.
//!
//! Eq. 4.8 as printed keeps the elevation of every equivalent position at p_e^i, which makes
//! the n = 1 position equal to the traverse look-ahead p_t^la (so Alg. 4.1 line 11 could never
//! flag it) and contradicts Fig. 4.4/4.8, where the equivalent position is "caused by both
//! axes" and lies on the vector from p^i to (p_t^i + Δ_t^la, p_e^i + Δ_e^la). We place the
//! n-th position at the fraction (n_c − n + 1)/n_c of that vector, on both axes.

use crate::collision_det::collision_det;
use crate::math::{ceil, floor};
use crate::obstacle::{wrap180, Rect};
use crate::{sgn, stop_dis, AxisLimits, AxisState};

/// Eq. 4.2/4.3: `Δ^la = StopDis(ω, a) + sgn(ω)·δ`.
#[inline]
pub fn lookahead_distance(s: AxisState, lim: &AxisLimits, barrier: f64) -> f64 {
    stop_dis(s.w, s.a, lim) + sgn(s.w) * barrier
}

/// Eq. 4.2/4.3 with fix 3 (docs/damping.md): at zero speed the barrier points the way the
/// command `cmd` asks to go instead of vanishing (`sgn(0) = 0`), so a turret standing at a
/// barrier with the command toward the obstacle stays at rest instead of stepping out and back
/// every control period.
#[inline]
pub fn lookahead_distance_at_rest(s: AxisState, cmd: f64, lim: &AxisLimits, barrier: f64) -> f64 {
    if s.w == 0.0 {
        stop_dis(0.0, s.a, lim) + sgn(cmd) * barrier
    } else {
        lookahead_distance(s, lim, barrier)
    }
}

/// Eq. 4.7: `n_c = ⌈max(Δ_t^la) / w_t^o⌉`, with `max(Δ_t^la)` from
/// [`crate::max_lookahead`] and `w_t^o` the narrowest obstacle's traverse width. At least 1.
pub fn equivalent_count(max_lookahead: f64, min_width: f64) -> u64 {
    if min_width.is_nan() || min_width <= 0.0 || min_width.is_infinite() {
        return 1;
    }
    (ceil(max_lookahead / min_width) as u64).max(1)
}

/// All look-ahead positions of one control step (Alg. 4.1 line 1). The n_c equivalent
/// positions are not stored: [`LookAhead::equiv_in`] visits those inside one rectangle, which
/// keeps a step O(n_o) however narrow the obstacles (n_c reaches thousands for 0.1° obstacles).
#[derive(Clone, Copy, Debug, Default)]
pub struct LookAhead {
    /// p^i, Eq. 4.1
    pub cur: [f64; 2],
    /// p_e^la, Eq. 4.4
    pub elv: [f64; 2],
    /// p_t^la, Eq. 4.5
    pub tra: [f64; 2],
    /// `[Δ_t^la, Δ_e^la]`
    pub delta: [f64; 2],
    pub n_c: u64,
}

impl LookAhead {
    /// Fill in the positions for position `p` (traverse in [−180, 180)).
    pub fn update(&mut self, p: [f64; 2], d_t: f64, d_e: f64, n_c: u64) {
        self.cur = p;
        self.elv = [p[0], p[1] + d_e];
        self.tra = [wrap180(p[0] + d_t), p[1]];
        self.delta = [d_t, d_e];
        self.n_c = n_c;
    }

    /// Equivalent position n = 1…n_c, Eq. 4.8 (see the module note): the fraction
    /// (n_c − n + 1)/n_c of the look-ahead vector.
    #[inline]
    pub fn equiv(&self, n: u64) -> [f64; 2] {
        // n ∈ 1..=n_c by the callers; saturating keeps any other n panic-free
        let f = (self.n_c.saturating_sub(n).saturating_add(1)) as f64 / self.n_c as f64;
        [
            wrap180(self.cur[0] + self.delta[0] * f),
            self.cur[1] + self.delta[1] * f,
        ]
    }

    /// Call `visit(point)` for every equivalent position inside `r` (Alg. 4.2), exactly the
    /// ones a loop over n = 1…n_c would find: the parameter interval where the look-ahead
    /// vector crosses `r` is solved for, widened by one index, and each candidate is checked.
    /// `visit` returns false to stop.
    pub fn equiv_in(&self, r: &Rect, mut visit: impl FnMut([f64; 2]) -> bool) {
        let n_c = self.n_c as f64;
        let [p_t, p_e] = self.cur;
        let [d_t, d_e] = self.delta;
        // elevation: p_e + f·d_e ∈ [e0, e1]
        let (mut f_lo, mut f_hi) = (0.0f64, 1.0f64);
        if d_e == 0.0 {
            if p_e < r.e[0] || p_e > r.e[1] {
                return;
            }
        } else {
            let (a, b) = ((r.e[0] - p_e) / d_e, (r.e[1] - p_e) / d_e);
            f_lo = f_lo.max(a.min(b));
            f_hi = f_hi.min(a.max(b));
        }
        if f_lo > f_hi {
            return;
        }
        let mut scan = |lo: f64, hi: f64| -> bool {
            let k_lo = (ceil(lo * n_c) as i64).saturating_sub(1).max(1) as u64;
            let k_hi = (floor(hi * n_c) as i64)
                .saturating_add(1)
                .min(self.n_c as i64);
            for k in k_lo..=(k_hi.max(0) as u64) {
                let pt = self.equiv(self.n_c - k + 1);
                if collision_det(pt, r) && !visit(pt) {
                    return false;
                }
            }
            true
        };
        if d_t == 0.0 {
            scan(f_lo, f_hi);
            return;
        }
        // traverse: p_t + f·d_t ∈ [t0 + 360m, t1 + 360m] for some whole m
        let (x0, x1) = (p_t + f_lo * d_t, p_t + f_hi * d_t);
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let m_lo = (floor((xa - r.t[1]) / 360.0) as i64).saturating_sub(1);
        let m_hi = (ceil((xb - r.t[0]) / 360.0) as i64).saturating_add(1);
        for m in m_lo..=m_hi {
            let sh = 360.0 * m as f64;
            let (a, b) = ((r.t[0] + sh - p_t) / d_t, (r.t[1] + sh - p_t) / d_t);
            let (lo, hi) = (f_lo.max(a.min(b)), f_hi.min(a.max(b)));
            if lo <= hi && !scan(lo, hi) {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `equiv_in` finds exactly the positions a loop over all n_c finds.
    #[test]
    fn equiv_in_matches_full_loop() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..20_000 {
            let mut la = LookAhead::default();
            let n_c: u64 = rng.random_range(1..300);
            la.update(
                [
                    rng.random_range(-180.0..180.0),
                    rng.random_range(-20.0..60.0),
                ],
                rng.random_range(-400.0..400.0),
                rng.random_range(-30.0..30.0),
                n_c,
            );
            let t0 = rng.random_range(-180.0..179.0);
            let r = Rect {
                t: [
                    t0,
                    (t0 + 10f64.powf(rng.random_range(-1.0..2.5))).min(180.0),
                ],
                e: [rng.random_range(-20.0..30.0), 60.0],
            };
            let full: Vec<u64> = (1..=n_c)
                .filter(|&n| collision_det(la.equiv(n), &r))
                .collect();
            let mut fast = Vec::new();
            la.equiv_in(&r, |p| {
                fast.push(p);
                true
            });
            let mut want: Vec<[f64; 2]> = full.iter().map(|&n| la.equiv(n)).collect();
            let key = |p: &[f64; 2]| (p[0].to_bits(), p[1].to_bits());
            want.sort_by_key(key);
            fast.sort_by_key(key);
            fast.dedup();
            assert_eq!(want, fast, "{la:?} {r:?}");
        }
    }
}
