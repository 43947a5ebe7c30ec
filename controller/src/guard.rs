//! Braking guard: the fix for the geometries where Algorithm 4.1 as written collides
//! (docs/damping.md, "Thesis as written").
//!
//! Invariant: after every step, braking both axes from the new state with Algorithm 4.4
//! (command 0) keeps the plant out of every active obstacle. A candidate command is accepted
//! only if that holds from the state it leads to; braking itself continues a braking
//! trajectory already checked, so some candidate always passes while the obstacles stay the
//! same. The check is first a box test (each axis' braking is monotone and ends within the
//! StopDis tolerance of `p + StopDis`), then, only if the box touches an obstacle, an exact
//! step-by-step simulation with the same shaper and plant.

use crate::obstacle::Rect;
use crate::obstacle::{wrap180, Obstacle};
use crate::plant::{Plant, PlantState};
use crate::{sgn, speed_shaper_settled, stop_dis, AxisLimits, AxisState};

/// Most steps the exact check simulates before giving up (counts as unsafe).
pub const MAX_SIM_STEPS: usize = 20_000;

/// Is braking from `(plant, state)` collision-free? `state` is the shaped command about to be
/// applied at this step.
pub fn braking_safe(
    plant_model: &Plant,
    plant: PlantState,
    state: [AxisState; 2],
    lim: &[AxisLimits; 2],
    obstacles: &[Obstacle],
    t: f64,
) -> bool {
    let mut p = plant;
    let mut s = state;
    let mut cmd = [s[0].w, s[1].w];
    for k in 0..MAX_SIM_STEPS {
        if k % 8 == 0 && box_free(plant_model, p, s, lim, obstacles, t) {
            return true;
        }
        p = plant_model.step(p, cmd);
        if obstacles
            .iter()
            .any(|o| o.active(t) && inside(p.pos, &o.rect))
        {
            return false;
        }
        s = [
            speed_shaper_settled(0.0, s[0], &lim[0], plant_model.dt),
            speed_shaper_settled(0.0, s[1], &lim[1], plant_model.dt),
        ];
        cmd = [s[0].w, s[1].w];
    }
    false
}

/// Interval [lo, hi] covering one axis' braking path from plant speed `v` with the next command
/// `s` (already shaped), or `None` when the path is not monotone (the speed reverses).
#[inline]
fn braking_interval(
    pm: &Plant,
    pos: f64,
    v: f64,
    s: AxisState,
    lim: &AxisLimits,
) -> Option<[f64; 2]> {
    let dt = pm.dt;
    let band = lim.jerk * dt * dt;
    let sw = sgn(s.w);
    if s.w == 0.0 && s.a == 0.0 {
        // commanded rest (the settle holds it exactly): only the lag's coasting is left,
        // Σ_k (1 − α)^k·v·dt = v·dt·(1/α − 1), monotone
        let tail = v * (1.0 / pm.alpha() - 1.0) * dt;
        return Some([pos.min(pos + tail) - 1e-9, pos.max(pos + tail) + 1e-9]);
    }
    if s.w.abs() <= band && s.a.abs() <= 2.0 * lim.jerk * dt && v.abs() <= band {
        // the settle brings it exactly to rest within two steps (the lag adds at most τ·|v|)
        let m = 2.0 * band * dt + pm.lag * v.abs() + 1e-9;
        return Some([pos - m, pos + m]);
    }
    if sw == 0.0 || (sgn(v) != 0.0 && sgn(v) != sw) {
        return None;
    }
    // reversal: Eq. 4.11 second case (a₀ so far against the motion that the speed crosses zero)
    let w_i = sgn(s.a) * s.a * s.a / (2.0 * lim.jerk);
    if sgn(s.w + w_i) != sw {
        return None;
    }
    let tail = v * (1.0 / pm.alpha() - 1.0) * dt; // extra travel of the lag
    let d = s.w * dt + stop_dis(s.w, s.a, lim) + tail;
    let m = 2.0 * (s.w.abs() + lim.acceleration * lim.acceleration / lim.jerk) * dt
        + 2.0 * band * dt
        + 1e-9;
    Some([pos.min(pos + d) - m, pos.max(pos + d) + m])
}

/// Inside a rectangle that may reach past ±180° (the grown obstacles): Algorithm 4.2 one turn
/// down, as is and one turn up.
#[inline]
fn inside(p: [f64; 2], o: &Rect) -> bool {
    p[1] <= o.e[1]
        && p[1] >= o.e[0]
        && [p[0] - 360.0, p[0], p[0] + 360.0]
            .iter()
            .any(|&x| x <= o.t[1] && x >= o.t[0])
}

/// The box test.
#[inline]
fn box_free(
    pm: &Plant,
    p: PlantState,
    s: [AxisState; 2],
    lim: &[AxisLimits; 2],
    obstacles: &[Obstacle],
    t: f64,
) -> bool {
    let Some(bt) = braking_interval(pm, p.pos[0], p.vel[0], s[0], &lim[0]) else {
        return false;
    };
    let Some(be) = braking_interval(pm, p.pos[1], p.vel[1], s[1], &lim[1]) else {
        return false;
    };
    !obstacles.iter().any(|o| {
        o.active(t) && be[0] <= o.rect.e[1] && be[1] >= o.rect.e[0] && arc_overlaps(bt, o.rect.t)
    })
}

/// Does the traverse interval `b` (any real numbers, length < 360) meet `[o0, o1]` ⊂ [−180, 180]
/// on the circle?
#[inline]
fn arc_overlaps(b: [f64; 2], o: [f64; 2]) -> bool {
    if b[1] - b[0] >= 360.0 {
        return true;
    }
    let lo = wrap180(b[0]);
    let hi = lo + (b[1] - b[0]);
    (lo <= o[1] && hi >= o[0])
        || (lo - 360.0 <= o[1] && hi - 360.0 >= o[0])
        || (lo + 360.0 <= o[1] && hi + 360.0 >= o[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn arcs() {
        assert!(arc_overlaps([175.0, 185.0], [-180.0, -178.0]));
        assert!(!arc_overlaps([175.0, 179.0], [-180.0, -178.0]));
        assert!(arc_overlaps([-190.0, -185.0], [170.0, 178.0]));
    }
}
