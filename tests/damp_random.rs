//! Seeded randomized End Damping scenarios: random rectangles of any width (0.1° to 125°)
//! hanging from the elevation limits, random limits, barriers and control periods, random and
//! noisy step commands or position targets, hatches opening around the standing turret, random
//! starts outside the obstacles → never inside an obstacle or beyond a limit; speed,
//! acceleration and jerk limits held.
//!
//! Count: `CONFMAP_DAMP_CASES` (default 10 000, about 10 s in the test profile). The soak is the
//! ignored test `soak_one_million` (≥ 10⁶ cases, about 15 min on one core):
//! `cargo test --release --no-default-features --test damp_random -- --ignored`.

use confmap::damp::random;
use confmap::damp::sim::{run, RunOptions};

fn cases() -> u64 {
    std::env::var("CONFMAP_DAMP_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

#[test]
fn random_scenarios_never_collide_and_hold_limits() {
    check(cases());
}

/// ≥ 10⁶ scenarios.
#[test]
#[ignore]
fn soak_one_million() {
    check(cases().max(1_000_000));
}

fn check(n: u64) {
    let mut guarded = 0usize;
    for case in 0..n {
        let sc = random::scenario(0xDA3F, case);
        let s = run(&sc, RunOptions::default(), |_| {}).expect("run");
        assert!(
            !s.collided,
            "case {case} collided at {:?}: {sc:#?}",
            s.first_collision
        );
        for a in 0..2 {
            let l = &sc.limits[a];
            assert!(
                s.max_abs_velocity[a] <= l.velocity + l.jerk * sc.dt * sc.dt,
                "case {case} axis {a} speed {}",
                s.max_abs_velocity[a]
            );
            assert!(
                s.max_abs_acceleration[a] <= l.acceleration * (1.0 + 1e-9),
                "case {case} axis {a} acc {}",
                s.max_abs_acceleration[a]
            );
            assert!(
                s.max_abs_jerk[a] <= l.jerk * (1.0 + 1e-6),
                "case {case} axis {a} jerk {}",
                s.max_abs_jerk[a]
            );
        }
        guarded += s.guarded_steps;
    }
    eprintln!("{n} random scenarios collision-free, guard replaced {guarded} steps");
}

/// Algorithm 4.1 as written (no guard) does collide on this stream: the fix is needed.
#[test]
fn thesis_as_written_collides_somewhere_on_the_stream() {
    let hits = (0..300u64)
        .filter(|&c| {
            run(
                &random::scenario(0xDA3F, c),
                RunOptions { guard: false },
                |_| {},
            )
            .unwrap()
            .collided
        })
        .count();
    assert!(hits > 0);
    eprintln!("as written: {hits}/300 random scenarios collide");
}
