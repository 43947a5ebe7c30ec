//! `build --cross-check N` (issue 9, item 5): after a build, recompute N random configurations
//! with the f64 evaluation of the thesis algorithm (`reference`, Alg. 2.1/2.2) and refuse the
//! result on any disagreement outside the ±`BAND_MM` band around δ, so a driver or compiler
//! defect on a user's GPU is caught before a file is written, not shipped to a controller.
//! Half the samples are drawn among colliding configurations, half among all (most of a grid
//! is free, and a missed collision is the failure that matters).

use rand::{Rng, SeedableRng};

use super::query::BAND_MM;
use super::{reference, BuildOptions, BuildOutput, CODE_COLLIDE};
use crate::cspace::Grid;
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Samples `auto` checks on a hardware GPU when the user asked for none.
pub const AUTO_SAMPLES: usize = 256;

/// What a cross-check compared.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CrossCheck {
    pub samples: usize,
    /// Configurations whose reference distance lies in the band (either bit accepted).
    pub band: usize,
    /// Disagreements outside the band: reference collides, build says free.
    pub missed: usize,
    /// Disagreements outside the band: build collides, reference free.
    pub false_collisions: usize,
    /// Clearances further from the reference than f16 rounding plus the band.
    pub clearance_off: usize,
    pub seconds: f64,
}

/// Compare `out` with the reference at `n` configurations drawn with `seed`.
pub fn run(
    scene: &Scene,
    opts: &BuildOptions,
    out: &BuildOutput,
    n: usize,
    seed: u64,
) -> CrossCheck {
    let t0 = std::time::Instant::now();
    let g = Grid::new(scene.axes());
    let len = g.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let ones = out.occupancy.count_ones();
    let mut picks: Vec<usize> = Vec::with_capacity(n);
    for k in 0..n.min(len) {
        if k % 2 == 1 && ones > 0 {
            // The (r+1)-th colliding configuration, found by a short scan from a random start.
            let start = rng.random_range(0..len);
            if let Some(i) = (0..len)
                .map(|d| (start + d) % len)
                .take(1 << 16)
                .find(|&i| out.occupancy.get(i))
            {
                picks.push(i);
                continue;
            }
        }
        picks.push(rng.random_range(0..len));
    }
    let jobs = super::jobs_for(scene, opts);
    let cap = out
        .clearance
        .as_ref()
        .map(|_| scene.clearance_cap)
        .unwrap_or(scene.safe_distance + 1.0);
    let refs = reference::eval_many(
        scene,
        &jobs,
        &picks,
        Some(cap.max(scene.safe_distance + 1.0)),
    );
    let mut r = CrossCheck {
        samples: picks.len(),
        ..Default::default()
    };
    let thr = scene.safe_distance;
    for (&i, &(code, d)) in picks.iter().zip(&refs) {
        let want = code & CODE_COLLIDE != 0;
        let got = out.occupancy.get(i);
        // Certified builds set bits for whole cells: only "reference collides ⇒ bit" holds.
        if got != want {
            if (d - thr).abs() <= BAND_MM as f64 {
                r.band += 1;
            } else if want {
                r.missed += 1;
            } else if !opts.certified {
                r.false_collisions += 1;
            }
        }
        if let Some(c) = &out.clearance {
            let w = d.min(scene.clearance_cap) as f32;
            if (c[i].to_f32() - w).abs() > w.abs() * 2f32.powi(-10) + 2.0 * BAND_MM {
                r.clearance_off += 1;
            }
        }
    }
    r.seconds = t0.elapsed().as_secs_f64();
    r
}

impl CrossCheck {
    /// An error (runtime: exit 1) when anything disagreed outside the band.
    pub fn verdict(&self, backend: &str) -> Result<()> {
        if self.missed + self.false_collisions + self.clearance_off == 0 {
            return Ok(());
        }
        Err(Error::runtime(format!(
            "cross-check of the {backend} build against the reference failed at {} of {} random \
             configurations ({} missed collisions, {} false collisions, {} clearances off); \
             nothing was written. The GPU driver or compiler computes wrong results here: use \
             --backend cpu, and please report the adapter",
            self.missed + self.false_collisions + self.clearance_off,
            self.samples,
            self.missed,
            self.false_collisions,
            self.clearance_off
        )))
    }
}
