//! `confmap collision-matrix SCENE [--robot NAME] [--step DEG] [-o FILE.srdf] [--json]`: the
//! link-pair classes MoveIt's SRDF needs, `Never` and `Always` proven over every joint's whole
//! range ([`crate::matrix`]).

use std::path::PathBuf;

use serde_json::{json, Value};

use crate::error::Result;
use crate::matrix::{self, Class, Matrix};
use crate::term::esc;

/// Classify every link pair of a robot (and link vs scene body) over the whole joint ranges.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene TOML file (its `[[robot]]` brings the URDF).
    pub scene: PathBuf,
    /// Which `[[robot]]` (needed when the scene has several).
    #[arg(long, value_name = "NAME")]
    pub robot: Option<String>,
    /// Finest box [deg] per joint; the colliding fraction and example are found at this
    /// resolution (a colliding window wider than 2 steps is always seen).
    #[arg(long, value_name = "DEG", default_value_t = matrix::DEFAULT_STEP, value_parser = crate::cli::numbers::matrix_step)]
    pub step: f64,
    /// Box queries per pair before it is left unsettled.
    #[arg(long, value_name = "N", default_value_t = matrix::DEFAULT_MAX_BOXES, value_parser = crate::cli::numbers::big(1, crate::cli::numbers::MAX_COUNT))]
    pub max_boxes: u64,
    /// Write MoveIt's SRDF (`<disable_collisions>` for Adjacent, Never and Always) here.
    #[arg(short, long, value_name = "FILE.srdf")]
    pub output: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<u8> {
    matrix::check_options(a.step, a.max_boxes)?;
    let scene = crate::cli::scenes::resolve(&a.scene)?;
    let opts = matrix::Options {
        step: a.step,
        max_boxes: a.max_boxes,
    };
    let fr = matrix::full_range::load(&scene.path, a.robot.as_deref(), opts.step / 2.0)?;
    if let Some(out) = &a.output {
        let inputs: Vec<&std::path::Path> = fr.inputs.iter().map(|p| p.as_path()).collect();
        crate::output::check_output(out, &inputs)?;
    }
    let pb = crate::cli::progress(0, "pairs");
    let m = matrix::compute(fr, &opts, &pb)?;
    pb.finish_and_clear();
    if let Some(out) = &a.output {
        crate::output::write_atomic(out, matrix::srdf::srdf(&m).as_bytes())?;
    }
    if a.json {
        let mut v = to_json(&m);
        v["output"] = json!(a.output.as_ref().map(|p| p.to_string_lossy()));
        crate::cli::emit_json(&v);
    } else {
        table(&m);
        if let Some(out) = &a.output {
            crate::cli::outln!("wrote {}", crate::term::shown(&out));
        }
    }
    Ok(0)
}

/// Joint name as the robot's URDF spells it (scene joints keep their own).
fn joint_name(m: &Matrix, j: usize) -> String {
    let n = &m.fr.scene.joints[j].name;
    n.strip_prefix(&format!("{}/", m.fr.robot))
        .unwrap_or(n)
        .to_string()
}

/// Link name (URDF) or scene body name.
fn body_name(m: &Matrix, b: usize) -> String {
    match m.fr.link_of[b] {
        Some(l) => m.fr.urdf.links[l].name.clone(),
        None => m.fr.scene.bodies[b].name.clone(),
    }
}

fn counts(m: &Matrix) -> Vec<(Class, usize)> {
    let all = [
        Class::Adjacent,
        Class::Always,
        Class::Never,
        Class::Sometimes,
        Class::Undecided,
    ];
    all.iter()
        .map(|&c| (c, m.entries.iter().filter(|e| e.class == c).count()))
        .collect()
}

pub fn to_json(m: &Matrix) -> Value {
    let sc = &m.fr.scene;
    let joints: Vec<Value> =
        m.fr.robot_joints
            .iter()
            .map(|&j| {
                let a = &sc.joints[j].axis;
                json!({"name": joint_name(m, j), "min": a.min, "max": a.max()})
            })
            .collect();
    let held: serde_json::Map<String, Value> =
        m.fr.held
            .iter()
            .map(|(n, v)| (n.clone(), json!(v)))
            .collect();
    let pairs: Vec<Value> = m
        .entries
        .iter()
        .map(|e| {
            let p = e.proof.as_ref();
            let example = p.and_then(|p| p.example.as_ref()).map(|ex| {
                ex.iter()
                    .map(|&(j, deg)| (joint_name(m, j), json!(deg)))
                    .collect::<serde_json::Map<_, _>>()
            });
            json!({
                "link1": body_name(m, e.a),
                "link2": body_name(m, e.b),
                "scene_body": m.fr.link_of[e.b].is_none(),
                "class": e.class.name(),
                "undecided": e.undecided,
                "relative_joints": p.map_or(vec![], |p| p.joints.iter().map(|&j| joint_name(m, j)).collect()),
                "colliding_fraction": e.fraction(),
                "proven_free_fraction": p.map(|p| p.free),
                "proven_colliding_fraction": p.map(|p| p.colliding),
                "unsettled_fraction": p.map(|p| p.unsettled),
                "example_deg": example,
                "boxes": p.map(|p| json!(p.boxes)),
            })
        })
        .collect();
    let counts: serde_json::Map<String, Value> = counts(m)
        .into_iter()
        .map(|(c, n)| (c.name().to_string(), json!(n)))
        .collect();
    json!({
        "scene": sc.name,
        "robot": m.fr.robot,
        "urdf_robot": m.fr.urdf_name,
        "step_deg": m.step,
        "safe_distance": sc.safe_distance,
        "never_margin_mm": 2.0 * m.cover,
        "joints": joints,
        "held": held,
        "pairs": pairs,
        "counts": counts,
        "seconds": m.seconds,
    })
}

fn table(m: &Matrix) {
    let sc = &m.fr.scene;
    crate::cli::outln!(
        "robot `{}`: {} joints explored over their whole ranges at step {}°, {} pairs, δ = {} mm; Never = the meshes stay farther than δ (samples > δ + {:.3} mm) at every configuration",
        esc(&m.fr.robot),
        m.fr.robot_joints.len(),
        m.step,
        m.entries.len(),
        sc.safe_distance,
        2.0 * m.cover
    );
    let w = m
        .entries
        .iter()
        .flat_map(|e| [body_name(m, e.a).len(), body_name(m, e.b).len()])
        .max()
        .unwrap_or(5)
        .max(5);
    crate::cli::outln!(
        "{:<w$}  {:<w$}  {:<10} {:>9} {:>8}  example (deg)",
        "link1",
        "link2",
        "class",
        "colliding",
        "boxes"
    );
    for e in &m.entries {
        let p = e.proof.as_ref();
        let frac = e
            .fraction()
            .map_or("-".to_string(), |f| format!("{:.2} %", 100.0 * f));
        let boxes = p.map_or("-".to_string(), |p| p.boxes.tested.to_string());
        let example = p
            .and_then(|p| p.example.as_ref())
            .filter(|_| e.class != Class::Always)
            .map_or(String::new(), |ex| {
                ex.iter()
                    .map(|&(j, d)| format!("{}={d:.2}", esc(&joint_name(m, j))))
                    .collect::<Vec<_>>()
                    .join(" ")
            });
        let class = if e.undecided {
            format!("{}*", e.class.name())
        } else {
            e.class.name().to_string()
        };
        let line = format!(
            "{:<w$}  {:<w$}  {:<10} {:>9} {:>8}  {}",
            esc(&body_name(m, e.a)),
            esc(&body_name(m, e.b)),
            class,
            frac,
            boxes,
            example
        );
        crate::cli::outln!("{}", line.trim_end());
    }
    let c: Vec<String> = counts(m)
        .into_iter()
        .map(|(c, n)| format!("{} {n}", c.name()))
        .collect();
    crate::cli::outln!("{} ({:.1} s)", c.join(", "), m.seconds);
    if m.entries.iter().any(|e| e.undecided) {
        crate::cli::outln!("* some boxes left unsettled: the fraction is an estimate at the step");
    }
}
