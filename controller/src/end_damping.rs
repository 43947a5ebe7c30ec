//! End Damping, thesis Algorithm 4.1: shapes the user's (or the position loop's) speed
//! commands so that the turret never enters an obstacle or an elevation limit, within the
//! speed, acceleration and jerk limits, applying the user's command whenever it is safe.
//!
//! Uses CollisionDet (Alg. 4.2), ConvAxis (Alg. 4.3), SpeedShaper (Alg. 4.4), the look-ahead
//! positions (Eq. 4.1–4.5, 4.8) and n_c (Eq. 4.7). With [`Config::guard`] on, the braking guard
//! ([`crate::guard`]) vets each output (the fix for the failures of the algorithm as written,
//! docs/damping.md).

use crate::collision_det::collision_det;
use crate::conv_axis::{conv_axis, CONV_ELEVATION};
use crate::guard::braking_safe;
use crate::lookahead::{
    equivalent_count, lookahead_distance, lookahead_distance_at_rest, LookAhead,
};
use crate::obstacle::{Hang, Obstacle};
use crate::plant::{Plant, PlantState};
use crate::{avoiding_speed, max_lookahead, shape, AxisLimits, AxisState, Status};

/// Fixed parameters of one End Damping instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// `[traverse, elevation]` limits.
    pub limits: [AxisLimits; 2],
    /// Virtual barriers `[δ_t, δ_e]` [deg] (Fig. 4.6).
    pub barrier: [f64; 2],
    /// `[lower, upper]` elevation limits [deg].
    pub elevation_range: [f64; 2],
    /// The closed speed loop the guard predicts (and `drive` simulates).
    pub plant: Plant,
    /// Our fixes (default in `drive`): vet every output with the braking guard and shape with
    /// the terminal settle ([`crate::shaper::speed_shaper_settled`]); off = thesis as written.
    pub guard: bool,
}

/// Clearance [deg] the braking guard keeps from every obstacle and limit: covers the slow
/// creep of Algorithm 4.4's limit cycle at rest (docs/damping.md).
pub const GUARD_MARGIN: f64 = 0.02;

/// What Algorithm 4.1 decided in one step (for tests and traces).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepInfo {
    /// ConvOpt of lines 12–22: 0 none, 1 traverse, 2 elevation, 3 double-acting.
    pub conv_opt: u8,
    /// Line 23: the current position is inside an obstacle.
    pub emergency: bool,
    /// `max(TraChk) == 1`.
    pub tra_chk: bool,
    /// `max(ElvChk) == 1`.
    pub elv_chk: bool,
    /// Guard: 0 the algorithm's output passed (or guard off), 1 traverse kept and elevation
    /// braked, 2 traverse braked, 3 both braked, 4 passed only without the margin, 5 nothing
    /// passed (both braked).
    pub guard: u8,
}

/// Algorithm 4.1 with its state (ω'_pre, a'_pre per axis), for at most `N` obstacles (the two
/// elevation limits included: `N − 2` user obstacles).
///
/// # Memory
/// Two copies of each obstacle slot (as given, and grown by the guard margin) plus a fixed
/// part: `tests/damp_core.rs` measures `size_of::<EndDamping<N>>()` against
/// [`state_bytes`].
#[derive(Clone, Debug)]
pub struct EndDamping<const N: usize> {
    cfg: Config,
    /// User obstacles followed by the two elevation-limit obstacles; `len` of them are used.
    obstacles: [Obstacle; N],
    /// The same, grown by [`GUARD_MARGIN`] on every side, for the guard.
    inflated: [Obstacle; N],
    len: usize,
    n_c: u64,
    /// ω_a of Eq. 4.6 for the elevation axis.
    w_a: f64,
    state: [AxisState; 2],
    la: LookAhead,
}

/// Bytes of an [`EndDamping`] with room for `n` user obstacles (`N = n + 2`) on this target.
pub const fn state_bytes(n: usize) -> usize {
    core::mem::size_of::<EndDamping<0>>() + 2 * (n + 2) * core::mem::size_of::<Obstacle>()
}

impl<const N: usize> EndDamping<N> {
    /// A controller at rest for `obstacles` (without the elevation limits: they are added).
    /// Fails only when they do not fit: more than `N − 2` user obstacles.
    pub fn new(cfg: Config, obstacles: &[Obstacle]) -> Result<Self, Status> {
        let mut ed = EndDamping {
            cfg,
            obstacles: [Obstacle::EMPTY; N],
            inflated: [Obstacle::EMPTY; N],
            len: 0,
            n_c: 1,
            w_a: avoiding_speed(cfg.barrier[1], &cfg.limits[1]),
            state: [AxisState::default(); 2],
            la: LookAhead::default(),
        };
        ed.set_obstacles(obstacles)?;
        Ok(ed)
    }

    /// Replace the obstacles (master–slave regrouping, §4.4.2) and recompute n_c (Eq. 4.7).
    /// Elevation-limit obstacles in `obstacles` are skipped (the limits are added last). On
    /// [`Status::TooManyObstacles`] nothing changes.
    pub fn set_obstacles(&mut self, obstacles: &[Obstacle]) -> Result<(), Status> {
        let users = obstacles.iter().filter(|o| !o.elv_limit);
        if users.clone().count() > N.saturating_sub(2) {
            return Err(Status::TooManyObstacles);
        }
        let mut len = 0;
        let mut min_w = f64::INFINITY;
        for (slot, o) in self.obstacles.iter_mut().zip(users) {
            *slot = *o;
            min_w = min_w.min(o.rect.width());
            len += 1;
        }
        self.n_c = equivalent_count(max_lookahead(&self.cfg.limits[0]), min_w);
        for (slot, o) in self.obstacles[len..]
            .iter_mut()
            .zip(Obstacle::limits(self.cfg.elevation_range))
        {
            *slot = o;
            len += 1;
        }
        self.len = len;
        let m = GUARD_MARGIN;
        for (g, o) in self.inflated.iter_mut().zip(&self.obstacles[..len]) {
            *g = *o;
            if o.rect.t[1] - o.rect.t[0] < 360.0 - 2.0 * m {
                g.rect.t = [o.rect.t[0] - m, o.rect.t[1] + m];
            }
            g.rect.e = [o.rect.e[0] - m, o.rect.e[1] + m];
        }
        Ok(())
    }

    /// n_c of Eq. 4.7 for the current obstacles.
    pub fn n_c(&self) -> u64 {
        self.n_c
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// ω_a of Eq. 4.6.
    pub fn avoiding_speed(&self) -> f64 {
        self.w_a
    }

    /// The obstacles, elevation limits last.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles[..self.len]
    }

    /// Shaped speed and acceleration per axis (ω'_pre, a'_pre).
    pub fn state(&self) -> [AxisState; 2] {
        self.state
    }

    /// One control step at time `t`: the commands `cmd = [ω_t, ω_e]`, the measured plant
    /// state; returns the shaped speeds `[ω'_t, ω'_e]` (Alg. 4.1 line 43).
    pub fn step(&mut self, cmd: [f64; 2], plant: PlantState, t: f64) -> ([f64; 2], StepInfo) {
        let cfg = &self.cfg;
        let [lim_t, lim_e] = &cfg.limits;
        let ts = cfg.plant.dt;
        let delta_e = cfg.barrier[1];
        // line 1: look-ahead positions (Eq. 4.2–4.5, 4.8) from the shaped state
        let (d_t, d_e) = if cfg.guard {
            (
                lookahead_distance_at_rest(self.state[0], cmd[0], lim_t, cfg.barrier[0]),
                lookahead_distance_at_rest(self.state[1], cmd[1], lim_e, delta_e),
            )
        } else {
            (
                lookahead_distance(self.state[0], lim_t, cfg.barrier[0]),
                lookahead_distance(self.state[1], lim_e, delta_e),
            )
        };
        self.la.update(plant.pos, d_t, d_e, self.n_c);

        // lines 2–11: control points; lines 12–22: converging axis
        let mut info = StepInfo::default();
        let mut emrg: Option<Hang> = None;
        let mut tra: Option<Hang> = None;
        let mut conv_first = 0u8;
        let mut n_hit = 0usize;
        let mut differ = false;
        for o in self.obstacles[..self.len].iter().filter(|o| o.active(t)) {
            let elv = collision_det(self.la.elv, &o.rect); // line 3
            let trc = collision_det(self.la.tra, &o.rect); // line 4
            if collision_det(self.la.cur, &o.rect) && emrg.is_none() {
                emrg = Some(o.hang); // line 5
            }
            if trc && tra.is_none() {
                tra = Some(o.hang);
            }
            info.elv_chk |= elv;
            if o.elv_limit || elv || trc {
                continue; // lines 7–8; line 11: GlobalChk = EquivChk − ElvChk − TraChk ≤ 0
            }
            // lines 10–11, 17–20: equivalent positions inside O(i), their converging axis
            let mut ax = 0u8;
            self.la.equiv_in(&o.rect, |p| {
                ax = ax.max(conv_axis(p, &o.rect, delta_e));
                ax < CONV_ELEVATION // 2 is the max: stop early
            });
            if ax > 0 {
                n_hit += 1; // line 13
                if conv_first == 0 {
                    conv_first = ax;
                } else if conv_first != ax {
                    differ = true; // line 14
                }
            }
        }
        info.tra_chk = tra.is_some();
        info.conv_opt = if n_hit > 1 && differ { 3 } else { conv_first }; // lines 14–22

        // lines 23–41: the commands given to the shapers
        let (c_t, c_e) = if let Some(h) = emrg {
            info.emergency = true;
            // line 25: lower-hang → rise, upper-hang → depress
            (
                0.0,
                if h == Hang::Lower {
                    self.w_a
                } else {
                    -self.w_a
                },
            )
        } else {
            let conv = info.conv_opt;
            let c_t = if tra.is_some() || conv == 1 || conv == 3 {
                0.0
            } else {
                cmd[0]
            }; // 29–32
            let c_e = if let Some(h) = tra {
                if h == Hang::Lower {
                    self.w_a
                } else {
                    -self.w_a
                } // lines 33–36
            } else if info.elv_chk || conv == 2 || conv == 3 {
                0.0 // line 39
            } else {
                cmd[1] // line 41
            };
            (c_t, c_e)
        };
        let cand = [
            shape(cfg.guard, c_t, self.state[0], lim_t, ts),
            shape(cfg.guard, c_e, self.state[1], lim_e, ts),
        ];

        let chosen = if cfg.guard && emrg.is_none() {
            let (grown, real) = (&self.inflated[..self.len], &self.obstacles[..self.len]);
            let safe = |s: [AxisState; 2], obs: &[Obstacle]| {
                braking_safe(&cfg.plant, plant, s, &cfg.limits, obs, t)
            };
            if safe(cand, grown) {
                cand
            } else {
                let brake = [
                    shape(true, 0.0, self.state[0], lim_t, ts),
                    shape(true, 0.0, self.state[1], lim_e, ts),
                ];
                let options = [
                    (1u8, [cand[0], brake[1]]),
                    (2, [brake[0], cand[1]]),
                    (3, brake),
                ];
                // with the margin; then (the margin eaten by the shaper's creep at rest) without
                // it; then brake anyway: braking continues the trajectory checked last step
                let pick = options
                    .iter()
                    .find(|(_, s)| safe(*s, grown))
                    .copied()
                    .or_else(|| {
                        [(4u8, cand), (4, options[0].1), (4, options[1].1)]
                            .into_iter()
                            .find(|(_, s)| safe(*s, real))
                    });
                let (k, s) = pick.unwrap_or((5, brake));
                info.guard = k;
                s
            }
        } else {
            cand
        };
        self.state = chosen; // line 42
        ([chosen[0].w, chosen[1].w], info)
    }
}
