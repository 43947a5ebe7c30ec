//! Band-limited white noise as in the thesis' §4.2.3 (Simulink's block): a Gaussian sample
//! of variance `power / sample_time` held for `sample_time`, clipped to ±`clip`, from a seeded
//! generator (ChaCha8; the thesis' seed 23341 is used as a seed, the sequence is not
//! MATLAB's).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of the noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseSpec {
    pub seed: u64,
    /// Height of the power spectral density.
    pub power: f64,
    /// Hold time [s].
    pub sample_time: f64,
    /// Output clip [deg/s].
    pub clip: f64,
}

/// The noise generator for both axes (independent streams).
#[derive(Clone, Debug)]
pub struct Noise {
    spec: NoiseSpec,
    rng: ChaCha8Rng,
    held: [f64; 2],
    next: f64,
}

impl Noise {
    pub fn new(spec: NoiseSpec) -> Self {
        Noise {
            spec,
            rng: ChaCha8Rng::seed_from_u64(spec.seed),
            held: [0.0; 2],
            next: f64::NEG_INFINITY,
        }
    }

    /// Noise at time `t` (call with non-decreasing `t`).
    pub fn at(&mut self, t: f64) -> [f64; 2] {
        while t >= self.next {
            let sd = (self.spec.power / self.spec.sample_time).sqrt();
            for h in &mut self.held {
                *h = (sd * gaussian(&mut self.rng)).clamp(-self.spec.clip, self.spec.clip);
            }
            self.next = if self.next.is_finite() {
                self.next + self.spec.sample_time
            } else {
                t + self.spec.sample_time
            };
        }
        self.held
    }
}

/// Standard normal sample (Box–Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
