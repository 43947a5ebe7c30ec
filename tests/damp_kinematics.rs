//! Kinematic core (thesis Alg. 4.4, Eq. 4.6, Eq. 4.10–4.20) against the discrete shaper, over
//! seeded random states and limits. Count: `CONFMAP_DAMP_CASES` (default 10 000).

use confmap::damp::{
    avoiding_speed, speed_shaper, speed_shaper_settled, stop_dis, AxisLimits, AxisState,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cases() -> usize {
    std::env::var("CONFMAP_DAMP_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

fn random_limits(rng: &mut ChaCha8Rng) -> AxisLimits {
    AxisLimits {
        velocity: rng.random_range(1.0..120.0),
        acceleration: rng.random_range(10.0..300.0),
        jerk: rng.random_range(100.0..5000.0),
    }
}

/// A random reachable state: speed within the limit, acceleration within the limit, with a
/// third of the cases near the acceleration limit and half with a₀ against the motion.
fn random_state(rng: &mut ChaCha8Rng, l: &AxisLimits) -> (f64, f64) {
    let w0 = rng.random_range(-l.velocity..l.velocity);
    let mag = if rng.random_bool(1.0 / 3.0) {
        l.acceleration * rng.random_range(0.97..1.0)
    } else {
        rng.random_range(0.0..l.acceleration)
    };
    let against = rng.random_bool(0.5);
    let a0 = if against {
        -w0.signum() * mag
    } else {
        w0.signum() * mag
    };
    (w0, a0)
}

/// Run the shaper with a zero command until at rest; distance covered by the ideal plant
/// (`p += ω'·t_s`, as `drive` integrates). Algorithm 4.4 as written does not settle exactly:
/// it ends in a sliding-mode limit cycle with |ω'| ≲ j·t_s² and |a'| ≤ j·t_s, so "at rest" is
/// the first step inside that band (docs/damping.md).
fn discrete_stop(w0: f64, a0: f64, l: &AxisLimits, ts: f64) -> (f64, usize) {
    let mut s = AxisState { w: w0, a: a0 };
    let mut p = 0.0;
    let mut n = 0;
    let d = l.jerk * ts * ts;
    while n < 10_000_000 {
        s = speed_shaper(0.0, s, l, ts);
        p += s.w * ts;
        n += 1;
        if s.w.abs() <= d && s.a.abs() <= 2.0 * l.jerk * ts {
            break;
        }
    }
    assert!(
        n < 10_000_000,
        "shaper did not come to rest from ({w0}, {a0}) {l:?}"
    );
    (p, n)
}

/// Tolerance of StopDis against the discrete shaper [deg], see docs/damping.md:
/// `2·(|ω₀| + a_max²/j)·t_s`, i.e. about two control periods of travel.
fn stop_tol(w0: f64, l: &AxisLimits, ts: f64) -> f64 {
    2.0 * (w0.abs() + l.acceleration * l.acceleration / l.jerk) * ts + 1e-9
}

#[test]
fn stopdis_equals_discrete_stop() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5709);
    let mut worst: f64 = 0.0;
    for case in 0..cases() {
        let l = random_limits(&mut rng);
        let ts = [1e-3, 5e-4, 2e-3][case % 3];
        let (w0, a0) = random_state(&mut rng, &l);
        let closed = stop_dis(w0, a0, &l);
        let (disc, _) = discrete_stop(w0, a0, &l, ts);
        let tol = stop_tol(w0, &l, ts);
        worst = worst.max((closed - disc).abs() / tol);
        assert!(
            (closed - disc).abs() <= tol,
            "case {case}: w0={w0} a0={a0} ts={ts} {l:?}: closed {closed} discrete {disc} tol {tol}"
        );
    }
    eprintln!("worst |StopDis − discrete| / tol = {worst:.3}");
}

#[test]
fn avoiding_speed_inverse_round_trips() {
    let mut rng = ChaCha8Rng::seed_from_u64(46);
    for _ in 0..cases() {
        let l = random_limits(&mut rng);
        let delta = rng.random_range(1e-4..20.0);
        let w = avoiding_speed(delta, &l);
        let back = stop_dis(w, 0.0, &l);
        assert!(
            (back - delta).abs() <= 1e-9 * (1.0 + delta),
            "{delta} -> {w} -> {back} {l:?}"
        );
    }
}

/// The shaper never exceeds the limits: |a| ≤ a_max exactly, |Δa/t_s| ≤ j_max (relative 1e-9),
/// |ω| ≤ ω_max + j_max·t_s² under random, switching commands.
#[test]
fn shaper_holds_limits() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x11);
    let mut worst_w: f64 = 0.0;
    for _ in 0..(cases() / 10).max(100) {
        let l = random_limits(&mut rng);
        let ts = 1e-3;
        let mut s = AxisState::default();
        let mut cmd = 0.0;
        for k in 0..5_000 {
            if k % rng.random_range(1..800) == 0 {
                cmd = rng.random_range(-1.5 * l.velocity..1.5 * l.velocity);
            }
            let n = speed_shaper(cmd, s, &l, ts);
            assert!(n.a.abs() <= l.acceleration, "{n:?} {l:?}");
            assert!(
                ((n.a - s.a) / ts).abs() <= l.jerk * (1.0 + 1e-9),
                "{s:?} -> {n:?} {l:?}"
            );
            assert!(n.w.abs() <= l.velocity + l.jerk * ts * ts, "{n:?} {l:?}");
            assert!(n.w.is_finite() && n.a.is_finite());
            worst_w = worst_w.max((n.w.abs() - l.velocity) / (l.jerk * ts * ts));
            s = n;
        }
    }
    eprintln!("worst speed overshoot / (j·ts²) = {worst_w:.3}");
}

/// Algorithm 4.4 as written ends in a limit cycle at rest and creeps; with the terminal settle
/// (`speed_shaper_settled`, used by End Damping) the axis comes exactly to rest and stays.
#[test]
fn rest_creep_as_written_and_settled() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xC4EE);
    let (mut worst_written, mut worst_settled): (f64, f64) = (0.0, 0.0);
    for case in 0..(cases() / 20).max(50) {
        let l = random_limits(&mut rng);
        let ts = [1e-3, 2e-3][case % 2];
        let (w0, a0) = random_state(&mut rng, &l);
        for settle in [false, true] {
            let step = |s| {
                if settle {
                    speed_shaper_settled(0.0, s, &l, ts)
                } else {
                    speed_shaper(0.0, s, &l, ts)
                }
            };
            let (_, n) = discrete_stop(w0, a0, &l, ts);
            let mut s = AxisState { w: w0, a: a0 };
            for _ in 0..n {
                s = step(s);
            }
            let (mut p, mut lo, mut hi) = (0.0f64, 0.0f64, 0.0f64);
            for _ in 0..(10.0 / ts) as usize {
                let n = step(s);
                assert!(
                    ((n.a - s.a) / ts).abs() <= l.jerk * (1.0 + 1e-9)
                        && n.a.abs() <= l.acceleration
                );
                s = n;
                p += s.w * ts;
                lo = lo.min(p);
                hi = hi.max(p);
            }
            if settle {
                worst_settled = worst_settled.max(hi - lo);
                assert!(
                    hi - lo <= 2.0 * l.jerk * ts * ts * ts + 1e-12,
                    "case {case}: settled creep {}",
                    hi - lo
                );
                assert_eq!(s, AxisState { w: 0.0, a: 0.0 }, "case {case}");
            } else {
                worst_written = worst_written.max(hi - lo);
            }
        }
    }
    eprintln!("creep at rest over 10 s: as written {worst_written:.2e} deg, settled {worst_settled:.2e} deg");
}

/// The settled shaper stops within the same StopDis tolerance.
#[test]
fn stopdis_equals_settled_discrete_stop() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5710);
    for case in 0..cases() {
        let l = random_limits(&mut rng);
        let ts = [1e-3, 5e-4, 2e-3][case % 3];
        let (w0, a0) = random_state(&mut rng, &l);
        let mut s = AxisState { w: w0, a: a0 };
        let mut p = 0.0;
        let mut n = 0;
        while s != (AxisState { w: 0.0, a: 0.0 }) {
            s = speed_shaper_settled(0.0, s, &l, ts);
            p += s.w * ts;
            n += 1;
            assert!(n < 10_000_000, "case {case} never settles");
        }
        let closed = stop_dis(w0, a0, &l);
        assert!(
            (closed - p).abs() <= stop_tol(w0, &l, ts),
            "case {case}: {closed} vs {p}"
        );
    }
}
