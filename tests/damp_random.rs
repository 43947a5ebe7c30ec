//! Seeded randomized End Damping scenarios (count: `CONFMAP_DAMP_CASES`, default 10 000; the
//! soak run is `CONFMAP_DAMP_CASES=1000000 cargo test --release --test damp_random`): random
//! rectangles of any width hanging from the elevation limits, random and noisy commands,
//! random starts outside obstacles → never inside an obstacle or beyond a limit, limits held.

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
    let n = cases();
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
    eprintln!("{n} random scenarios, guard replaced {guarded} steps");
}
