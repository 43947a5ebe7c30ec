//! Collision matrix (issue 21 item 1): for every link pair of a robot, and every robot link
//! against every scene body, the class MoveIt's SRDF `<disable_collisions>` needs — over the
//! whole range of every joint the pair depends on, with `Never` and `Always` *proven*.
//!
//! - [`full_range`]: the scene with every revolute joint of the robot over its whole range;
//! - [`prove`]: one pair's subdivision of its relative chain's joint box with the block bound;
//! - [`srdf`]: the SRDF text.
//!
//! Classes: `Adjacent` (one link is the other's URDF parent: not computed, as MoveIt does),
//! `Never` (every box settled free: the meshes never come within δ), `Always` (every box
//! settled colliding), `Sometimes` (a colliding and a free configuration were both seen;
//! `undecided` when some volume was left unsettled, so the fraction is an estimate), and
//! `Undecided` (neither proof went through and one of the two kinds was never seen: e.g. no
//! collision found, yet not proven free — MoveIt's Setup Assistant would call it `Never`).

pub mod full_range;
pub mod prove;
pub mod srdf;

use std::path::Path;

use rayon::prelude::*;

use crate::engine::cpu::Prepared;
use crate::engine::pairs::PairJob;
use crate::error::Result;
use crate::scene::sample::covering_radius;

pub use full_range::FullRange;
pub use prove::Proof;

/// Default matrix step [deg]: leaves one step wide, colliding windows of 2 steps always seen.
pub const DEFAULT_STEP: f64 = 1.0;

/// Accepted `--step` [deg]: finer grids cost memory per joint table, coarser ones say little.
pub const STEP_RANGE: (f64, f64) = (0.01, 45.0);

/// Default budget of box queries per pair.
pub const DEFAULT_MAX_BOXES: u64 = 100_000;

/// A pair's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub enum Class {
    Adjacent,
    Always,
    Never,
    Sometimes,
    Undecided,
}

impl Class {
    pub fn name(self) -> &'static str {
        match self {
            Class::Adjacent => "Adjacent",
            Class::Always => "Always",
            Class::Never => "Never",
            Class::Sometimes => "Sometimes",
            Class::Undecided => "Undecided",
        }
    }

    /// Whether MoveIt's SRDF gets a `<disable_collisions>` for it.
    pub fn disables(self) -> bool {
        matches!(self, Class::Adjacent | Class::Never | Class::Always)
    }
}

/// One row of the matrix.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Scene body indices; `a` is a robot link, `b` a link or a scene body.
    pub a: usize,
    pub b: usize,
    pub class: Class,
    /// `Sometimes` with unsettled volume: the fraction is an estimate.
    pub undecided: bool,
    /// `None` for `Adjacent`.
    pub proof: Option<Proof>,
}

impl Entry {
    /// Estimated colliding fraction of the joint box (settled colliding, plus unsettled
    /// volume whose middle collides).
    pub fn fraction(&self) -> Option<f64> {
        self.proof
            .as_ref()
            .map(|p| p.colliding + p.unsettled_colliding)
    }
}

/// Options of a matrix run.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Matrix step [deg]: the finest box, one step per joint.
    pub step: f64,
    pub max_boxes: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            step: DEFAULT_STEP,
            max_boxes: DEFAULT_MAX_BOXES,
        }
    }
}

/// The computed matrix.
pub struct Matrix {
    pub fr: FullRange,
    pub entries: Vec<Entry>,
    /// Covering radius of the sampling [mm] (the `Never` margin is twice it).
    pub cover: f64,
    /// The matrix step [deg].
    pub step: f64,
    pub seconds: f64,
}

/// Every pair of `fr`: robot link pairs, then robot links against scene bodies.
pub fn pairs(fr: &FullRange) -> Vec<(usize, usize, bool)> {
    let u = &fr.urdf;
    let parent_link = |l: usize| u.parent_joint(l).map(|j| u.joints[j].parent);
    let n = fr.scene.bodies.len();
    let mut out = Vec::new();
    for a in 0..n {
        let Some(la) = fr.link_of[a] else { continue };
        for b in a + 1..n {
            if let Some(lb) = fr.link_of[b] {
                let adjacent = parent_link(la) == Some(lb) || parent_link(lb) == Some(la);
                out.push((a, b, adjacent));
            }
        }
    }
    for a in 0..n {
        if fr.link_of[a].is_some() {
            for b in 0..n {
                if fr.link_of[b].is_none() {
                    out.push((a, b, false));
                }
            }
        }
    }
    out
}

/// Compute the matrix of `fr`, advancing `progress` by one per pair.
pub fn compute(fr: FullRange, opts: &Options, progress: &indicatif::ProgressBar) -> Result<Matrix> {
    let start = std::time::Instant::now();
    let scene = &fr.scene;
    let cover = scene
        .point_spacing
        .map_or(0.0, |d| covering_radius(d) as f64);
    // Per pair in flight, a heap of at most `max_boxes + 1` boxes (two index vectors each).
    let per_box = 64.0 + 16.0 * scene.joints.len() as f64;
    crate::resources::check_memory(
        &format!(
            "{}: --max-boxes {} on {} threads",
            crate::term::shown(&scene.path),
            opts.max_boxes,
            rayon::current_num_threads()
        ),
        crate::resources::estimate(
            opts.max_boxes
                .saturating_add(1)
                .saturating_mul(rayon::current_num_threads() as u64),
            per_box,
            0,
        ),
    )?;
    let prep = Prepared::new(scene);
    let list = pairs(&fr);
    progress.set_length(list.len() as u64);
    let entries: Vec<Entry> = list
        .par_iter()
        .map(|&(a, b, adjacent)| {
            let e = if adjacent {
                Entry {
                    a,
                    b,
                    class: Class::Adjacent,
                    undecided: false,
                    proof: None,
                }
            } else {
                let mut joints = scene.chain(a);
                joints.extend(scene.chain(b));
                joints.sort();
                joints.dedup();
                let job = PairJob {
                    a,
                    b,
                    joints,
                    thr: scene.safe_distance as f32,
                };
                let p = prove::prove(scene, &prep, &job, cover, opts.max_boxes);
                let class = classify(&p);
                Entry {
                    a,
                    b,
                    class,
                    undecided: class == Class::Sometimes && p.unsettled > 0.0,
                    proof: Some(p),
                }
            };
            progress.inc(1);
            e
        })
        .collect();
    Ok(Matrix {
        fr,
        entries,
        cover,
        step: opts.step,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The class of a finished subdivision (module doc).
pub fn classify(p: &Proof) -> Class {
    // Every box queried was settled, or split into boxes that were: counts, not volume sums.
    let b = &p.boxes;
    let complete = b.unsettled == 0 && b.left_by_budget == 0;
    if complete && b.colliding == 0 {
        Class::Never
    } else if complete && b.free == 0 {
        Class::Always
    } else if p.example.is_some() && p.seen_free {
        Class::Sometimes
    } else {
        Class::Undecided
    }
}

/// Refuse a step outside [`STEP_RANGE`] or a zero budget (exit 2, naming the flag).
pub fn check_options(step: f64, max_boxes: u64) -> Result<()> {
    if !(step.is_finite() && (STEP_RANGE.0..=STEP_RANGE.1).contains(&step)) {
        return Err(crate::error::Error::input(format!(
            "--step: {step} must be a step from {} to {} deg",
            STEP_RANGE.0, STEP_RANGE.1
        )));
    }
    if max_boxes == 0 {
        return Err(crate::error::Error::input(
            "--max-boxes: 0 settles nothing; give at least 1".to_string(),
        ));
    }
    Ok(())
}

/// Load `scene` and compute the matrix of `robot`.
pub fn run(
    scene: &Path,
    robot: Option<&str>,
    opts: &Options,
    progress: &indicatif::ProgressBar,
) -> Result<Matrix> {
    check_options(opts.step, opts.max_boxes)?;
    let fr = full_range::load(scene, robot, opts.step / 2.0)?;
    compute(fr, opts, progress)
}

#[cfg(test)]
mod tests {
    use super::prove::BoxCounts;
    use super::*;

    fn proof(free: u64, colliding: u64, unsettled: u64, left: u64, ex: bool, seen: bool) -> Proof {
        Proof {
            boxes: BoxCounts {
                tested: free + colliding + unsettled,
                free,
                colliding,
                unsettled,
                left_by_budget: left,
            },
            example: ex.then(|| vec![(0, 1.0)]),
            seen_free: seen,
            ..Proof::default()
        }
    }

    /// Never and Always only when every box was settled one way; anything left open is
    /// Sometimes (both kinds seen) or Undecided.
    #[test]
    fn classes_need_complete_proofs() {
        assert_eq!(classify(&proof(5, 0, 0, 0, false, true)), Class::Never);
        assert_eq!(classify(&proof(0, 5, 0, 0, true, false)), Class::Always);
        assert_eq!(classify(&proof(5, 0, 1, 0, false, true)), Class::Undecided);
        assert_eq!(classify(&proof(5, 0, 0, 1, false, true)), Class::Undecided);
        assert_eq!(classify(&proof(0, 5, 1, 0, true, false)), Class::Undecided);
        assert_eq!(classify(&proof(3, 2, 0, 0, true, true)), Class::Sometimes);
        assert_eq!(classify(&proof(3, 0, 2, 0, true, true)), Class::Sometimes);
    }
}
