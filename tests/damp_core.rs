//! The `no_std` End Damping core (`controller/`, issue 24) on hostile input: no input makes
//! `Controller::new`, `set_obstacles` or `step` panic; NaN and infinite inputs are refused with
//! a status and leave the state as it was; outputs of accepted steps are finite. Also the
//! state's size against `state_bytes`, and the grouping's refusals.
//!
//! Count: `CONFMAP_DAMP_CASES` (default 10 000) random configurations, each stepped 200 times
//! with commands and positions drawn from finite, huge, NaN and infinite values.

use confmap::damp::controller::{Controller, Status, MAX_NC};
use confmap::damp::end_damping::state_bytes;
use confmap::damp::{AxisLimits, Config, EndDamping, Hang, Obstacle, Plant, Rect};
use confmap_controller::grouping::{self, GridAxis, GroupingError, Params, Scratch};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cases() -> u64 {
    std::env::var("CONFMAP_DAMP_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

/// Finite, extreme or non-finite, with some weight on each.
fn wild(rng: &mut ChaCha8Rng, typical: f64) -> f64 {
    match rng.random_range(0..20) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => 0.0,
        4 => -typical,
        5 => f64::MAX,
        6 => f64::MIN_POSITIVE,
        7 => 1e300 * rng.random_range(-1.0..1.0),
        8 => 1e-300,
        _ => typical * rng.random_range(0.01..2.0),
    }
}

fn config(rng: &mut ChaCha8Rng, hostile: bool) -> Config {
    let (ideal, guard) = (rng.random_bool(0.5), rng.random_bool(0.8));
    let mut v = |t: f64| {
        if hostile {
            wild(rng, t)
        } else {
            t * rng.random_range(0.5..2.0)
        }
    };
    let lim = |v: &mut dyn FnMut(f64) -> f64| AxisLimits {
        velocity: v(50.0),
        acceleration: v(100.0),
        jerk: v(2000.0),
    };
    let limits = [lim(&mut v), lim(&mut v)];
    let barrier = [v(1.0), v(1.0)];
    let lo = -v(10.0);
    let hi = v(60.0);
    let lag = if ideal { 0.0 } else { v(0.01) };
    let dt = v(0.001);
    Config {
        limits,
        barrier,
        elevation_range: [lo, hi],
        plant: Plant::new(lag, dt),
        guard,
    }
}

fn obstacle(rng: &mut ChaCha8Rng, hostile: bool) -> Obstacle {
    let (always, lower) = (rng.random_bool(0.8), rng.random_bool(0.5));
    let mut v = |t: f64| {
        if hostile {
            wild(rng, t)
        } else {
            t * rng.random_range(-1.0..1.0)
        }
    };
    let t0 = v(170.0);
    let w = v(20.0).abs();
    let e0 = v(30.0);
    let h = v(20.0).abs();
    let from = if always { f64::NEG_INFINITY } else { v(1.0) };
    Obstacle::new(
        Rect {
            t: [t0, t0 + w],
            e: [e0, e0 + h],
        },
        if lower { Hang::Lower } else { Hang::Upper },
        from,
    )
}

#[test]
fn no_input_panics_and_non_finite_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x24);
    let (mut built, mut steps_ok, mut refused) = (0u64, 0u64, 0u64);
    for _ in 0..cases() {
        let hostile = rng.random_bool(0.5);
        let hostile_cfg = hostile && rng.random_bool(0.5);
        let cfg = config(&mut rng, hostile_cfg);
        let n = rng.random_range(0..8);
        let obs: Vec<Obstacle> = (0..n).map(|_| obstacle(&mut rng, hostile)).collect();
        let Ok(mut c) = Controller::<8>::new(cfg, &obs) else {
            continue;
        };
        built += 1;
        assert!(c.n_c() >= 1 && c.n_c() <= MAX_NC);
        for k in 0..200 {
            if k == 100 {
                let more: Vec<Obstacle> = (0..rng.random_range(0..9))
                    .map(|_| obstacle(&mut rng, hostile))
                    .collect();
                let before = c.obstacles().to_vec();
                if c.set_obstacles(&more).is_err() {
                    assert_eq!(
                        c.obstacles(),
                        &before[..],
                        "a refused regroup changed the state"
                    );
                }
            }
            let cmd = [wild(&mut rng, 40.0), wild(&mut rng, 40.0)];
            let pos = [wild(&mut rng, 170.0), wild(&mut rng, 30.0)];
            let finite = cmd.iter().chain(&pos).all(|v| v.is_finite());
            let t_before = c.time();
            let state_before = c.end_damping().state();
            match c.step(cmd, pos) {
                Ok((w, _)) => {
                    assert!(finite);
                    steps_ok += 1;
                    // a config within the ranges with finite inputs gives finite speeds
                    assert!(
                        w.iter().all(|v| v.is_finite()),
                        "{w:?} from {cmd:?} {pos:?}: {cfg:?}"
                    );
                }
                Err(s) => {
                    assert!(!finite, "finite input refused: {s:?}");
                    assert_eq!(s, Status::NonFinite);
                    assert_eq!(c.time(), t_before);
                    assert_eq!(c.end_damping().state(), state_before);
                    refused += 1;
                }
            }
        }
    }
    assert!(
        built > cases() / 4 && steps_ok > 0 && refused > 0,
        "{built} {steps_ok} {refused}"
    );
    eprintln!("{built} controllers, {steps_ok} steps taken, {refused} refused, no panic");
}

#[test]
fn bad_config_and_obstacles_get_their_status() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let good = config(&mut rng, false);
    let o = obstacle(&mut rng, false);
    assert!(Controller::<4>::new(good, &[o]).is_ok());
    let mut c = good;
    c.plant = Plant::new(0.0, f64::NAN);
    assert_eq!(Controller::<4>::new(c, &[o]).err(), Some(Status::BadConfig));
    let mut c = good;
    c.elevation_range = [10.0, 10.0];
    assert_eq!(Controller::<4>::new(c, &[o]).err(), Some(Status::BadConfig));
    let mut c = good;
    c.limits[0].jerk = 0.0;
    assert_eq!(Controller::<4>::new(c, &[o]).err(), Some(Status::BadConfig));
    let mut bad = o;
    bad.rect.t = [5.0, 4.0];
    assert_eq!(
        Controller::<4>::new(good, &[bad]).err(),
        Some(Status::BadObstacle)
    );
    bad.rect.t = [5.0, f64::INFINITY];
    assert_eq!(
        Controller::<4>::new(good, &[bad]).err(),
        Some(Status::BadObstacle)
    );
    assert_eq!(
        Controller::<4>::new(good, &[o, o, o]).err(),
        Some(Status::TooManyObstacles)
    );
    let mut narrow = o;
    narrow.rect.t = [1.0, 1.0 + 1e-13];
    assert_eq!(
        Controller::<4>::new(good, &[narrow]).err(),
        Some(Status::NcTooLarge)
    );
    // the elevation-limit obstacles of a caller are skipped, not counted
    let limits = Obstacle::limits(good.elevation_range);
    let c = Controller::<3>::new(good, &[o, limits[0], limits[1]]).unwrap();
    assert_eq!(c.obstacles().len(), 3);
}

#[test]
fn state_size_is_the_documented_formula() {
    assert_eq!(std::mem::size_of::<EndDamping<2>>(), state_bytes(0));
    assert_eq!(std::mem::size_of::<EndDamping<6>>(), state_bytes(4));
    assert_eq!(std::mem::size_of::<EndDamping<32>>(), state_bytes(30));
    assert_eq!(
        state_bytes(5) - state_bytes(4),
        2 * std::mem::size_of::<Obstacle>()
    );
    eprintln!(
        "EndDamping: {} + {}·(n + 2) bytes; Controller<32>: {} bytes",
        std::mem::size_of::<EndDamping<0>>(),
        2 * std::mem::size_of::<Obstacle>(),
        std::mem::size_of::<Controller<32>>()
    );
}

#[test]
fn grouping_refuses_small_scratch_and_bad_params() {
    let t = GridAxis {
        min: 0.0,
        step: 10.0,
        count: 36,
    };
    let e = GridAxis {
        min: 0.0,
        step: 10.0,
        count: 5,
    };
    let cells = 36 * 5;
    let (mut left, mut queue, mut cols, mut starts) = (
        vec![false; cells],
        vec![0u32; cells],
        vec![false; 36],
        vec![0usize; 5],
    );
    let mut out = [grouping::Grouped {
        rect: Rect {
            t: [0.0; 2],
            e: [0.0; 2],
        },
        hang: Hang::Lower,
    }; 8];
    let params = Params {
        n_o: 6,
        s_d: 1,
        g_s: 1,
        limits: [-5.0, 45.0],
    };
    let occ = |i: usize| i.is_multiple_of(7);
    let mut run = |p: &Params, left: &mut [bool], out: &mut [grouping::Grouped]| {
        grouping::obstacle_grouping(
            occ,
            [t, e],
            p,
            Scratch {
                left,
                queue: &mut queue,
                cols: &mut cols,
                starts: &mut starts,
            },
            out,
        )
    };
    let n = run(&params, &mut left, &mut out).unwrap();
    assert!((1..=8).contains(&n));
    assert_eq!(
        run(&params, &mut left[..cells - 1], &mut out),
        Err(GroupingError::ScratchTooSmall)
    );
    assert_eq!(
        run(&params, &mut left, &mut out[..0]),
        Err(GroupingError::OutTooSmall)
    );
    let mut p = params;
    p.n_o = 2;
    assert_eq!(run(&p, &mut left, &mut out), Err(GroupingError::BadParams));
    let mut p = params;
    p.limits[0] = f64::NAN;
    assert_eq!(run(&p, &mut left, &mut out), Err(GroupingError::BadParams));
}
