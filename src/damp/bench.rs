//! End Damping benchmarks for `confmap bench` (issue 5 targets): one Algorithm 4.1 step with
//! n_o = 6 (four obstacles and the two elevation limits) and n_c = 4, target ≤ 1 µs; the
//! ~1000 s noisy scenario of §4.2.3 at 1 kHz, target ≤ 1 s. Each is timed with the braking
//! guard (as `drive` runs) and without it (Algorithm 4.1 as written), the ratio between them
//! measured in the same run.

use std::hint::black_box;
use std::time::Instant;

use serde_json::{json, Value};

use super::controller::Controller;
use super::end_damping::Config;
use super::obstacle::{Hang, Obstacle, Rect};
use super::plant::{Plant, PlantState};
use super::scenario::Scenario;
use super::sim::{self, RunOptions};
use super::AxisLimits;

/// The bundled §4.2.3 scenario (embedded, so the benchmark does not depend on the folder).
pub const NOISY_1000S: &str = include_str!("../../scenarios/noisy_1000s.toml");

/// Seconds per End Damping step ([`Controller::step`], as the C library runs it) over `steps`
/// closed-loop steps (ideal plant) through four obstacles 5° wide (n_c = 4 with the thesis
/// limits), driven by a sweeping command: `(mean, n_c, slowest single step)`. The mean is timed
/// over the whole loop; the slowest step is from a second run timing each step alone (which
/// adds the clock's own cost, some 20 ns, to every step).
fn step_seconds(guard: bool, steps: usize) -> (f64, usize, f64) {
    let lim = AxisLimits {
        velocity: 57.3,
        acceleration: 114.6,
        jerk: 2000.0,
    };
    let dt = 1e-3;
    let cfg = Config {
        limits: [lim; 2],
        barrier: [1.0, 1.0],
        elevation_range: [-20.0, 60.0],
        plant: Plant::new(0.0, dt),
        guard,
    };
    let obstacles: Vec<Obstacle> = [
        (-120.0, -20.0, 10.0, Hang::Lower),
        (-30.0, -20.0, 0.0, Hang::Lower),
        (60.0, 40.0, 60.0, Hang::Upper),
        (150.0, 35.0, 60.0, Hang::Upper),
    ]
    .iter()
    .map(|&(t, e0, e1, h)| {
        Obstacle::new(
            Rect {
                t: [t, t + 5.0],
                e: [e0, e1],
            },
            h,
            f64::NEG_INFINITY,
        )
    })
    .collect();
    let plant = Plant::new(0.0, dt);
    // traverse at full speed, elevation sweeping ±30 °/s every 2 s
    let cmd = |k: usize| {
        [
            57.3,
            if (k / 2000).is_multiple_of(2) {
                30.0
            } else {
                -30.0
            },
        ]
    };
    let run = |time_each: bool| {
        let mut ed: Controller<6> = Controller::new(cfg, &obstacles).expect("4 obstacles fit");
        let mut p = PlantState {
            pos: [-170.0, 20.0],
            vel: [0.0; 2],
        };
        let mut slowest = 0.0f64;
        let t0 = Instant::now();
        for k in 0..steps {
            let t1 = time_each.then(Instant::now);
            let (w, _) = ed.step(black_box(cmd(k)), p.pos).expect("finite inputs");
            if let Some(t1) = t1 {
                slowest = slowest.max(t1.elapsed().as_secs_f64());
            }
            p = plant.step(p, w);
        }
        black_box(p);
        (
            t0.elapsed().as_secs_f64() / steps as f64,
            ed.n_c() as usize,
            slowest,
        )
    };
    let (mean, n_c, _) = run(false);
    let (_, _, slowest) = run(true);
    (mean, n_c, slowest)
}

/// Run the End Damping benchmarks; the JSON object the lead puts under `damp` in `confmap bench`.
pub fn run() -> Value {
    let steps = 1_000_000;
    let (guard_s, n_c, guard_max) = step_seconds(true, steps);
    let (plain_s, _, _) = step_seconds(false, steps);
    let sc =
        Scenario::parse(NOISY_1000S, std::path::Path::new(".")).expect("bundled scenario parses");
    let time_run = |guard: bool| {
        let t0 = Instant::now();
        let s = sim::run(&sc, RunOptions { guard }, |_| {}).expect("bundled scenario runs");
        (t0.elapsed().as_secs_f64(), s)
    };
    let (noisy_guard, s_guard) = time_run(true);
    let (noisy_plain, s_plain) = time_run(false);
    json!({
        "step": {
            "n_o": 6,
            "n_c": n_c,
            "steps": steps,
            "ns_per_step": guard_s * 1e9,
            "ns_per_step_thesis_only": plain_s * 1e9,
            "slowest_step_ns": guard_max * 1e9,
            "state_bytes": std::mem::size_of::<Controller<6>>(),
            "guard_over_thesis_only": guard_s / plain_s,
            "target_ns": 1000.0,
            "meets_target": guard_s <= 1e-6,
        },
        "noisy_1000s": {
            "simulated_s": sc.duration,
            "steps": s_guard.steps,
            "seconds": noisy_guard,
            "seconds_thesis_only": noisy_plain,
            "guard_over_thesis_only": noisy_guard / noisy_plain,
            "collided": s_guard.collided,
            "collided_thesis_only": s_plain.collided,
            "guarded_steps": s_guard.guarded_steps,
            "target_s": 1.0,
            "meets_target": noisy_guard <= 1.0,
        }
    })
}

#[cfg(test)]
mod tests {
    /// The benchmark's workload runs and n_c is the 4 of Eq. 4.7 (timings are not asserted).
    #[test]
    fn step_workload_has_n_c_4() {
        let (s, n_c, _) = super::step_seconds(true, 5_000);
        assert_eq!(n_c, 4);
        assert!(s > 0.0);
    }
}
