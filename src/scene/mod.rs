//! Scenes (contract §1): the TOML file, meshes and point clouds, surface sampling, kinematics.
//!
//! [`Scene::load`] parses and validates everything a build needs; errors name the file and
//! the field or value that is wrong.

pub mod bounds;
pub mod kinematics;
pub mod mesh;
pub mod names;
pub mod primitive;
pub mod robot;
pub mod sample;
mod toml_types;
pub mod urdf;

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::cspace::Axis;
use crate::error::{Error, Result};
use crate::math::Vec3;
pub use kinematics::Joint;

/// Largest scene file accepted [bytes].
pub const MAX_SCENE_BYTES: u64 = 16 << 20;

/// Largest grid a scene may declare (as the `.cspace` reader): indices are 64-bit throughout,
/// and grids past 2³² are built in slabs ([`crate::engine::slab`]); what a machine can hold is
/// decided by the memory budget ([`crate::engine::check_memory`]), not here.
pub const MAX_CONFIGS: u64 = 1 << 40;

/// A body: a point cloud in world coordinates at the zero pose, carried by a joint or fixed.
#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    /// Index into [`Scene::joints`], or `None` for a fixed body.
    pub joint: Option<usize>,
    /// Sample points, world frame at the zero pose [mm].
    pub points: Vec<Vec3>,
    /// Where the points came from (for messages).
    pub source: PathBuf,
}

/// A `[[cspace]]` group (contract §4): a subset of joints, one output file.
#[derive(Clone, Debug)]
pub struct Group {
    pub name: String,
    pub joints: Vec<usize>,
}

/// A loaded, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub path: PathBuf,
    /// SHA-256 of the scene file's bytes.
    pub sha256: String,
    pub safe_distance: f64,
    pub point_spacing: Option<f64>,
    pub clearance_cap: f64,
    pub joints: Vec<Joint>,
    pub bodies: Vec<Body>,
    /// Checked pairs `(a, b)` with `a < b`, body indices (contract §1).
    pub pairs: Vec<(usize, usize)>,
    pub groups: Vec<Group>,
}

impl Scene {
    /// Load and validate a scene file and every mesh it names.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = crate::input::read_text(path, crate::input::Kind::Scene)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Scene::parse(&text, path, dir)
    }

    /// Parse and validate scene text; `path` names it in messages and `dir` resolves mesh
    /// paths (the entry point of the scene fuzz target).
    pub fn parse(text: &str, path: &Path, dir: &Path) -> Result<Scene> {
        let sha256 = hex(&Sha256::digest(text.as_bytes()));
        let raw: toml_types::SceneToml = toml::from_str(text).map_err(|e| {
            Error::input(format!(
                "{}: {}",
                crate::term::shown(&path),
                e.to_string().trim_end()
            ))
        })?;
        build_scene(raw, path, dir, sha256)
    }

    /// Axes of the full C-space, one per joint, in declaration order.
    pub fn axes(&self) -> Vec<Axis> {
        self.joints.iter().map(|j| j.axis.clone()).collect()
    }

    /// Joint chain of a body, root first (empty for a fixed body).
    pub fn chain(&self, body: usize) -> Vec<usize> {
        match self.bodies[body].joint {
            None => vec![],
            Some(j) => self.joint_chain(j),
        }
    }

    /// Ancestors of joint `j` and `j` itself, root first.
    pub fn joint_chain(&self, j: usize) -> Vec<usize> {
        let mut out = vec![j];
        let mut cur = j;
        while let Some(p) = self.joints[cur].parent {
            out.push(p);
            cur = p;
        }
        out.reverse();
        out
    }

    /// The sub-scene of a `[[cspace]]` group (contract §4): the group's joints only, the fixed
    /// bodies, and the bodies whose whole chain lies in the group.
    pub fn group_scene(&self, g: &Group) -> Scene {
        let keep_joint: Vec<bool> = (0..self.joints.len())
            .map(|j| g.joints.contains(&j))
            .collect();
        let mut new_index = vec![usize::MAX; self.joints.len()];
        let mut joints = Vec::new();
        for (j, jt) in self.joints.iter().enumerate() {
            if keep_joint[j] {
                new_index[j] = joints.len();
                let mut jt = jt.clone();
                jt.parent = jt.parent.map(|p| new_index[p]);
                joints.push(jt);
            }
        }
        let mut bodies = Vec::new();
        let mut body_map = vec![usize::MAX; self.bodies.len()];
        for (b, body) in self.bodies.iter().enumerate() {
            if self.chain(b).iter().all(|&j| keep_joint[j]) {
                body_map[b] = bodies.len();
                let mut nb = body.clone();
                nb.joint = body.joint.map(|j| new_index[j]);
                bodies.push(nb);
            }
        }
        let pairs = self
            .pairs
            .iter()
            .filter(|(a, b)| body_map[*a] != usize::MAX && body_map[*b] != usize::MAX)
            .map(|(a, b)| (body_map[*a], body_map[*b]))
            .collect();
        Scene {
            name: format!("{}-{}", self.name, g.name),
            joints,
            bodies,
            pairs,
            groups: vec![],
            ..self.clone()
        }
    }

    /// Total sample points.
    pub fn point_count(&self) -> usize {
        self.bodies.iter().map(|b| b.points.len()).sum()
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn build_scene(
    raw: toml_types::SceneToml,
    path: &Path,
    dir: &Path,
    sha256: String,
) -> Result<Scene> {
    let f = crate::term::shown(&path).to_string();
    let err = |m: String| Error::input(format!("{f}: {m}"));
    use names::{check_name, NameKind};
    check_name(&raw.name, NameKind::File).map_err(|m| err(format!("`name`: {m}")))?;
    let safe_distance = bounds::length("safe_distance", raw.safe_distance).map_err(&err)?;
    let cap = raw.clearance_cap.unwrap_or(100.0);
    if !(cap.is_finite() && cap > 0.0) {
        return Err(err(format!(
            "`clearance_cap` = {cap} must be finite and > 0"
        )));
    }
    if cap > 65504.0 {
        return Err(err(format!(
            "`clearance_cap` = {cap} exceeds the f16 range (65504)"
        )));
    }
    // Checked before any mesh is read: sampling at 0 or NaN spacing would never end.
    if let Some(dm) = raw.point_spacing {
        bounds::length("point_spacing", dm).map_err(&err)?;
    }
    if raw.joint.is_empty() && raw.robot.iter().all(|r| r.axis.is_empty()) {
        return Err(err(
            "the scene has no [[joint]] and no [[robot.axis]]: a C-space needs at least one axis"
                .into(),
        ));
    }
    // Joints.
    let mut joints: Vec<Joint> = Vec::new();
    let mut bodies: Vec<Body> = Vec::new();
    for (k, j) in raw.joint.iter().enumerate() {
        let at = format!("[[joint]] #{} `{}`", k + 1, j.name);
        check_name(&j.name, NameKind::Part)
            .map_err(|m| err(format!("[[joint]] #{}: {m}", k + 1)))?;
        if j.name == "world" {
            return Err(err(format!(
                "{at}: `world` is reserved for the fixed frame"
            )));
        }
        if joints.iter().any(|o| o.name == j.name) {
            return Err(err(format!("{at}: duplicate joint name")));
        }
        let parent = if j.parent == "world" {
            None
        } else {
            match joints.iter().position(|o| o.name == j.parent) {
                Some(p) => Some(p),
                None => {
                    let later = raw.joint.iter().skip(k).any(|o| o.name == j.parent);
                    return Err(err(if later || j.parent == j.name {
                        format!(
                            "{at}: parent `{}` is not declared before it (cycle or wrong order)",
                            j.parent.escape_debug()
                        )
                    } else {
                        format!("{at}: unknown parent `{}`", j.parent.escape_debug())
                    }));
                }
            }
        };
        joints.push(Joint::from_toml(j, parent).map_err(|m| err(format!("{at}: {m}")))?);
    }
    // Robots (contract §7): their axes follow the scene's joints, their bodies come first.
    let mut robots = robot::Placement::default();
    let mut robot_bytes = Vec::new();
    for r in &raw.robot {
        let r = robot::Robot::load(r, &raw.packages, path, dir, raw.point_spacing)?;
        robot_bytes.extend_from_slice(&r.bytes);
        robots.attach(r, &mut joints, &mut bodies)?;
    }
    let has_robot_points = !bodies.is_empty();
    let total: u64 = joints
        .iter()
        .try_fold(1u64, |acc, j| acc.checked_mul(j.axis.count as u64))
        .unwrap_or(u64::MAX);
    if total > MAX_CONFIGS {
        return Err(err(format!(
            "the grid has {total} configurations, more than the {MAX_CONFIGS} (2^40) a scene may have"
        )));
    }
    // Bodies: read every mesh and cloud first, estimate the sampling, then sample.
    enum Geometry {
        Mesh(Vec<[Vec3; 3]>),
        Cloud(Vec<Vec3>),
    }
    let mut loaded: Vec<(String, Option<usize>, Geometry, PathBuf)> = Vec::new();
    for (k, b) in raw.body.iter().enumerate() {
        check_name(&b.name, NameKind::Part)
            .map_err(|m| err(format!("[[body]] #{}: {m}", k + 1)))?;
        let at = format!("[[body]] #{} `{}`", k + 1, b.name);
        if loaded.iter().any(|o| o.0 == b.name) || bodies.iter().any(|o| o.name == b.name) {
            return Err(err(format!("{at}: duplicate body name")));
        }
        let joint = if b.joint == "world" {
            None
        } else {
            Some(
                joints
                    .iter()
                    .position(|j| j.name == b.joint)
                    .ok_or_else(|| {
                        err(format!("{at}: unknown joint `{}`", b.joint.escape_debug()))
                    })?,
            )
        };
        let t = match &b.translate {
            None => [0.0; 3],
            Some(v) => bounds::vec3("translate", v).map_err(|m| err(format!("{at}: {m}")))?,
        };
        let t = Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32);
        let range_err = |p: &Path, (i, v): (usize, Vec3)| {
            err(format!(
                "{at}: {} point {i} is at {v} after `translate`: coordinates must be finite and within ±{:e} mm",
                crate::term::shown(&p),
                bounds::MAX_COORD
            ))
        };
        let (geom, source) = match (&b.mesh, &b.points) {
            (Some(m), None) => {
                if raw.point_spacing.is_none() {
                    return Err(err(format!(
                        "{at}: has a mesh, so `point_spacing` is required"
                    )));
                }
                let p = dir.join(m);
                let tris = mesh::load_mesh(&p)?;
                let tris: Vec<[Vec3; 3]> = tris.into_iter().map(|t3| t3.map(|v| v + t)).collect();
                if let Some(bad) = bounds::first_out_of_range(tris.iter().flatten().copied()) {
                    return Err(range_err(&p, bad));
                }
                (Geometry::Mesh(tris), p)
            }
            (None, Some(pc)) => {
                let p = dir.join(pc);
                let pts: Vec<Vec3> = mesh::load_points(&p)?.into_iter().map(|v| v + t).collect();
                if let Some(bad) = bounds::first_out_of_range(pts.iter().copied()) {
                    return Err(range_err(&p, bad));
                }
                (Geometry::Cloud(pts), p)
            }
            (Some(_), Some(_)) => {
                return Err(err(format!(
                    "{at}: give either `mesh` or `points`, not both"
                )))
            }
            (None, None) => return Err(err(format!("{at}: needs `mesh` or `points`"))),
        };
        loaded.push((b.name.clone(), joint, geom, source));
    }
    // Sampling estimated from the triangles before anything is sampled (contract §1).
    let radius = raw.point_spacing.map(sample::covering_radius);
    let max_points = crate::resources::available_bytes()
        .map_or(f64::INFINITY, |a| a as f64 / bounds::BYTES_PER_SAMPLE);
    let mut points_est = bodies.iter().map(|b| b.points.len() as f64).sum::<f64>();
    for (_, _, g, _) in &loaded {
        points_est += match (g, radius) {
            (Geometry::Mesh(tris), Some(r)) => {
                sample::sample_count(tris, r, max_points - points_est)
            }
            (Geometry::Cloud(p), _) => p.len() as f64,
            (Geometry::Mesh(_), None) => 0.0,
        };
    }
    let est_bytes = if points_est.is_finite() {
        crate::resources::estimate(points_est as u64, bounds::BYTES_PER_SAMPLE, 0)
    } else {
        u64::MAX
    };
    crate::resources::check_memory(
        &format!(
            "{f}: sampling the meshes at `point_spacing` = {} mm ({})",
            raw.point_spacing.unwrap_or(0.0),
            if points_est.is_finite() {
                format!("about {points_est:.3e} points")
            } else {
                "more points than the budget holds".into()
            }
        ),
        est_bytes,
    )?;
    for (name, joint, g, source) in loaded {
        let points = match (g, radius) {
            (Geometry::Mesh(tris), Some(r)) => sample::sample_surface(&tris, r),
            (Geometry::Cloud(p), _) => p,
            (Geometry::Mesh(_), None) => {
                return Err(err(format!(
                    "[[body]] `{name}`: has a mesh, so `point_spacing` is required"
                )))
            }
        };
        if points.is_empty() {
            return Err(err(format!(
                "[[body]] `{name}`: {} has no points",
                crate::term::shown(&source)
            )));
        }
        bodies.push(Body {
            name,
            joint,
            points,
            source,
        });
    }
    // Safe distance vs spacing: thesis Eq. 2.17.
    if let Some(dm) = raw.point_spacing {
        let need = 3f64.sqrt() / 2.0 * dm;
        let sampled = has_robot_points || raw.body.iter().any(|b| b.mesh.is_some());
        if sampled && raw.safe_distance < need - 1e-12 {
            return Err(err(format!(
                "`safe_distance` = {} is below √3/2·point_spacing = {need:.4} mm (thesis Eq. 2.17): touching surfaces could be missed",
                raw.safe_distance
            )));
        }
    }
    // Precision (issue 25): no position so far from the origin that f32 cannot resolve a small
    // part of δ and d_m (see [`bounds::PRECISION_FRACTION`]).
    {
        let scale = raw
            .point_spacing
            .map_or(raw.safe_distance, |d| d.min(raw.safe_distance));
        let limit = bounds::max_resolved(scale);
        let far = |pts: &mut dyn Iterator<Item = f64>| pts.fold(0.0f64, f64::max);
        let mut worst: Option<(String, f64)> = None;
        for b in &bodies {
            let m = far(&mut b.points.iter().map(|p| p.abs().max_element() as f64));
            if m > limit && worst.as_ref().is_none_or(|w| m > w.1) {
                worst = Some((format!("[[body]] `{}`", crate::term::esc(&b.name)), m));
            }
        }
        for j in &joints {
            let m = j.pivot.abs().max_element();
            if m > limit && worst.as_ref().is_none_or(|w| m > w.1) {
                worst = Some((format!("joint `{}`'s pivot", crate::term::esc(&j.name)), m));
            }
        }
        if let Some((what, m)) = worst {
            return Err(err(format!(
                "{what} lies {m:.3e} mm from the scene's origin, where f32 positions resolve only \
                 {:.3e} mm: more than {}% of min(safe_distance, point_spacing) = {scale} mm, so \
                 bits could be silently wrong; positions must stay within {limit:.3e} mm of the \
                 origin (move the scene with `translate` and the pivots)",
                bounds::f32_resolution(m),
                bounds::PRECISION_FRACTION * 100.0
            )));
        }
    }
    // Ignored pairs.
    let mut ignored = Vec::new();
    for (k, ig) in raw.ignore.iter().enumerate() {
        let find = |n: &str| {
            bodies.iter().position(|b| b.name == n).ok_or_else(|| {
                err(format!(
                    "[[ignore]] #{}: unknown body `{}`",
                    k + 1,
                    n.escape_debug()
                ))
            })
        };
        let (a, b) = (find(&ig.a)?, find(&ig.b)?);
        ignored.push((a.min(b), a.max(b)));
    }
    // Checked pairs (contract §1).
    let mut pairs = Vec::new();
    for a in 0..bodies.len() {
        for b in a + 1..bodies.len() {
            let (ja, jb) = (bodies[a].joint, bodies[b].joint);
            let skip = match robots.same_robot(a, b) {
                Some(checked) => !checked,
                None => match (ja, jb) {
                    (None, None) => true,
                    (Some(x), Some(y)) => {
                        x == y || joints[x].parent == Some(y) || joints[y].parent == Some(x)
                    }
                    _ => false,
                },
            };
            if !skip && !ignored.contains(&(a, b)) {
                pairs.push((a, b));
            }
        }
    }
    // Groups.
    let mut groups = Vec::new();
    for (k, g) in raw.cspace.iter().enumerate() {
        let at = format!("[[cspace]] #{} `{}`", k + 1, g.name);
        check_name(&g.name, NameKind::File)
            .map_err(|m| err(format!("[[cspace]] #{}: {m}", k + 1)))?;
        if groups.iter().any(|o: &Group| o.name == g.name) {
            return Err(err(format!("{at}: duplicate group name")));
        }
        if g.joints.is_empty() {
            return Err(err(format!(
                "{at}: `joints` is empty: a group needs at least one joint"
            )));
        }
        let mut js = Vec::new();
        for n in &g.joints {
            let j = joints
                .iter()
                .position(|j| &j.name == n)
                .ok_or_else(|| err(format!("{at}: unknown joint `{}`", n.escape_debug())))?;
            if js.contains(&j) {
                return Err(err(format!("{at}: joint `{n}` listed twice")));
            }
            js.push(j);
        }
        for &j in &js {
            if let Some(p) = joints[j].parent {
                if !js.contains(&p) {
                    return Err(err(format!(
                        "{at}: joint `{}` needs its parent `{}` in the group",
                        joints[j].name, joints[p].name
                    )));
                }
            }
        }
        js.sort();
        groups.push(Group {
            name: g.name.clone(),
            joints: js,
        });
    }
    // The hash covers the robots' URDF and SRDF bytes, which shape the C-space as much.
    let sha256 = if robot_bytes.is_empty() {
        sha256
    } else {
        let mut h = Sha256::new();
        h.update(sha256.as_bytes());
        h.update(&robot_bytes);
        hex(&h.finalize())
    };
    Ok(Scene {
        name: raw.name,
        path: path.to_path_buf(),
        sha256,
        safe_distance,
        point_spacing: raw.point_spacing,
        clearance_cap: cap,
        joints,
        bodies,
        pairs,
        groups,
    })
}
