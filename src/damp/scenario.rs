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
    start: [f64; 2],
    elevation_range: [f64; 2],
    barrier: [f64; 2],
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
    velocity: [f64; 2],
    acceleration: [f64; 2],
    jerk: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    traverse: [f64; 2],
    elevation: [f64; 2],
    active_from: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCommand {
    kind: String,
    steps: Option<Vec<[f64; 3]>>,
    targets: Option<Vec<[f64; 3]>>,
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
    axes: [String; 2],
    slave_at: [f64; 2],
    max_obstacles: Option<usize>,
    slave_steps: Option<Vec<[f64; 3]>>,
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
        Err(bad(field, format!("must be a finite number, got {v}")))
    }
}

fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(bad(field, format!("must be a positive number, got {v}")))
    }
}

fn timed_rows(field: &str, rows: &[[f64; 3]]) -> Result<()> {
    if rows.is_empty() {
        return Err(bad(field, "needs at least one row [t, a, b]"));
    }
    for (k, r) in rows.iter().enumerate() {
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
    Ok(())
}

impl Scenario {
    /// Read and validate a scenario file; errors are prefixed with the path.
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Scenario::parse(&text, &base).map_err(|e| e.context(path.display()))
    }

    /// Parse and validate scenario text; relative paths resolve against `base`.
    pub fn parse(text: &str, base: &Path) -> Result<Scenario> {
        let raw: RawScenario =
            toml::from_str(text).map_err(|e| Error::input(e.to_string().trim_end().to_string()))?;
        let dt = positive("dt", raw.dt)?;
        let duration = positive("duration", raw.duration)?;
        if duration / dt > 1e9 {
            return Err(bad(
                "duration",
                format!("{duration} s at dt = {dt} s is more than 1e9 steps"),
            ));
        }
        let limits = {
            let l = &raw.limits;
            let mut out = [AxisLimits {
                velocity: 0.0,
                acceleration: 0.0,
                jerk: 0.0,
            }; 2];
            for (k, o) in out.iter_mut().enumerate() {
                o.velocity = positive(&format!("limits.velocity[{k}]"), l.velocity[k])?;
                o.acceleration = positive(&format!("limits.acceleration[{k}]"), l.acceleration[k])?;
                o.jerk = positive(&format!("limits.jerk[{k}]"), l.jerk[k])?;
            }
            out
        };
        let er = [
            finite("elevation_range[0]", raw.elevation_range[0])?,
            finite("elevation_range[1]", raw.elevation_range[1])?,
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
        let mut barrier = [0.0; 2];
        for (k, b) in barrier.iter_mut().enumerate() {
            *b = finite(&format!("barrier[{k}]"), raw.barrier[k])?;
            if *b < 0.0 {
                return Err(bad(
                    &format!("barrier[{k}]"),
                    format!("must be ≥ 0, got {b}"),
                ));
            }
        }
        let plant_lag = finite("plant_lag", raw.plant_lag.unwrap_or(0.0))?;
        if plant_lag < 0.0 {
            return Err(bad("plant_lag", format!("must be ≥ 0, got {plant_lag}")));
        }
        let start_t = finite("start[0]", raw.start[0])?;
        let start_e = finite("start[1]", raw.start[1])?;
        if start_e <= er[0] || start_e >= er[1] {
            return Err(bad(
                "start[1]",
                format!(
                    "elevation {start_e} must lie strictly inside elevation_range [{}, {}]",
                    er[0], er[1]
                ),
            ));
        }
        let mut obstacles = Vec::with_capacity(raw.obstacle.len());
        for (i, o) in raw.obstacle.iter().enumerate() {
            obstacles.push(validate_obstacle(i, o, er)?);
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
                timed_rows("command.steps", &steps)?;
                let noise = match raw.command.noise {
                    None => None,
                    Some(n) => Some(NoiseSpec {
                        seed: n.seed,
                        power: {
                            let p = finite("command.noise.power", n.power)?;
                            if p < 0.0 {
                                return Err(bad(
                                    "command.noise.power",
                                    format!("must be ≥ 0, got {p}"),
                                ));
                            }
                            p
                        },
                        sample_time: positive("command.noise.sample_time", n.sample_time)?,
                        clip: positive("command.noise.clip", n.clip)?,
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
                timed_rows("command.targets", &targets)?;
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
                for k in 0..2 {
                    finite(&format!("master.slave_at[{k}]"), m.slave_at[k])?;
                }
                let n_o = m.max_obstacles.unwrap_or(6);
                if n_o < 3 {
                    return Err(bad(
                        "master.max_obstacles",
                        format!("n_o must be ≥ 3 (two are the elevation limits), got {n_o}"),
                    ));
                }
                let slave_steps = m.slave_steps.unwrap_or_default();
                if !slave_steps.is_empty() {
                    timed_rows("master.slave_steps", &slave_steps)?;
                }
                Some(MasterSpec {
                    cspace: base.join(&m.cspace),
                    axes: m.axes,
                    slave_at: m.slave_at,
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
    let t = [
        finite(&f("traverse[0]"), o.traverse[0])?,
        finite(&f("traverse[1]"), o.traverse[1])?,
    ];
    let e = [
        finite(&f("elevation[0]"), o.elevation[0])?,
        finite(&f("elevation[1]"), o.elevation[1])?,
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
    let active_from = finite(
        &f("active_from"),
        o.active_from.unwrap_or(f64::NEG_INFINITY).max(-1e300),
    )?;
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
