//! The End Damping scenario file (contract §5): TOML in, a validated [`Scenario`] out. Every
//! error names the file and the field (exit code 2).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::noise::NoiseSpec;
use super::obstacle::{Hang, Obstacle, Rect};
use super::AxisLimits;
use crate::error::{Error, Result};

/// Tolerance [deg] for "touches an elevation limit".
pub const TOUCH_EPS: f64 = 1e-9;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    dt: f64,
    duration: f64,
    start: Vec<f64>,
    elevation_range: Vec<f64>,
    barrier: Vec<f64>,
    plant_lag: Option<f64>,
    limits: RawLimits,
    #[serde(default)]
    obstacle: Vec<RawObstacle>,
    command: RawCommand,
    master: Option<RawMaster>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    velocity: Vec<f64>,
    acceleration: Vec<f64>,
    jerk: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    traverse: Vec<f64>,
    elevation: Vec<f64>,
    active_from: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCommand {
    kind: String,
    steps: Option<Vec<Vec<f64>>>,
    targets: Option<Vec<Vec<f64>>>,
    noise: Option<RawNoise>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    seed: u64,
    power: f64,
    sample_time: f64,
    clip: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaster {
    cspace: PathBuf,
    axes: Vec<String>,
    slave_at: Vec<f64>,
    max_obstacles: Option<usize>,
    slave_steps: Option<Vec<Vec<f64>>>,
}

/// What drives the turret.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// From time `t` on, speed `[ω_t, ω_e]`: rows `[t, ω_t, ω_e]`, plus optional noise.
    Steps {
        steps: Vec<[f64; 3]>,
        noise: Option<NoiseSpec>,
    },
    /// From time `t` on, go to `[p_t, p_e]` through the position loop: rows `[t, p_t, p_e]`.
    Position { targets: Vec<[f64; 3]> },
}

/// Master–slave driving on a 4-D C-space (thesis §4.4.1).
#[derive(Clone, Debug, PartialEq)]
pub struct MasterSpec {
    /// The `.cspace` file (resolved against the scenario's folder).
    pub cspace: PathBuf,
    /// `[traverse, elevation]` axis names of the driven (master) turret.
    pub axes: [String; 2],
    /// The other (slave) turret's `[traverse, elevation]` [deg].
    pub slave_at: [f64; 2],
    /// n_o of Algorithm 4.5 (default 6).
    pub max_obstacles: usize,
    /// Optional (extension, §4.4.2 instant multi-driving): from time `t` on, the slave moves at
    /// `[ω_t, ω_e]`; the master's obstacles are regrouped whenever its grid cell changes.
    pub slave_steps: Vec<[f64; 3]>,
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub dt: f64,
    pub duration: f64,
    /// `[traverse, elevation]`, traverse wrapped into [−180, 180).
    pub start: [f64; 2],
    pub elevation_range: [f64; 2],
    pub barrier: [f64; 2],
    pub plant_lag: f64,
    pub limits: [AxisLimits; 2],
    pub obstacles: Vec<Obstacle>,
    pub command: Command,
    pub master: Option<MasterSpec>,
}

fn bad(field: &str, msg: impl std::fmt::Display) -> Error {
    Error::input(format!("{field}: {msg}"))
}

fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(
            field,
            format!("must be a finite number, got {}", crate::term::num(v)),
        ))
    }
}

fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(bad(
            field,
            format!("must be a positive number, got {}", crate::term::num(v)),
        ))
    }
}

/// Accepted ranges (contract §5): what keeps the thesis quantities (StopDis Eq. 4.10–4.20,
/// n_c Eq. 4.7, ω_a Eq. 4.6) finite and every loop bounded. The controller's own (the core
/// checks its inputs against the same numbers), plus the run's length.
pub mod ranges {
    pub use confmap_controller::controller::ranges::*;
    pub use confmap_controller::controller::MAX_NC as MAX_NC_U64;
    /// duration [s] (10⁹ steps at most, and the memory budget).
    pub const DURATION: f64 = 1e7;
    /// Control steps per run.
    pub const MAX_STEPS: f64 = 1e9;
    /// n_c of Eq. 4.7: a step visits O(n_o), but n_c itself must be a count.
    pub const MAX_NC: usize = MAX_NC_U64 as usize;
}

/// A vector field with exactly `N` values.
fn fixed<const N: usize>(field: &str, v: &[f64]) -> Result<[f64; N]> {
    <[f64; N]>::try_from(v).map_err(|_| {
        bad(
            field,
            format!("has {} values, expected exactly {N}", v.len()),
        )
    })
}

/// A finite value within `[-max, max]`.
fn bounded(field: &str, v: f64, max: f64) -> Result<f64> {
    finite(field, v)?;
    if v.abs() > max {
        return Err(bad(
            field,
            format!(
                "{} is beyond the accepted ±{}",
                crate::term::num(v),
                crate::term::num(max)
            ),
        ));
    }
    Ok(v)
}

/// A value within `[lo, hi]` (a positive physical limit).
fn within(field: &str, v: f64, (lo, hi): (f64, f64)) -> Result<f64> {
    positive(field, v)?;
    if !(lo..=hi).contains(&v) {
        return Err(bad(
            field,
            format!(
                "{} is outside the accepted range [{lo:e}, {hi:e}]",
                crate::term::num(v)
            ),
        ));
    }
    Ok(v)
}

/// Rows `[t, a, b]` with exactly three values each, times finite and non-decreasing, values
/// within `max`.
fn timed_rows(field: &str, raw: &[Vec<f64>], max: f64) -> Result<Vec<[f64; 3]>> {
    let rows: Vec<[f64; 3]> = raw
        .iter()
        .enumerate()
        .map(|(k, r)| fixed::<3>(&format!("{field}[{k}]"), r))
        .collect::<Result<_>>()?;
    if rows.is_empty() {
        return Err(bad(field, "needs at least one row [t, a, b]"));
    }
    for (k, r) in rows.iter().enumerate() {
        bounded(&format!("{field}[{k}][0]"), r[0], ranges::DURATION)?;
        bounded(&format!("{field}[{k}][1]"), r[1], max)?;
        bounded(&format!("{field}[{k}][2]"), r[2], max)?;
        for (c, v) in r.iter().enumerate() {
            finite(&format!("{field}[{k}][{c}]"), *v)?;
        }
        if k > 0 && r[0] < rows[k - 1][0] {
            return Err(bad(
                &format!("{field}[{k}][0]"),
                format!(
                    "times must not decrease ({} after {})",
                    r[0],
                    rows[k - 1][0]
                ),
            ));
        }
    }
    Ok(rows)
}

impl Scenario {
    /// Read and validate a scenario file; errors are prefixed with the path.
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = crate::input::read_text(path, crate::input::Kind::Scenario)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Scenario::parse(&text, &base).map_err(|e| e.context(crate::term::shown(&path)))
    }

    /// Parse and validate scenario text; relative paths resolve against `base`.
    pub fn parse(text: &str, base: &Path) -> Result<Scenario> {
        let raw: RawScenario =
            toml::from_str(text).map_err(|e| Error::input(e.to_string().trim_end().to_string()))?;
        let dt = within("dt", raw.dt, ranges::DT)?;
        let duration = positive("duration", raw.duration)?;
        if duration > ranges::DURATION {
            return Err(bad(
                "duration",
                format!(
                    "{duration} s is beyond the accepted {:e} s",
                    ranges::DURATION
                ),
            ));
        }
        let steps = (duration / dt).round();
        if steps < 1.0 {
            return Err(bad(
                "duration",
                format!(
                    "{duration} s at dt = {dt} s is no control step at all (duration must be ≥ dt)"
                ),
            ));
        }
        if steps > ranges::MAX_STEPS {
            return Err(bad(
                "duration",
                format!(
                    "{duration} s at dt = {dt} s is {steps:e} steps, more than {:e}",
                    ranges::MAX_STEPS
                ),
            ));
        }
        let limits = {
            let l = &raw.limits;
            let vel = fixed::<2>("limits.velocity", &l.velocity)?;
            let acc = fixed::<2>("limits.acceleration", &l.acceleration)?;
            let jerk = fixed::<2>("limits.jerk", &l.jerk)?;
            let mut out = [AxisLimits {
                velocity: 0.0,
                acceleration: 0.0,
                jerk: 0.0,
            }; 2];
            for (k, o) in out.iter_mut().enumerate() {
                o.velocity = within(&format!("limits.velocity[{k}]"), vel[k], ranges::VELOCITY)?;
                o.acceleration = within(
                    &format!("limits.acceleration[{k}]"),
                    acc[k],
                    ranges::ACCELERATION,
                )?;
                o.jerk = within(&format!("limits.jerk[{k}]"), jerk[k], ranges::JERK)?;
            }
            out
        };
        let er_raw = fixed::<2>("elevation_range", &raw.elevation_range)?;
        let er = [
            bounded("elevation_range[0]", er_raw[0], ranges::ANGLE)?,
            bounded("elevation_range[1]", er_raw[1], ranges::ANGLE)?,
        ];
        if er[0] >= er[1] {
            return Err(bad(
                "elevation_range",
                format!(
                    "lower limit {} must be below the upper limit {}",
                    er[0], er[1]
                ),
            ));
        }
        let barrier_raw = fixed::<2>("barrier", &raw.barrier)?;
        let mut barrier = [0.0; 2];
        for (k, b) in barrier.iter_mut().enumerate() {
            *b = bounded(&format!("barrier[{k}]"), barrier_raw[k], ranges::BARRIER)?;
            if *b < 0.0 {
                return Err(bad(
                    &format!("barrier[{k}]"),
                    format!("must be ≥ 0, got {b}"),
                ));
            }
        }
        let plant_lag = bounded("plant_lag", raw.plant_lag.unwrap_or(0.0), ranges::LAG)?;
        if plant_lag < 0.0 {
            return Err(bad("plant_lag", format!("must be ≥ 0, got {plant_lag}")));
        }
        let start = fixed::<2>("start", &raw.start)?;
        let start_t = bounded("start[0]", start[0], ranges::ANGLE)?;
        let start_e = bounded("start[1]", start[1], ranges::ANGLE)?;
        if start_e <= er[0] || start_e >= er[1] {
            return Err(bad(
                "start[1]",
                format!(
                    "elevation {start_e} must lie strictly inside elevation_range [{}, {}]",
                    er[0], er[1]
                ),
            ));
        }
        let cap = super::DRIVE_CAPACITY - 2;
        if raw.obstacle.len() > cap {
            return Err(bad(
                "obstacle",
                format!(
                    "{} obstacles, the controller holds at most {cap}",
                    raw.obstacle.len()
                ),
            ));
        }
        let mut obstacles = Vec::with_capacity(raw.obstacle.len());
        for (i, o) in raw.obstacle.iter().enumerate() {
            let ob = validate_obstacle(i, o, er)?;
            let p = [super::obstacle::wrap180(start_t), start_e];
            if ob.active(0.0) && super::collision_det::collision_det(p, &ob.rect) {
                return Err(bad(
                    &format!("obstacle[{i}]"),
                    format!(
                        "the start [{}, {}] lies inside this obstacle, active from t = 0: the run would begin in collision (contract §5)",
                        p[0], p[1]
                    ),
                ));
            }
            obstacles.push(ob);
        }
        let command = match raw.command.kind.as_str() {
            "steps" => {
                if raw.command.targets.is_some() {
                    return Err(bad("command.targets", "only for kind = \"position\""));
                }
                let steps = raw
                    .command
                    .steps
                    .ok_or_else(|| bad("command.steps", "required for kind = \"steps\""))?;
                let steps = timed_rows("command.steps", &steps, ranges::VELOCITY.1)?;
                let noise = match raw.command.noise {
                    None => None,
                    Some(n) => Some(NoiseSpec {
                        seed: n.seed,
                        power: {
                            let p = bounded("command.noise.power", n.power, 1e12)?;
                            if p < 0.0 {
                                return Err(bad(
                                    "command.noise.power",
                                    format!("must be ≥ 0, got {p}"),
                                ));
                            }
                            p
                        },
                        // ≥ dt/1000: at most 1000 noise draws per control step.
                        sample_time: within(
                            "command.noise.sample_time",
                            n.sample_time,
                            (dt * 1e-3, ranges::DURATION),
                        )?,
                        clip: within(
                            "command.noise.clip",
                            n.clip,
                            (f64::MIN_POSITIVE, ranges::VELOCITY.1),
                        )?,
                    }),
                };
                Command::Steps { steps, noise }
            }
            "position" => {
                if raw.command.steps.is_some() {
                    return Err(bad("command.steps", "only for kind = \"steps\""));
                }
                if raw.command.noise.is_some() {
                    return Err(bad("command.noise", "only for kind = \"steps\""));
                }
                let targets = raw
                    .command
                    .targets
                    .ok_or_else(|| bad("command.targets", "required for kind = \"position\""))?;
                let targets = timed_rows("command.targets", &targets, ranges::ANGLE)?;
                for (k, r) in targets.iter().enumerate() {
                    if r[2] <= er[0] || r[2] >= er[1] {
                        return Err(bad(
                            &format!("command.targets[{k}][2]"),
                            format!(
                                "elevation {} outside elevation_range [{}, {}]",
                                r[2], er[0], er[1]
                            ),
                        ));
                    }
                }
                Command::Position { targets }
            }
            other => {
                return Err(bad(
                    "command.kind",
                    format!("unknown kind `{other}` (expected \"steps\" or \"position\")"),
                ));
            }
        };
        let master = match raw.master {
            None => None,
            Some(m) => {
                if !obstacles.is_empty() {
                    return Err(bad(
                        "master",
                        "give either [master] or [[obstacle]], not both",
                    ));
                }
                let slave_at = fixed::<2>("master.slave_at", &m.slave_at)?;
                for (k, v) in slave_at.iter().enumerate() {
                    bounded(&format!("master.slave_at[{k}]"), *v, ranges::ANGLE)?;
                }
                let axes: [String; 2] = m.axes.clone().try_into().map_err(|_| {
                    bad(
                        "master.axes",
                        format!("has {} names, expected exactly 2", m.axes.len()),
                    )
                })?;
                let n_o = m.max_obstacles.unwrap_or(6);
                if n_o > super::DRIVE_CAPACITY {
                    return Err(bad(
                        "master.max_obstacles",
                        format!(
                            "n_o = {n_o}, the controller holds at most {} (the two limits included)",
                            super::DRIVE_CAPACITY
                        ),
                    ));
                }
                if n_o < 3 {
                    return Err(bad(
                        "master.max_obstacles",
                        format!("n_o must be ≥ 3 (two are the elevation limits), got {n_o}"),
                    ));
                }
                let slave_steps = match m.slave_steps {
                    Some(r) if !r.is_empty() => {
                        timed_rows("master.slave_steps", &r, ranges::VELOCITY.1)?
                    }
                    _ => vec![],
                };
                Some(MasterSpec {
                    cspace: base.join(&m.cspace),
                    axes,
                    slave_at,
                    max_obstacles: n_o,
                    slave_steps,
                })
            }
        };
        Ok(Scenario {
            dt,
            duration,
            start: [super::obstacle::wrap180(start_t), start_e],
            elevation_range: er,
            barrier,
            plant_lag,
            limits,
            obstacles,
            command,
            master,
        })
    }
}

fn validate_obstacle(i: usize, o: &RawObstacle, er: [f64; 2]) -> Result<Obstacle> {
    let f = |name: &str| format!("obstacle[{i}].{name}");
    let tr = fixed::<2>(&f("traverse"), &o.traverse)?;
    let el = fixed::<2>(&f("elevation"), &o.elevation)?;
    let t = [
        finite(&f("traverse[0]"), tr[0])?,
        finite(&f("traverse[1]"), tr[1])?,
    ];
    let e = [
        finite(&f("elevation[0]"), el[0])?,
        finite(&f("elevation[1]"), el[1])?,
    ];
    if t[0] >= t[1] {
        return Err(bad(
            &f("traverse"),
            format!(
                "[{}, {}] is empty or inverted (split a rectangle that crosses ±180° into two)",
                t[0], t[1]
            ),
        ));
    }
    if t[0] < -180.0 || t[1] > 180.0 {
        return Err(bad(
            &f("traverse"),
            format!("[{}, {}] must lie within [-180, 180]", t[0], t[1]),
        ));
    }
    if e[0] >= e[1] {
        return Err(bad(
            &f("elevation"),
            format!("[{}, {}] is empty or inverted", e[0], e[1]),
        ));
    }
    if e[0] < er[0] - TOUCH_EPS || e[1] > er[1] + TOUCH_EPS {
        return Err(bad(
            &f("elevation"),
            format!(
                "[{}, {}] lies outside elevation_range [{}, {}]",
                e[0], e[1], er[0], er[1]
            ),
        ));
    }
    let hang = if (e[0] - er[0]).abs() <= TOUCH_EPS {
        Hang::Lower
    } else if (e[1] - er[1]).abs() <= TOUCH_EPS {
        Hang::Upper
    } else {
        return Err(bad(
            &f("elevation"),
            format!("[{}, {}] must touch the lower limit {} or the upper limit {} (thesis §4.1: every obstacle is lower- or upper-hang)", e[0], e[1], er[0], er[1]),
        ));
    };
    // Checked raw: `NaN.max(x)` is `x`, so a clamp first would accept `nan`.
    let active_from = match o.active_from {
        Some(v) => bounded(&f("active_from"), v, ranges::DURATION)?,
        None => f64::NEG_INFINITY,
    };
    Ok(Obstacle::new(
        Rect { t, e },
        hang,
        if o.active_from.is_some() {
            active_from
        } else {
            f64::NEG_INFINITY
        },
    ))
}
