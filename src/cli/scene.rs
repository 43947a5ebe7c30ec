//! `confmap scene SCENE [--json]` (contract §7): the resolved scene, as the build sees it —
//! every joint (world axis and pivot at the zero pose, grid), every body (carrying joint, point
//! count) and the checked pairs. For URDF robots this shows what the import made.

use std::path::PathBuf;

use serde_json::{json, Value};

use crate::error::Result;
use crate::scene::Scene;

/// Show a scene's joints, bodies and checked pairs.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene TOML file.
    pub scene: PathBuf,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// The resolved scene as JSON: keys `joints`, `bodies`, `pairs` (contract §7).
pub fn describe(s: &Scene) -> Value {
    let joint_name = |j: Option<usize>| match j {
        Some(j) => s.joints[j].name.clone(),
        None => "world".to_string(),
    };
    let joints: Vec<Value> = s
        .joints
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "parent": joint_name(j.parent),
                "axis": j.dir.to_array(),
                "pivot": j.pivot.to_array(),
                "grid": {"min": j.axis.min, "max": j.axis.max(), "step": j.axis.step,
                         "count": j.axis.count, "wrap": j.axis.wrap},
            })
        })
        .collect();
    let bodies: Vec<Value> = s
        .bodies
        .iter()
        .map(|b| {
            json!({"name": b.name, "joint": joint_name(b.joint), "points": b.points.len(),
                   "source": crate::term::shown(&b.source).to_string()})
        })
        .collect();
    let pairs: Vec<Value> = s
        .pairs
        .iter()
        .map(|&(a, b)| json!([s.bodies[a].name, s.bodies[b].name]))
        .collect();
    json!({"scene": s.name, "sha256": s.sha256, "joints": joints, "bodies": bodies, "pairs": pairs})
}

pub fn run(a: Args) -> Result<u8> {
    let scene = crate::cli::scenes::resolve(&a.scene)?;
    let s = Scene::load(&scene.path)?;
    if a.json {
        crate::cli::emit_json(&describe(&s));
        return Ok(0);
    }
    // Values that print as ±0.000000 (rounding residue of base rotations) print as 0.
    let c = |x: f64| if x.abs() < 5e-7 { 0.0 } else { x };
    let v = |x: crate::math::DVec3| format!("[{:.6}, {:.6}, {:.6}]", c(x.x), c(x.y), c(x.z));
    crate::cli::outln!("{}: scene `{}`", crate::term::shown(&a.scene), s.name);
    crate::cli::outln!("joints ({}):", s.joints.len());
    for j in &s.joints {
        let parent = j.parent.map_or("world", |p| s.joints[p].name.as_str());
        crate::cli::outln!(
            "  {:<20} parent {:<16} axis {} pivot {} grid {}..{} step {} ({}{})",
            j.name,
            parent,
            v(j.dir),
            v(j.pivot),
            j.axis.min,
            j.axis.max(),
            j.axis.step,
            j.axis.count,
            if j.axis.wrap { ", wrap" } else { "" }
        );
    }
    crate::cli::outln!("bodies ({}, {} points):", s.bodies.len(), s.point_count());
    for b in &s.bodies {
        let joint = b.joint.map_or("world", |j| s.joints[j].name.as_str());
        crate::cli::outln!(
            "  {:<20} joint {:<16} {:>7} points",
            b.name,
            joint,
            b.points.len()
        );
    }
    crate::cli::outln!("checked pairs ({}):", s.pairs.len());
    for &(a, b) in &s.pairs {
        crate::cli::outln!("  {} – {}", s.bodies[a].name, s.bodies[b].name);
    }
    Ok(0)
}
