//! Closed-loop simulation behind `confmap drive` (contract §3, §5): command source (steps with
//! optional noise, or the position loop) → End Damping (Alg. 4.1) → plant (ideal or
//! first-order lag), one row per control step.

use super::controller::{Controller, Status};
use super::end_damping::{Config, StepInfo};
use super::master_slave::MasterSlave;
use super::noise::Noise;
use super::obstacle::Obstacle;
use super::plant::{Plant, PlantState};
use super::position_loop::PositionLoop;
use super::scenario::{Command, Scenario};
use super::DRIVE_CAPACITY;
use crate::damp::collision_det::collision_det;
use crate::error::Result;

/// One control step of a run (the CSV row of contract §3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Time at the end of the step [s].
    pub t: f64,
    /// Command into End Damping `[ω_t, ω_e]` [deg/s] (user or position loop, noise included).
    pub cmd: [f64; 2],
    /// Plant speed [deg/s].
    pub vel: [f64; 2],
    /// Plant acceleration (difference of speeds over the step) [deg/s²].
    pub acc: [f64; 2],
    /// Plant position [deg], traverse in [−180, 180).
    pub pos: [f64; 2],
}

/// CSV header of `drive -o` (contract §3).
pub const CSV_HEADER: &str = "t_s,cmd_t,cmd_e,vel_t,vel_e,acc_t,acc_e,pos_t,pos_e";

/// The result of a run (the `drive --json` keys).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// The position entered an active obstacle or went beyond an elevation limit. Being inside
    /// an obstacle that appeared around the turret (a hatch opening, §4.1.1.4) does not count
    /// until the turret has left it.
    pub collided: bool,
    /// Time of the first collision [s].
    pub first_collision: Option<f64>,
    pub steps: usize,
    pub max_abs_velocity: [f64; 2],
    pub max_abs_acceleration: [f64; 2],
    pub max_abs_jerk: [f64; 2],
    /// n_c of Eq. 4.7 (the largest over the run, when regrouped).
    pub n_c: usize,
    /// Steps in the emergency branch (Alg. 4.1 lines 23–27).
    pub emergency_steps: usize,
    /// Steps where the braking guard replaced the algorithm's output.
    pub guarded_steps: usize,
    /// Position at the end.
    pub final_pos: [f64; 2],
    /// Groupings of the master's obstacles, the first included (master–slave, §4.4).
    pub regroups: usize,
    /// Obstacles at the start (without the elevation limits).
    pub obstacles: usize,
    /// The obstacles at the start (for plots): the scenario's, or the master's grouped ones.
    pub rects: Vec<Obstacle>,
    /// Steps per ConvOpt value 0–3 (Alg. 4.1 lines 12–22).
    pub conv_opt_steps: [usize; 4],
    /// Steps with `max(TraChk) == 1` (the avoiding phase, lines 33–36).
    pub avoiding_steps: usize,
}

/// Run options beyond the scenario file.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// The braking guard (the fix; off = Algorithm 4.1 as written).
    pub guard: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { guard: true }
    }
}

/// Piecewise-constant lookup: the last row whose time is ≤ `t` (none before the first).
fn at(rows: &[[f64; 3]], t: f64) -> Option<[f64; 2]> {
    let k = rows.partition_point(|r| r[0] <= t);
    (k > 0).then(|| [rows[k - 1][1], rows[k - 1][2]])
}

/// Simulate a scenario; `on_row` sees every control step.
pub fn run(sc: &Scenario, opts: RunOptions, mut on_row: impl FnMut(&Row)) -> Result<Summary> {
    let plant_model = Plant::new(sc.plant_lag, sc.dt);
    let cfg = Config {
        limits: sc.limits,
        barrier: sc.barrier,
        elevation_range: sc.elevation_range,
        plant: plant_model,
        guard: opts.guard,
    };
    let mut master = match &sc.master {
        Some(m) => Some(MasterSlave::load(m, sc.elevation_range)?),
        None => None,
    };
    let mut slave = sc.master.as_ref().map(|m| m.slave_at).unwrap_or([0.0; 2]);
    let initial: Vec<Obstacle> = match master.as_mut() {
        Some(ms) => ms.regroup(slave)?.unwrap_or_default(),
        None => sc.obstacles.clone(),
    };
    let mut ed: Controller<DRIVE_CAPACITY> =
        Controller::new(cfg, &initial).map_err(|s| refused(s, initial.len()))?;
    // contract §5: a run may not begin inside an obstacle that is already there (the master's
    // obstacles come from its C-space, so this is checked here, not only in the scenario).
    if let Some(o) = initial
        .iter()
        .find(|o| !o.elv_limit && o.active(0.0) && collision_det(sc.start, &o.rect))
    {
        return Err(crate::error::Error::input(format!(
            "start [{}, {}] lies inside the obstacle traverse [{}, {}], elevation [{}, {}] active at t = 0: the run would begin in collision",
            sc.start[0], sc.start[1], o.rect.t[0], o.rect.t[1], o.rect.e[0], o.rect.e[1]
        )));
    }
    let mut summary = Summary {
        n_c: ed.n_c() as usize,
        regroups: master.is_some() as usize,
        obstacles: initial.len(),
        rects: initial.clone(),
        ..Summary::default()
    };
    let mut noise = match &sc.command {
        Command::Steps { noise: Some(n), .. } => Some(Noise::new(*n)),
        _ => None,
    };
    let mut ploop = PositionLoop::default();
    let mut p = PlantState {
        pos: sc.start,
        vel: [0.0; 2],
    };
    let n_steps = step_count(sc);
    let mut prev_acc = [0.0; 2];
    // per obstacle: was it active, and is the turret inside since it appeared around it
    let mut was_active: Vec<bool> = vec![false; ed.obstacles().len()];
    let mut trapped: Vec<bool> = vec![false; ed.obstacles().len()];
    mark_trapped(ed.obstacles(), p.pos, 0.0, &mut was_active, &mut trapped);
    for k in 0..n_steps {
        let t = k as f64 * sc.dt;
        // master–slave: move the slave, regroup when its grid cell changes (§4.4.2)
        if let (Some(ms), Some(spec)) = (master.as_mut(), sc.master.as_ref()) {
            if let Some(w) = at(&spec.slave_steps, t) {
                slave = [
                    super::obstacle::wrap180(slave[0] + w[0] * sc.dt),
                    slave[1] + w[1] * sc.dt,
                ];
                if let Some(obs) = ms.regroup(slave)? {
                    ed.set_obstacles(&obs).map_err(|s| refused(s, obs.len()))?;
                    summary.n_c = summary.n_c.max(ed.n_c() as usize);
                    summary.regroups += 1;
                    was_active = vec![false; ed.obstacles().len()];
                    trapped = vec![false; ed.obstacles().len()];
                    mark_trapped(ed.obstacles(), p.pos, t, &mut was_active, &mut trapped);
                }
            }
        }
        let cmd = match &sc.command {
            Command::Steps { steps, .. } => {
                let mut c = at(steps, t).unwrap_or([0.0; 2]);
                if let Some(n) = noise.as_mut() {
                    let v = n.at(t);
                    c = [c[0] + v[0], c[1] + v[1]];
                }
                c
            }
            Command::Position { targets } => match at(targets, t) {
                Some(target) => ploop.command(target, p.pos, &sc.limits),
                None => [0.0; 2],
            },
        };
        // the controller's clock is k·dt, the same t
        let (w, info): ([f64; 2], StepInfo) = ed.step(cmd, p.pos).map_err(|s| refused(s, 0))?;
        let next = plant_model.step(p, w);
        let acc = [
            (next.vel[0] - p.vel[0]) / sc.dt,
            (next.vel[1] - p.vel[1]) / sc.dt,
        ];
        for a in 0..2 {
            summary.max_abs_velocity[a] = summary.max_abs_velocity[a].max(next.vel[a].abs());
            summary.max_abs_acceleration[a] = summary.max_abs_acceleration[a].max(acc[a].abs());
            summary.max_abs_jerk[a] =
                summary.max_abs_jerk[a].max(((acc[a] - prev_acc[a]) / sc.dt).abs());
        }
        prev_acc = acc;
        p = next;
        summary.emergency_steps += info.emergency as usize;
        summary.guarded_steps += (info.guard != 0) as usize;
        summary.conv_opt_steps[info.conv_opt as usize] += 1;
        summary.avoiding_steps += info.tra_chk as usize;
        let t1 = (k + 1) as f64 * sc.dt;
        if hits(
            ed.obstacles(),
            p.pos,
            t1,
            sc.elevation_range,
            &mut was_active,
            &mut trapped,
        ) && !summary.collided
        {
            summary.collided = true;
            summary.first_collision = Some(t1);
        }
        on_row(&Row {
            t: t1,
            cmd,
            vel: p.vel,
            acc,
            pos: p.pos,
        });
    }
    summary.steps = n_steps;
    summary.final_pos = p.pos;
    Ok(summary)
}

/// Why the controller refused the scenario's data (the scenario file was validated, so only
/// an n_c (Eq. 4.7) that saturated or too many obstacles are expected here).
fn refused(s: Status, n_obstacles: usize) -> crate::error::Error {
    let msg = match s {
        Status::NcTooLarge => format!(
            "n_c of Eq. 4.7 = ⌈max look-ahead / narrowest obstacle width⌉ is more than {}: \
             raise limits.acceleration or limits.jerk, lower limits.velocity, or widen the obstacles",
            super::controller::MAX_NC
        ),
        Status::TooManyObstacles => format!(
            "{n_obstacles} obstacles: the controller holds at most {} (obstacle, master.max_obstacles)",
            DRIVE_CAPACITY - 2
        ),
        other => format!("the controller refused the scenario: {other:?}"),
    };
    crate::error::Error::input(msg)
}

/// Steps a run takes (contract §5: `duration / dt`, rounded).
pub fn step_count(sc: &Scenario) -> usize {
    (sc.duration / sc.dt).round() as usize
}

/// Record which obstacles are active at `t` and mark those that appeared around `pos`.
fn mark_trapped(
    obs: &[Obstacle],
    pos: [f64; 2],
    t: f64,
    was_active: &mut [bool],
    trapped: &mut [bool],
) {
    for (i, o) in obs.iter().enumerate() {
        if o.active(t) && !was_active[i] {
            was_active[i] = true;
            if !o.elv_limit && collision_det(pos, &o.rect) {
                trapped[i] = true;
            }
        }
    }
}

/// Collision check after a step: inside an active obstacle (not one it is trapped in since the
/// obstacle appeared), or beyond an elevation limit.
fn hits(
    obs: &[Obstacle],
    pos: [f64; 2],
    t: f64,
    er: [f64; 2],
    was_active: &mut [bool],
    trapped: &mut [bool],
) -> bool {
    mark_trapped(obs, pos, t, was_active, trapped);
    let mut hit = pos[1] < er[0] || pos[1] > er[1];
    for (i, o) in obs.iter().enumerate() {
        if o.elv_limit || !o.active(t) {
            continue;
        }
        let inside = collision_det(pos, &o.rect);
        if trapped[i] && !inside {
            trapped[i] = false;
        }
        hit |= inside && !trapped[i];
    }
    hit
}
