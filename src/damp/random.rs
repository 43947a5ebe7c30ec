//! Seeded random scenarios for the randomized tests and the soak run (`CONFMAP_DAMP_CASES`):
//! rectangles of any width hanging from the elevation limits, random and noisy step commands
//! or position targets, a random start outside every obstacle.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::collision_det::collision_det;
use super::noise::NoiseSpec;
use super::obstacle::{Hang, Obstacle, Rect};
use super::scenario::{Command, Scenario};
use super::AxisLimits;

/// The random scenario number `case` of stream `seed`.
pub fn scenario(seed: u64, case: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ case.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let er = [rng.random_range(-30.0..0.0), rng.random_range(30.0..80.0)];
    let lim = |rng: &mut ChaCha8Rng| AxisLimits {
        velocity: rng.random_range(5.0..90.0),
        acceleration: rng.random_range(20.0..300.0),
        jerk: rng.random_range(200.0..5000.0),
    };
    let limits = [lim(&mut rng), lim(&mut rng)];
    let dt = [0.001, 0.002][rng.random_range(0..2)];
    let n = rng.random_range(1..=6);
    let mut obstacles = Vec::with_capacity(n);
    let centre: f64 = rng.random_range(-180.0..180.0);
    for _ in 0..n {
        // widths from a tenth of a degree up to a third of the circle, log-uniform
        let w = 10f64.powf(rng.random_range(-1.0..2.1));
        let lo = (centre + rng.random_range(-60.0..60.0)).clamp(-180.0, 180.0 - w.min(359.0));
        let hi = (lo + w).min(180.0);
        let h = rng.random_range(0.05..0.9) * (er[1] - er[0]);
        let (e, hang) = if rng.random_bool(0.5) {
            ([er[0], er[0] + h], Hang::Lower)
        } else {
            ([er[1] - h, er[1]], Hang::Upper)
        };
        obstacles.push(Obstacle::new(
            Rect { t: [lo, hi], e },
            hang,
            f64::NEG_INFINITY,
        ));
    }
    let barrier = [rng.random_range(0.2..2.0), rng.random_range(0.2..2.0)];
    // start outside every obstacle
    let start = loop {
        let p = [
            super::obstacle::wrap180(centre + rng.random_range(-90.0..90.0)),
            rng.random_range(er[0] + 0.5..er[1] - 0.5),
        ];
        if !obstacles.iter().any(|o| collision_det(p, &o.rect)) {
            break p;
        }
    };
    // the emergency case (§4.1.1.4): sometimes a hatch opens around the standing turret; the
    // commands start once it is open (a hatch opening in front of a moving turret can be
    // impossible to avoid, which no controller can help)
    let mut t_cmd = 0.0;
    if rng.random_bool(0.1) {
        let w = rng.random_range(0.5..30.0);
        let lo = (start[0] - rng.random_range(0.0..w)).max(-180.0);
        let hi = (lo + w).min(180.0).max(start[0] + 1e-3).min(180.0);
        let (e, hang) = if rng.random_bool(0.5) {
            (
                [
                    er[0],
                    (start[1] + rng.random_range(0.1..10.0)).min(er[1] - 1.0),
                ],
                Hang::Lower,
            )
        } else {
            (
                [
                    (start[1] - rng.random_range(0.1..10.0)).max(er[0] + 1.0),
                    er[1],
                ],
                Hang::Upper,
            )
        };
        t_cmd = rng.random_range(0.0..0.5);
        // the way out (rise over a lower-hang hatch, depress under an upper-hang one) must be free
        let exit = if hang == Hang::Lower {
            [e[1], e[1] + 3.0 * barrier[1] + 1.0]
        } else {
            [e[0] - 3.0 * barrier[1] - 1.0, e[0]]
        };
        let exit_free = exit[0] > er[0]
            && exit[1] < er[1]
            && !obstacles.iter().any(|o| {
                o.rect.t[0] <= hi
                    && o.rect.t[1] >= lo
                    && o.rect.e[0] <= exit[1]
                    && o.rect.e[1] >= exit[0]
            });
        if lo < hi && e[0] < e[1] && lo <= start[0] && start[0] <= hi && exit_free {
            obstacles.push(Obstacle::new(Rect { t: [lo, hi], e }, hang, t_cmd));
        }
    }
    let duration = rng.random_range(1.0..3.0) + t_cmd;
    let command = if rng.random_bool(0.8) {
        let k = rng.random_range(1..6);
        let mut t = t_cmd;
        let mut steps = vec![[0.0, 0.0, 0.0]];
        for _ in 0..k {
            steps.push([
                t,
                rng.random_range(-1.2..1.2) * limits[0].velocity,
                rng.random_range(-1.2..1.2) * limits[1].velocity,
            ]);
            t += rng.random_range(0.05..1.0);
        }
        // no noise while a hatch opens around the standing turret (see above)
        let noise = (t_cmd == 0.0 && rng.random_bool(0.5)).then(|| NoiseSpec {
            seed: rng.random(),
            power: rng.random_range(0.0..0.5),
            sample_time: [0.001, 0.01, 0.05][rng.random_range(0..3)],
            clip: rng.random_range(0.5..20.0),
        });
        Command::Steps { steps, noise }
    } else {
        let targets = (0..rng.random_range(1..3))
            .map(|k| {
                [
                    t_cmd + k as f64 * duration / 2.0,
                    rng.random_range(-180.0..180.0),
                    rng.random_range(er[0] + 0.5..er[1] - 0.5),
                ]
            })
            .collect();
        Command::Position { targets }
    };
    Scenario {
        dt,
        duration,
        start,
        elevation_range: er,
        barrier,
        plant_lag: if rng.random_bool(0.2) {
            rng.random_range(0.001..0.05)
        } else {
            0.0
        },
        limits,
        obstacles,
        command,
        master: None,
    }
}
