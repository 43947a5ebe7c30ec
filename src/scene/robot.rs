//! A scene's `[[robot]]` (contract §7): a URDF reduced to §1 joints and bodies.
//!
//! Links are placed at the zero pose (every axis at 0°, held joints at their values) by
//! composing `<origin>` and joint motions in f64 from the base pose. An axis joint becomes a §1
//! joint whose `axis` and `pivot` are its frame's in the world; by the product of exponentials
//! that reproduces URDF forward kinematics exactly: `∏ O_i·M_i(q_i) = ∏ R_i^world(q_i) · ∏ O_i`.
//! Fixed and held joints fold into the nearest axis above; links above every axis are fixed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::kinematics::Joint;
use super::toml_types::JointToml;
use super::urdf::{parse_srdf, Geometry, JointKind, Urdf};
use super::{mesh, sample};
use crate::cspace::axis::ANGLE_EPS;
use crate::error::{Error, Result};
use crate::math::{DIso, DMat3, DVec3, Vec3};

/// `[[robot]]` as typed.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RobotToml {
    pub name: String,
    pub urdf: String,
    pub base_translate: Option<[f64; 3]>,
    pub base_rpy: Option<[f64; 3]>,
    pub srdf: Option<String>,
    #[serde(default)]
    pub axis: Vec<RobotAxisToml>,
    #[serde(default)]
    pub hold: BTreeMap<String, f64>,
}

/// `[[robot.axis]]` as typed.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RobotAxisToml {
    pub joint: String,
    pub min: f64,
    pub max: f64,
    pub step: f64,
    #[serde(default)]
    pub wrap: bool,
}

/// A body of a robot: one link's collision elements, world frame at the zero pose.
#[derive(Clone, Debug)]
pub struct RobotBody {
    /// `robot/link`.
    pub name: String,
    /// Index into [`Robot::joints`], `None` when fixed.
    pub joint: Option<usize>,
    pub points: Vec<Vec3>,
    /// URDF link index.
    pub link: usize,
}

/// A reduced robot.
#[derive(Clone, Debug)]
pub struct Robot {
    pub name: String,
    pub urdf: Urdf,
    /// §1 joints, one per `[[robot.axis]]`, parents indexing this list.
    pub joints: Vec<Joint>,
    pub bodies: Vec<RobotBody>,
    /// Checked pairs among [`Robot::bodies`] (`a < b`), by the §7 rule.
    pub checked: Vec<(usize, usize)>,
    /// URDF and SRDF bytes, hashed into the scene's SHA-256.
    pub bytes: Vec<u8>,
}

fn valid_name(n: &str) -> bool {
    let mut c = n.chars();
    matches!(c.next(), Some(f) if f.is_ascii_alphanumeric())
        && c.all(|ch| ch.is_ascii_alphanumeric() || "._-".contains(ch))
}

/// Where a `<mesh filename>` lives: `package://PKG/…` through `[packages]` (folders relative
/// to the scene file) and confined to that folder (`package://p/../../x` is refused:
/// [`crate::input::confined`]), `file://` absolute, anything else relative to the URDF.
fn resolve_mesh(
    filename: &str,
    urdf: &Path,
    packages: &BTreeMap<String, String>,
    scene_dir: &Path,
) -> std::result::Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        // `package:///pkg/…` (an empty host) means `package://pkg/…` to pinocchio, which
        // loads it; example-robot-data's Talos has 90 such collision meshes.
        let rest = rest.trim_start_matches('/');
        let (pkg, tail) = rest.split_once('/').unwrap_or((rest, ""));
        return match packages.get(pkg) {
            Some(dir) => crate::input::confined(&scene_dir.join(dir), tail, &format!("`package://{pkg}/…`"))
                .map_err(|e| e.to_string()),
            None => Err(format!(
                "cannot resolve `package://{pkg}`: add `{pkg} = \"FOLDER\"` to the scene's [packages]"
            )),
        };
    }
    if let Some(abs) = filename.strip_prefix("file://") {
        return Ok(PathBuf::from(abs));
    }
    Ok(urdf.parent().unwrap_or(Path::new(".")).join(filename))
}

/// Transform f64 points to f32, refusing coordinates that are not finite in f32.
fn to_f32(t: &DIso, pts: impl Iterator<Item = DVec3>, out: &mut Vec<Vec3>) -> bool {
    for p in pts {
        let q = t.transform_point3(p).as_vec3();
        if !q.is_finite() {
            return false;
        }
        out.push(q);
    }
    true
}

impl Robot {
    /// Read the URDF (and SRDF) of `r` and reduce it. `scene` and `dir` are the scene file and
    /// its folder; `spacing` is `point_spacing` (required when a link has collision geometry).
    ///
    /// Every error, whatever reported it (the URDF parser, a mesh reader, the memory check),
    /// comes out here with the `SCENE: [[robot]] `NAME`:` prefix (docs/urdf.md), and only here.
    pub fn load(
        r: &RobotToml,
        packages: &BTreeMap<String, String>,
        scene: &Path,
        dir: &Path,
        spacing: Option<f64>,
    ) -> Result<Robot> {
        Robot::load_in(r, packages, dir, spacing).map_err(|e| {
            e.context(format_args!(
                "{}: [[robot]] `{}`",
                crate::term::shown(&scene),
                crate::term::esc(&r.name)
            ))
        })
    }

    /// [`Robot::load`] without the prefix.
    fn load_in(
        r: &RobotToml,
        packages: &BTreeMap<String, String>,
        dir: &Path,
        spacing: Option<f64>,
    ) -> Result<Robot> {
        if !valid_name(&r.name) {
            return Err(Error::input(
                "`name` must match [A-Za-z0-9][A-Za-z0-9._-]* (it prefixes joint and body names)",
            ));
        }
        let urdf_path = dir.join(&r.urdf);
        let (u, text) = Urdf::load(&urdf_path)?;
        let uf = crate::term::shown(&urdf_path).to_string();
        let mut bytes = text.into_bytes();
        // Messages about a URDF element name the URDF file, its line and the element.
        let jerr = |j: usize, m: String| {
            let jt = &u.joints[j];
            Error::input(format!(
                "{uf}:{}: <joint name=\"{}\" type=\"{}\">: {m}",
                jt.line,
                jt.name,
                jt.kind.name()
            ))
        };
        // Base pose.
        let bt = r.base_translate.unwrap_or([0.0; 3]);
        let br = r.base_rpy.unwrap_or([0.0; 3]);
        if bt.iter().chain(&br).any(|v| !v.is_finite()) {
            return Err(Error::input(
                "`base_translate` or `base_rpy` has a NaN or infinite value",
            ));
        }
        let rpy = DVec3::from_array(br.map(f64::to_radians));
        let base = DIso::from_mat3_translation(super::urdf::rpy_matrix(rpy), DVec3::from_array(bt));
        // Axes.
        let mut axis_of = vec![None; u.joints.len()];
        for (k, a) in r.axis.iter().enumerate() {
            let j = u.joint(&a.joint).ok_or_else(|| {
                Error::input(format!(
                    "[[robot.axis]] #{}: `{}` is not a joint of {uf}",
                    k + 1,
                    a.joint
                ))
            })?;
            let jt = &u.joints[j];
            if axis_of[j].is_some() {
                return Err(jerr(j, "listed twice in [[robot.axis]]".into()));
            }
            match jt.kind {
                JointKind::Revolute | JointKind::Continuous => {}
                k if k.multi_dof() => {
                    return Err(jerr(
                        j,
                        format!(
                            "a {} joint cannot be a C-space axis: it has more than one degree of freedom, and an axis is one revolute or continuous joint (leave it out of [[robot.axis]] and it stays at its zero pose)",
                            k.name()
                        ),
                    ))
                }
                k => {
                    return Err(jerr(
                        j,
                        format!(
                            "a {} joint cannot be a C-space axis (only revolute or continuous)",
                            k.name()
                        ),
                    ))
                }
            }
            if a.wrap && jt.kind != JointKind::Continuous {
                return Err(jerr(j, "`wrap = true` needs a continuous joint".into()));
            }
            if let Some((lo, hi)) = jt.limit {
                if a.min < lo - ANGLE_EPS || a.max > hi + ANGLE_EPS {
                    return Err(jerr(
                        j,
                        format!(
                            "axis range [{}, {}]° lies outside the joint's <limit> [{lo:.6}, {hi:.6}]°",
                            a.min, a.max
                        ),
                    ));
                }
            }
            if r.hold.contains_key(&a.joint) {
                return Err(jerr(j, "both an axis and in [robot.hold]".into()));
            }
            if !valid_name(&a.joint) {
                return Err(jerr(
                    j,
                    "the name must match [A-Za-z0-9][A-Za-z0-9._-]* to become an axis name".into(),
                ));
            }
            axis_of[j] = Some(k);
        }
        // Held joints.
        for (name, &v) in &r.hold {
            let j = u.joint(name).ok_or_else(|| {
                Error::input(format!("[robot.hold]: `{name}` is not a joint of {uf}"))
            })?;
            let jt = &u.joints[j];
            if !v.is_finite() {
                return Err(jerr(j, format!("[robot.hold] value {v} is not finite")));
            }
            match jt.kind {
                JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {}
                // Its zero pose, which is where it is anyway.
                k if k.multi_dof() && v == 0.0 => {}
                k if k.multi_dof() => {
                    return Err(jerr(
                        j,
                        format!(
                            "held at {v}: a {} joint has no single value, so it can only be held at 0 (its zero pose, where it stays when not listed)",
                            k.name()
                        ),
                    ))
                }
                k => {
                    return Err(jerr(
                        j,
                        format!(
                            "a {} joint cannot be held (it has no single value)",
                            k.name()
                        ),
                    ))
                }
            }
            if let Some((lo, hi)) = jt.limit {
                let unit = if jt.kind == JointKind::Prismatic {
                    "mm"
                } else {
                    "°"
                };
                if v < lo - ANGLE_EPS || v > hi + ANGLE_EPS {
                    return Err(jerr(
                        j,
                        format!(
                            "held at {v} {unit}, outside its <limit> [{lo:.6}, {hi:.6}] {unit}"
                        ),
                    ));
                }
            }
        }
        // Mimic joints follow their held joint (URDF `<mimic>`); following an axis would need
        // a coupled axis, which §1 joints cannot express.
        let mut held_at: BTreeMap<String, f64> = r.hold.clone();
        for (j, jt) in u.joints.iter().enumerate() {
            let Some((m, mult, off)) = &jt.mimic else {
                continue;
            };
            // A mimic of a joint the URDF lacks is an ordinary joint, as pinocchio and MoveIt
            // load it (example-robot-data's alex_psyonic_hands mimics `index_q1`, which it
            // names `Left_index_q1`): held at 0 unless listed, or an axis.
            let Some(mj) = u.joint(m) else {
                continue;
            };
            if r.hold.contains_key(&jt.name) || axis_of[j].is_some() {
                return Err(jerr(
                    j,
                    format!("mimics `{m}`, so it can be neither an axis nor held"),
                ));
            }
            let mimics = |k: usize| {
                u.joints[k]
                    .mimic
                    .as_ref()
                    .is_some_and(|(m, ..)| u.joint(m).is_some())
            };
            if axis_of[mj].is_some() || mimics(mj) {
                return Err(jerr(
                    j,
                    format!(
                        "mimics `{m}`, which is a C-space axis or a mimic itself (not supported)"
                    ),
                ));
            }
            let v = mimic_value(
                &u,
                j,
                mj,
                *mult,
                *off,
                r.hold.get(m).copied().unwrap_or(0.0),
            );
            held_at.insert(jt.name.clone(), v);
        }
        // Zero pose: link frames in the world, axis frames, carrying axis of each link.
        let nl = u.links.len();
        let mut link_pose = vec![DIso::IDENTITY; nl];
        let mut carrier: Vec<Option<usize>> = vec![None; nl];
        let mut frame = vec![DIso::IDENTITY; r.axis.len()];
        let mut axis_parent: Vec<Option<usize>> = vec![None; r.axis.len()];
        link_pose[u.root()] = base;
        for j in u.topological() {
            let jt = &u.joints[j];
            let f = link_pose[jt.parent] * jt.origin;
            let held = held_at.get(&jt.name).copied().unwrap_or(0.0);
            let motion = match jt.kind {
                _ if axis_of[j].is_some() => DIso::IDENTITY,
                JointKind::Revolute | JointKind::Continuous if held != 0.0 => {
                    DIso::from_mat3(DMat3::from_axis_angle(jt.axis, held.to_radians()))
                }
                JointKind::Prismatic => DIso::from_translation(jt.axis * held),
                _ => DIso::IDENTITY,
            };
            link_pose[jt.child] = f * motion;
            carrier[jt.child] = match axis_of[j] {
                Some(k) => {
                    frame[k] = f;
                    axis_parent[k] = carrier[jt.parent];
                    Some(k)
                }
                None => carrier[jt.parent],
            };
        }
        // §1 joints, in [[robot.axis]] order; a parent must come first.
        let mut joints = Vec::new();
        for (k, a) in r.axis.iter().enumerate() {
            let j = u.joint(&a.joint).unwrap_or(0);
            if let Some(p) = axis_parent[k] {
                if p > k {
                    return Err(jerr(
                        j,
                        format!(
                            "listed in [[robot.axis]] before the axis above it, `{}`",
                            r.axis[p].joint
                        ),
                    ));
                }
            }
            let f = frame[k];
            let dir = f.matrix3 * u.joints[j].axis;
            let jt = JointToml {
                name: format!("{}/{}", r.name, a.joint),
                parent: String::new(),
                axis: dir.to_array().to_vec(),
                pivot: f.translation.to_array().to_vec(),
                min: a.min,
                max: a.max,
                step: a.step,
                wrap: a.wrap,
            };
            joints.push(Joint::from_toml(&jt, axis_parent[k]).map_err(|m| {
                Error::input(format!("[[robot.axis]] #{} `{}`: {m}", k + 1, a.joint))
            })?);
        }
        // Bodies: every link with collision geometry, all its elements in one cloud.
        let mut bodies = Vec::new();
        for (l, link) in u.links.iter().enumerate() {
            if link.collisions.is_empty() {
                continue;
            }
            let lerr = |line: u32, m: String| {
                Error::input(format!("{uf}:{line}: link `{}`: {m}", link.name))
            };
            let dm = match spacing {
                Some(d) if d.is_finite() && d > 0.0 => d,
                Some(d) => {
                    return Err(Error::input(format!(
                        "`point_spacing` = {d} must be finite and > 0"
                    )))
                }
                None => {
                    return Err(lerr(
                        link.line,
                        "has collision geometry, so the scene needs `point_spacing`".into(),
                    ))
                }
            };
            if !valid_name(&link.name) {
                return Err(lerr(
                    link.line,
                    "the name must match [A-Za-z0-9][A-Za-z0-9._-]* to become a body name".into(),
                ));
            }
            let radius = sample::covering_radius(dm);
            let mut tris: Vec<[Vec3; 3]> = Vec::new();
            let mut points = Vec::new();
            for c in &link.collisions {
                let t = link_pose[l] * c.origin;
                match &c.geometry {
                    Geometry::Mesh { filename, scale_mm } => {
                        let p = resolve_mesh(filename, &urdf_path, packages, dir)
                            .map_err(|m| lerr(c.line, m))?;
                        let dae = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("dae"));
                        if dae {
                            return Err(lerr(
                                c.line,
                                format!(
                                    "{}: COLLADA (.dae) meshes are not supported; convert it to STL, OBJ or PLY (e.g. `assimp export {} out.stl`, or MeshLab) and point <mesh filename> at that",
                                    crate::term::shown(&p),
                                    crate::term::shown(&p)
                                ),
                            ));
                        }
                        if !p.is_file() {
                            return Err(lerr(
                                c.line,
                                format!(
                                    "mesh `{filename}`: {} is missing or not a regular file",
                                    crate::term::shown(&p)
                                ),
                            ));
                        }
                        let m = mesh::load_mesh(&p).map_err(|e| {
                            e.context(format!("{uf}:{}: link `{}`", c.line, link.name))
                        })?;
                        let before = tris.len();
                        let mut flat = Vec::with_capacity(3 * m.len());
                        // Scale, then place: an unscaled mesh in mm with scale 0.001 stays exact.
                        let ok = to_f32(
                            &t,
                            m.iter().flatten().map(|v| v.as_dvec3() * *scale_mm),
                            &mut flat,
                        );
                        if !ok {
                            return Err(lerr(
                                c.line,
                                format!(
                                    "{}: placed coordinates are not finite in f32",
                                    crate::term::shown(&p)
                                ),
                            ));
                        }
                        tris.extend(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
                        debug_assert_eq!(tris.len() - before, m.len());
                    }
                    Geometry::Shape(s) => {
                        let n = s.estimate(radius as f64).ok_or_else(|| {
                            lerr(c.line, format!("{s:?} is too large for point_spacing {dm}"))
                        })?;
                        crate::resources::check_memory(
                            &format!("{uf}:{}: link `{}` {s:?}", c.line, link.name),
                            crate::resources::estimate(n as u64, 24.0, 0),
                        )?;
                        if !to_f32(&t, s.sample(radius as f64).into_iter(), &mut points) {
                            return Err(lerr(
                                c.line,
                                "placed coordinates are not finite in f32".into(),
                            ));
                        }
                    }
                }
            }
            if !tris.is_empty() {
                let area: f64 = tris
                    .iter()
                    .map(|t| ((t[1] - t[0]).cross(t[2] - t[0]).length() * 0.5) as f64)
                    .sum();
                let r2 = (radius as f64).powi(2);
                crate::resources::check_memory(
                    &format!("{uf}:{}: sampling link `{}`", link.line, link.name),
                    crate::resources::estimate(
                        (2.0 * area / r2) as u64 + 3 * tris.len() as u64,
                        40.0,
                        0,
                    ),
                )?;
                let mut s = sample::sample_surface(&tris, radius);
                s.extend(points);
                points = s;
            }
            bodies.push(RobotBody {
                name: format!("{}/{}", r.name, link.name),
                joint: carrier[l],
                points,
                link: l,
            });
        }
        // Pairs (§7): rigid or URDF-adjacent are skipped, and SRDF-disabled ones.
        let disabled = match &r.srdf {
            Some(s) => {
                let p = dir.join(s);
                let text = crate::input::read_text(&p, crate::input::Kind::Srdf)?;
                let pairs = parse_srdf(&p, &text, &u)?;
                bytes.extend(text.into_bytes());
                pairs
            }
            None => vec![],
        };
        let parent_link = |l: usize| u.parent_joint(l).map(|j| u.joints[j].parent);
        let mut checked = Vec::new();
        for a in 0..bodies.len() {
            for b in a + 1..bodies.len() {
                let (la, lb) = (bodies[a].link, bodies[b].link);
                let rigid = bodies[a].joint == bodies[b].joint;
                let adjacent = parent_link(la) == Some(lb) || parent_link(lb) == Some(la);
                if !(rigid || adjacent || disabled.contains(&(la.min(lb), la.max(lb)))) {
                    checked.push((a, b));
                }
            }
        }
        Ok(Robot {
            name: r.name.clone(),
            urdf: u,
            joints,
            bodies,
            checked,
            bytes,
        })
    }
}

/// One robot's bodies in the scene's list.
#[derive(Clone, Debug)]
struct Span {
    first: usize,
    count: usize,
    /// Checked pairs, scene body indices.
    checked: Vec<(usize, usize)>,
}

/// Where each robot's bodies lie in the scene's list, to decide pairs.
#[derive(Clone, Debug, Default)]
pub struct Placement {
    spans: Vec<Span>,
}

impl Placement {
    /// Append `robot`'s joints to `joints` and its bodies (as scene bodies) to `bodies`.
    pub fn attach(
        &mut self,
        robot: Robot,
        joints: &mut Vec<Joint>,
        bodies: &mut Vec<super::Body>,
    ) -> Result<()> {
        let (jo, bo) = (joints.len(), bodies.len());
        for j in &robot.joints {
            if joints.iter().any(|o| o.name == j.name) {
                return Err(Error::input(format!(
                    "{}: joint `{}` is declared twice",
                    crate::term::shown(&robot.urdf.path),
                    j.name
                )));
            }
        }
        joints.extend(robot.joints.into_iter().map(|mut j| {
            j.parent = j.parent.map(|p| p + jo);
            j
        }));
        let n = robot.bodies.len();
        bodies.extend(robot.bodies.into_iter().map(|b| super::Body {
            name: b.name,
            joint: b.joint.map(|j| j + jo),
            points: b.points,
            source: robot.urdf.path.clone(),
        }));
        let checked = robot
            .checked
            .into_iter()
            .map(|(a, b)| (a + bo, b + bo))
            .collect();
        self.spans.push(Span {
            first: bo,
            count: n,
            checked,
        });
        Ok(())
    }

    /// For two bodies of one robot, whether §7 checks them; `None` otherwise (§1 applies).
    pub fn same_robot(&self, a: usize, b: usize) -> Option<bool> {
        self.spans
            .iter()
            .find(|s| {
                let r = s.first..s.first + s.count;
                r.contains(&a) && r.contains(&b)
            })
            .map(|s| s.checked.contains(&(a.min(b), a.max(b))))
    }
}

/// The value [deg, mm when prismatic] of URDF joint `j`, which mimics joint `mj` held at
/// `master` (URDF `<mimic multiplier offset>` relates the values in SI units, rad and m; the
/// scene holds deg and mm). The loader poses the robot with it, and `collision-matrix` reports
/// it.
pub fn mimic_value(u: &Urdf, j: usize, mj: usize, mult: f64, off: f64, master: f64) -> f64 {
    let si = |k: JointKind| {
        if k == JointKind::Prismatic {
            1e-3
        } else {
            1f64.to_radians()
        }
    };
    (mult * master * si(u.joints[mj].kind) + off) / si(u.joints[j].kind)
}
