//! The scene a collision matrix is computed on: one `[[robot]]` of a scene with every
//! revolute and continuous joint of its URDF made an axis over its whole `<limit>` range
//! (a continuous joint over a full turn), not only the scene's `[[robot.axis]]` grid.
//!
//! The scene file is rewritten in memory and loaded by the ordinary loader (so URDF, meshes,
//! sampling and every refusal are the build's): the chosen robot's `axis` list is replaced,
//! its `srdf` (the matrix is what writes one) and the scene's `[[ignore]]` and `[[cspace]]`
//! tables are dropped, and other robots are left out (their links are not this robot's SRDF's
//! business). Joints that cannot be axes stay held where the scene holds them: prismatic
//! joints, and joints that mimic or are mimicked (§7 supports mimics of held joints only).
//! After loading, each axis gets a fine grid (half the matrix step, see [`super::prove`]): the
//! loader would refuse the product of whole ranges as a C-space, but the matrix never forms
//! it — each pair works on the few joints between its two links.

use std::path::{Path, PathBuf};

use crate::cspace::Axis;
use crate::error::{Error, Result};
use crate::input;
use crate::scene::urdf::{JointKind, Urdf};
use crate::scene::Scene;

/// A scene prepared for the collision matrix of one robot.
pub struct FullRange {
    pub scene: Scene,
    /// The robot's `name` (body and joint prefix).
    pub robot: String,
    /// `<robot name>` of its URDF (the SRDF's).
    pub urdf_name: String,
    pub urdf: Urdf,
    /// Per scene body: the URDF link index when it is one of the robot's links.
    pub link_of: Vec<Option<usize>>,
    /// Scene joints (indices) that come from the robot: every explored joint.
    pub robot_joints: Vec<usize>,
    /// Movable joints that stay held, with their value [deg, mm when prismatic].
    pub held: Vec<(String, f64)>,
    /// Files read (scene, URDF, SRDF): an output must not replace one.
    pub inputs: Vec<PathBuf>,
}

/// Load `path` for the matrix of robot `robot` (optional when the scene has one robot), every
/// explored joint on a grid of at most `fine_step` degrees.
pub fn load(path: &Path, robot: Option<&str>, fine_step: f64) -> Result<FullRange> {
    let f = crate::term::shown(&path).to_string();
    let err = |m: String| Error::input(format!("{f}: {m}"));
    let text = input::read_text(path, input::Kind::Scene)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| err(e.to_string().trim_end().to_string()))?;
    let robots = match table.get("robot") {
        Some(toml::Value::Array(a)) if !a.is_empty() => a.clone(),
        _ => {
            return Err(err(
                "has no [[robot]]: collision-matrix works on a URDF robot (contract §7)".into(),
            ))
        }
    };
    let name_of = |r: &toml::Value| r.get("name").and_then(|n| n.as_str()).map(str::to_string);
    let names: Vec<String> = robots.iter().filter_map(name_of).collect();
    let chosen = match robot {
        Some(n) => robots
            .iter()
            .find(|r| name_of(r).as_deref() == Some(n))
            .ok_or_else(|| {
                err(format!(
                    "--robot `{}`: no such [[robot]] (robots: {})",
                    crate::term::esc(n),
                    names.join(", ")
                ))
            })?,
        None if robots.len() == 1 => &robots[0],
        None => {
            return Err(err(format!(
                "has {} robots: name one with --robot ({})",
                robots.len(),
                names.join(", ")
            )))
        }
    };
    let mut chosen = chosen
        .as_table()
        .cloned()
        .ok_or_else(|| err("[[robot]] is not a table".into()))?;
    let rname = name_of(&toml::Value::Table(chosen.clone()))
        .ok_or_else(|| err("[[robot]]: missing `name`".into()))?;
    let urdf_rel = chosen
        .get("urdf")
        .and_then(|u| u.as_str())
        .ok_or_else(|| err(format!("[[robot]] `{rname}`: missing `urdf`")))?
        .to_string();
    let urdf_path = dir.join(&urdf_rel);
    let (urdf, urdf_text) = Urdf::load(&urdf_path)?;
    let urdf_name = urdf_robot_name(&urdf_path, &urdf_text)?;
    let mut inputs = vec![path.to_path_buf(), urdf_path.clone()];
    if let Some(s) = chosen.get("srdf").and_then(|s| s.as_str()) {
        inputs.push(dir.join(s));
    }

    // Which joints become axes: revolute and continuous ones that no mimic ties to another.
    let mimicked: Vec<&str> = urdf
        .joints
        .iter()
        .filter_map(|j| j.mimic.as_ref().map(|m| m.0.as_str()))
        .collect();
    let mut hold = match chosen.get("hold") {
        Some(toml::Value::Table(t)) => t.clone(),
        _ => toml::Table::new(),
    };
    let mut axes = Vec::new();
    let mut ranges = Vec::new();
    for j in urdf.topological() {
        let jt = &urdf.joints[j];
        let rotary = matches!(jt.kind, JointKind::Revolute | JointKind::Continuous);
        if !rotary || jt.mimic.is_some() || mimicked.contains(&jt.name.as_str()) {
            continue;
        }
        let (lo, hi) = match (jt.kind, jt.limit) {
            (JointKind::Revolute, Some((lo, hi))) => (lo, hi),
            // A full turn: −180° and 180° are the same pose, so the closed range covers it.
            _ => (-180.0, 180.0),
        };
        if hi <= lo {
            continue;
        }
        hold.remove(&jt.name);
        let mut a = toml::Table::new();
        a.insert("joint".into(), jt.name.clone().into());
        a.insert("min".into(), lo.into());
        a.insert("max".into(), hi.into());
        a.insert("step".into(), (hi - lo).into());
        axes.push(toml::Value::Table(a));
        ranges.push((format!("{rname}/{}", jt.name), lo, hi));
    }
    if axes.is_empty() {
        return Err(err(format!(
            "[[robot]] `{rname}`: {} has no revolute or continuous joint to explore",
            crate::term::shown(&urdf_path)
        )));
    }
    // Held where the scene holds them; a mimic where its held joint puts it (as the loader).
    let held_value = |name: &str| {
        hold.get(name)
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            .unwrap_or(0.0)
    };
    let held: Vec<(String, f64)> = urdf
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| !matches!(j.kind, JointKind::Fixed))
        .filter(|(_, j)| !ranges.iter().any(|r| r.0 == format!("{rname}/{}", j.name)))
        .map(|(k, j)| {
            let v = match &j.mimic {
                Some((m, mult, off)) => match urdf.joint(m) {
                    Some(mj) => {
                        crate::scene::robot::mimic_value(&urdf, k, mj, *mult, *off, held_value(m))
                    }
                    None => held_value(&j.name),
                },
                None => held_value(&j.name),
            };
            (j.name.clone(), v)
        })
        .collect();
    chosen.insert("axis".into(), toml::Value::Array(axes));
    chosen.insert("hold".into(), toml::Value::Table(hold));
    chosen.remove("srdf");
    table.insert(
        "robot".into(),
        toml::Value::Array(vec![toml::Value::Table(chosen)]),
    );
    table.remove("ignore");
    table.remove("cspace");
    let text = toml::to_string(&table)
        .map_err(|e| Error::runtime(format!("{f}: rewriting the scene: {e}")))?;
    let mut scene = Scene::parse(&text, path, dir)?;

    // The fine grids: `count − 1` whole sub-steps over each range, closed at both ends.
    let mut robot_joints = Vec::new();
    for (name, lo, hi) in &ranges {
        let j = scene
            .joints
            .iter()
            .position(|x| &x.name == name)
            .expect("robot axis loaded");
        scene.joints[j].axis = fine_axis(name, *lo, *hi, fine_step);
        robot_joints.push(j);
    }
    for j in 0..scene.joints.len() {
        if !robot_joints.contains(&j) {
            // A scene joint: its own range (a full turn when it wraps), on the fine grid.
            let a = &scene.joints[j].axis;
            let hi = if a.wrap { a.min + 360.0 } else { a.max() };
            scene.joints[j].axis = fine_axis(&a.name.clone(), a.min, hi, fine_step);
        }
    }
    // Each joint's rotation table (one f64 pose per fine value) is held by the engine.
    let values: u64 = scene.joints.iter().map(|j| j.axis.count as u64).sum();
    crate::resources::check_memory(
        &format!("{f}: joint tables of the collision matrix at {fine_step}° ({values} values)"),
        crate::resources::estimate(
            values,
            2.0 * std::mem::size_of::<crate::math::DIso>() as f64,
            0,
        ),
    )?;
    let prefix = format!("{rname}/");
    let link_of = scene
        .bodies
        .iter()
        .map(|b| b.name.strip_prefix(&prefix).and_then(|l| urdf.link(l)))
        .collect();
    Ok(FullRange {
        scene,
        robot: rname,
        urdf_name,
        urdf,
        link_of,
        robot_joints,
        held,
        inputs,
    })
}

/// `[lo, hi]` in whole steps of at most `step` degrees (one value when the range is empty).
pub fn fine_axis(name: &str, lo: f64, hi: f64, step: f64) -> Axis {
    let n = ((hi - lo) / step - 1e-9).ceil().max(1.0) as usize;
    Axis {
        name: name.to_string(),
        min: lo,
        step: if hi > lo { (hi - lo) / n as f64 } else { step },
        count: if hi > lo { n + 1 } else { 1 },
        wrap: false,
    }
}

/// `<robot name="…">` of a URDF file.
fn urdf_robot_name(path: &Path, text: &str) -> Result<String> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| Error::input(format!("{}: {e}", crate::term::shown(&path))))?;
    Ok(doc
        .root_element()
        .attribute("name")
        .unwrap_or("robot")
        .to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fine grid covers exactly `[lo, hi]` with steps no larger than asked.
    #[test]
    fn fine_axis_closes_the_range() {
        for (lo, hi, step) in [
            (-166.158, 166.158, 0.5),
            (-90.0, 90.0, 0.125),
            (0.0, 1.0, 5.0),
        ] {
            let a = fine_axis("j", lo, hi, step);
            assert!(a.step <= step + 1e-12, "{a:?}");
            assert!((a.max() - hi).abs() < 1e-9, "{a:?}");
            assert_eq!(a.min, lo);
            assert!(!a.wrap);
        }
        assert_eq!(fine_axis("j", 3.0, 3.0, 1.0).count, 1);
    }
}
