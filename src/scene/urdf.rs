//! URDF and SRDF files (contract §7) read into a typed model, in millimetres.
//!
//! XML is parsed by `roxmltree`; this module only interprets the URDF elements confmap needs
//! (`<link>`/`<collision>`, `<joint>`) and the SRDF's `<disable_collisions>`. Errors name the
//! file, the line and the element: `arm.urdf:12: <joint name="j2">: unknown parent link `l9``;
//! [`super::robot::Robot::load`] puts the scene and `[[robot]]` in front of every one.
//! `<visual>`, `<inertial>`, `<transmission>`, `<gazebo>` and the like are not used.
//! Files are read through the input door ([`crate::input::read_text`]), like every other input.

use std::path::{Path, PathBuf};

use super::primitive::Primitive;
use crate::error::{Error, Result};
use crate::math::{DIso, DMat3, DVec3};

/// URDF length unit → scene unit: metres → millimetres.
pub const MM_PER_M: f64 = 1000.0;

/// A parsed URDF robot: links and joints in document order, lengths in mm.
#[derive(Clone, Debug)]
pub struct Urdf {
    pub path: PathBuf,
    pub links: Vec<Link>,
    pub joints: Vec<UrdfJoint>,
}

#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    pub line: u32,
    pub collisions: Vec<Collision>,
}

/// One `<collision>` element: its geometry placed in the link frame by `<origin>`.
#[derive(Clone, Debug)]
pub struct Collision {
    pub line: u32,
    pub origin: DIso,
    pub geometry: Geometry,
}

#[derive(Clone, Debug)]
pub enum Geometry {
    /// `filename` as written; `scale_mm` = URDF `scale` × 1000 (mesh files are in metres).
    Mesh {
        filename: String,
        scale_mm: DVec3,
    },
    Shape(Primitive),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
    /// Not in the URDF spec, but written by some exporters (a ball joint, 3 degrees of freedom).
    Spherical,
}

impl JointKind {
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
            JointKind::Spherical => "spherical",
        }
    }

    /// Floating, planar and spherical joints: more than one degree of freedom, so no single
    /// value; confmap keeps them at their zero pose (the child frame at `<origin>`).
    pub fn multi_dof(self) -> bool {
        matches!(
            self,
            JointKind::Floating | JointKind::Planar | JointKind::Spherical
        )
    }
}

#[derive(Clone, Debug)]
pub struct UrdfJoint {
    pub name: String,
    pub line: u32,
    pub kind: JointKind,
    /// Link indices.
    pub parent: usize,
    pub child: usize,
    /// Child frame in the parent link frame at joint value 0 [mm].
    pub origin: DIso,
    /// Unit axis in the joint frame (URDF default `1 0 0`).
    pub axis: DVec3,
    /// `<limit lower upper>`: degrees for revolute, mm for prismatic; `None` when absent.
    pub limit: Option<(f64, f64)>,
    /// `<mimic joint multiplier offset>`: value = multiplier · that joint's + offset, in URDF
    /// units (rad, m).
    pub mimic: Option<(String, f64, f64)>,
}

fn line_of(doc: &roxmltree::Document, n: roxmltree::Node) -> u32 {
    doc.text_pos_at(n.range().start).row
}

/// `name="…"` of an element, for messages.
fn label(n: roxmltree::Node) -> String {
    match n.attribute("name") {
        Some(name) => format!("<{} name=\"{name}\">", n.tag_name().name()),
        None => format!("<{}>", n.tag_name().name()),
    }
}

struct Ctx<'a, 'i> {
    file: String,
    doc: &'a roxmltree::Document<'i>,
}

impl Ctx<'_, '_> {
    fn err(&self, n: roxmltree::Node, what: impl std::fmt::Display) -> Error {
        Error::input(format!(
            "{}:{}: {}: {what}",
            self.file,
            line_of(self.doc, n),
            label(n)
        ))
    }

    fn attr<'a>(&self, n: roxmltree::Node<'a, '_>, a: &str) -> Result<&'a str> {
        n.attribute(a)
            .ok_or_else(|| self.err(n, format!("missing attribute `{a}`")))
    }

    fn num(&self, n: roxmltree::Node, a: &str) -> Result<f64> {
        let s = self.attr(n, a)?;
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(n, format!("`{a}` = \"{s}\" is not a finite number")))
    }

    fn vec3(&self, n: roxmltree::Node, a: &str, default: DVec3) -> Result<DVec3> {
        let Some(s) = n.attribute(a) else {
            return Ok(default);
        };
        let v: Vec<Option<f64>> = s
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        match v.as_slice() {
            [Some(x), Some(y), Some(z)] => Ok(DVec3::new(*x, *y, *z)),
            _ => Err(self.err(n, format!("`{a}` = \"{s}\" must be three finite numbers"))),
        }
    }

    /// `<origin xyz rpy>` child of `n` (identity when absent), translation in mm.
    fn origin(&self, n: roxmltree::Node) -> Result<DIso> {
        let Some(o) = child(n, "origin") else {
            return Ok(DIso::IDENTITY);
        };
        let xyz = self.vec3(o, "xyz", DVec3::ZERO)? * MM_PER_M;
        let rpy = self.vec3(o, "rpy", DVec3::ZERO)?;
        Ok(DIso::from_mat3_translation(rpy_matrix(rpy), xyz))
    }
}

/// URDF fixed-axis roll–pitch–yaw [rad]: `R = R_z(yaw)·R_y(pitch)·R_x(roll)`.
pub fn rpy_matrix(rpy: DVec3) -> DMat3 {
    if rpy == DVec3::ZERO {
        return DMat3::IDENTITY; // exact, so axis-aligned robots keep exact coordinates
    }
    DMat3::from_rotation_z(rpy.z) * DMat3::from_rotation_y(rpy.y) * DMat3::from_rotation_x(rpy.x)
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.has_tag_name(tag))
}

fn elements<'a, 'i>(
    n: roxmltree::Node<'a, 'i>,
    tag: &'static str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> {
    n.children()
        .filter(move |c| c.is_element() && c.has_tag_name(tag))
}

impl Urdf {
    /// Read (through [`crate::input::read_text`]) and check a URDF file; also returns its
    /// text, which the scene hashes.
    pub fn load(path: &Path) -> Result<(Urdf, String)> {
        let text = crate::input::read_text(path, crate::input::Kind::Urdf)?;
        Ok((Urdf::parse(path, &text)?, text))
    }

    /// Parse URDF text; `path` names the file in messages.
    pub fn parse(path: &Path, text: &str) -> Result<Urdf> {
        let file = crate::term::shown(&path).to_string();
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            // An undeclared `xacro:` prefix is the usual way a xacro file fails as XML.
            let hint = if text.contains("xacro") {
                format!("; it looks like xacro, not URDF: {}", xacro_advice(path))
            } else {
                String::new()
            };
            Error::input(format!("{file}: not a valid URDF (XML): {e}{hint}"))
        })?;
        let cx = Ctx { file, doc: &doc };
        let root = doc.root_element();
        if !root.has_tag_name("robot") {
            return Err(cx.err(root, "the root element must be <robot>"));
        }
        reject_xacro(&cx, path)?;
        let mut links: Vec<Link> = Vec::new();
        for l in elements(root, "link") {
            let name = cx.attr(l, "name")?.to_string();
            if links.iter().any(|o| o.name == name) {
                return Err(cx.err(l, "duplicate link name"));
            }
            let mut collisions = Vec::new();
            for c in elements(l, "collision") {
                let origin = cx.origin(c)?;
                let g = child(c, "geometry").ok_or_else(|| {
                    cx.err(c, format!("link `{name}`: <collision> without <geometry>"))
                })?;
                let shapes: Vec<_> = g.children().filter(|n| n.is_element()).collect();
                let [s] = shapes.as_slice() else {
                    return Err(cx.err(
                        g,
                        format!("link `{name}`: <geometry> needs exactly one of <mesh>, <box>, <cylinder>, <sphere>"),
                    ));
                };
                let positive = |n: roxmltree::Node, a: &str| -> Result<f64> {
                    let v = cx.num(n, a)?;
                    if v > 0.0 {
                        Ok(v * MM_PER_M)
                    } else {
                        Err(cx.err(n, format!("link `{name}`: `{a}` = {v} must be > 0")))
                    }
                };
                let geometry = match s.tag_name().name() {
                    "mesh" => {
                        // A negative component mirrors the mesh (ROS and pinocchio accept it:
                        // example-robot-data's Talos and Tiago mirror left arms to right ones);
                        // a zero one would flatten it.
                        let scale = cx.vec3(*s, "scale", DVec3::ONE)?;
                        if scale.abs().min_element() == 0.0 {
                            return Err(cx.err(
                                *s,
                                format!(
                                    "link `{name}`: `scale` = \"{}\" has a zero component",
                                    s.attribute("scale").unwrap_or_default()
                                ),
                            ));
                        }
                        Geometry::Mesh {
                            filename: cx.attr(*s, "filename")?.to_string(),
                            // Scale first: 0.001 × 1000 is exactly 1, so meshes in mm stay exact.
                            scale_mm: scale * MM_PER_M,
                        }
                    }
                    "box" => {
                        let size = cx.vec3(*s, "size", DVec3::NAN)?;
                        if size.is_nan() {
                            return Err(cx.err(*s, "missing attribute `size`"));
                        }
                        if size.min_element() <= 0.0 {
                            return Err(cx.err(
                                *s,
                                format!("link `{name}`: `size` components must be > 0"),
                            ));
                        }
                        Geometry::Shape(Primitive::Box {
                            size: size * MM_PER_M,
                        })
                    }
                    "cylinder" => Geometry::Shape(Primitive::Cylinder {
                        radius: positive(*s, "radius")?,
                        length: positive(*s, "length")?,
                    }),
                    "sphere" => Geometry::Shape(Primitive::Sphere {
                        radius: positive(*s, "radius")?,
                    }),
                    other => {
                        return Err(cx.err(
                            *s,
                            format!("link `{name}`: unsupported geometry <{other}> (use mesh, box, cylinder or sphere)"),
                        ))
                    }
                };
                collisions.push(Collision {
                    line: line_of(&doc, c),
                    origin,
                    geometry,
                });
            }
            links.push(Link {
                name,
                line: line_of(&doc, l),
                collisions,
            });
        }
        if links.is_empty() {
            return Err(cx.err(root, "no <link>"));
        }
        let link_index = |n: roxmltree::Node, tag: &str| -> Result<usize> {
            let e =
                child(n, tag).ok_or_else(|| cx.err(n, format!("missing <{tag} link=\"…\">")))?;
            let l = cx.attr(e, "link")?;
            links
                .iter()
                .position(|o| o.name == l)
                .ok_or_else(|| cx.err(n, format!("unknown {tag} link `{l}`")))
        };
        let mut joints: Vec<UrdfJoint> = Vec::new();
        for j in elements(root, "joint") {
            let name = cx.attr(j, "name")?.to_string();
            if joints.iter().any(|o| o.name == name) {
                return Err(cx.err(j, "duplicate joint name"));
            }
            let kind = match cx.attr(j, "type")? {
                "revolute" => JointKind::Revolute,
                "continuous" => JointKind::Continuous,
                "prismatic" => JointKind::Prismatic,
                "fixed" => JointKind::Fixed,
                "floating" => JointKind::Floating,
                "planar" => JointKind::Planar,
                "spherical" => JointKind::Spherical,
                t => return Err(cx.err(j, format!("unknown joint type `{t}` (revolute, continuous, prismatic, fixed, floating, planar, spherical)"))),
            };
            let (parent, child_link) = (link_index(j, "parent")?, link_index(j, "child")?);
            if parent == child_link {
                return Err(cx.err(j, "parent and child are the same link"));
            }
            if let Some(o) = joints.iter().find(|o| o.child == child_link) {
                return Err(cx.err(
                    j,
                    format!(
                        "link `{}` is already the child of joint `{}` (a URDF is a tree)",
                        links[child_link].name, o.name
                    ),
                ));
            }
            let origin = cx.origin(j)?;
            let axis = match child(j, "axis") {
                Some(a) => cx.vec3(a, "xyz", DVec3::X)?,
                None => DVec3::X,
            };
            let movable = matches!(
                kind,
                JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic
            );
            if movable && axis.length() < 1e-12 {
                return Err(cx.err(j, "<axis xyz> is the zero vector"));
            }
            let mimic = match child(j, "mimic") {
                Some(m) if movable => {
                    let get = |a: &str, d: f64| match m.attribute(a) {
                        None => Ok(d),
                        Some(_) => cx.num(m, a),
                    };
                    Some((
                        cx.attr(m, "joint")?.to_string(),
                        get("multiplier", 1.0)?,
                        get("offset", 0.0)?,
                    ))
                }
                _ => None,
            };
            let limit = match child(j, "limit") {
                Some(l) if matches!(kind, JointKind::Revolute | JointKind::Prismatic) => {
                    let unit = if kind == JointKind::Revolute {
                        1f64.to_degrees()
                    } else {
                        MM_PER_M
                    };
                    // URDF: absent lower/upper are 0.
                    let get = |a: &str| match l.attribute(a) {
                        None => Ok(0.0),
                        Some(_) => cx.num(l, a),
                    };
                    let (lo, hi) = (get("lower")? * unit, get("upper")? * unit);
                    if lo > hi {
                        return Err(cx.err(l, format!("lower > upper in joint `{name}`")));
                    }
                    Some((lo, hi))
                }
                _ => None,
            };
            if matches!(kind, JointKind::Revolute | JointKind::Prismatic) && limit.is_none() {
                return Err(cx.err(
                    j,
                    format!("a {} joint needs <limit lower upper>", kind.name()),
                ));
            }
            joints.push(UrdfJoint {
                name,
                line: line_of(&doc, j),
                kind,
                parent,
                child: child_link,
                origin,
                axis: if movable { axis.normalize() } else { axis },
                limit,
                mimic,
            });
        }
        // One root, every link reachable from it: with one parent per child that is a tree.
        let roots: Vec<&str> = (0..links.len())
            .filter(|&l| !joints.iter().any(|j| j.child == l))
            .map(|l| links[l].name.as_str())
            .collect();
        if roots.len() != 1 {
            return Err(cx.err(
                root,
                format!(
                    "needs exactly one root link (one that is no joint's child), found {}: {}",
                    roots.len(),
                    roots.join(", ")
                ),
            ));
        }
        let u = Urdf {
            path: path.to_path_buf(),
            links,
            joints,
        };
        let order = u.topological();
        // With one root and one parent joint per child, an unreachable link sits on a cycle.
        if order.len() != u.joints.len() {
            return Err(cx.err(root, "the joints form a cycle"));
        }
        Ok(u)
    }

    /// The root link (no parent joint).
    pub fn root(&self) -> usize {
        (0..self.links.len())
            .find(|&l| !self.joints.iter().any(|j| j.child == l))
            .unwrap_or(0)
    }

    /// The joint whose child is link `l`.
    pub fn parent_joint(&self, l: usize) -> Option<usize> {
        self.joints.iter().position(|j| j.child == l)
    }

    /// Joints in an order where every joint comes after the joint of its parent link
    /// (breadth first from the root); shorter than `joints` when some joints form a cycle.
    pub fn topological(&self) -> Vec<usize> {
        let mut seen = vec![false; self.links.len()];
        let mut queue = vec![self.root()];
        seen[self.root()] = true;
        let mut out = Vec::new();
        let mut k = 0;
        while k < queue.len() {
            let l = queue[k];
            k += 1;
            for (ji, j) in self.joints.iter().enumerate() {
                if j.parent == l && !seen[j.child] {
                    seen[j.child] = true;
                    queue.push(j.child);
                    out.push(ji);
                }
            }
        }
        out
    }

    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

/// `xacro FILE > FILE.urdf`, for messages about unexpanded xacro.
fn xacro_advice(path: &Path) -> String {
    let f = crate::term::shown(&path);
    format!(
        "expand it first with `xacro {f} > {f}.urdf` (ROS's xacro) and name that file in `urdf`"
    )
}

/// Refuse unexpanded xacro: a `$(…)` or `${…}` in any attribute, or an element of the xacro
/// namespace. Without this, `xyz="$(optenv IMU_XYZ 0.19 0 0.149)"` would read as a malformed
/// vector, and the message would not say what to do.
fn reject_xacro(cx: &Ctx, path: &Path) -> Result<()> {
    for n in cx.doc.descendants().filter(|n| n.is_element()) {
        if n.tag_name()
            .namespace()
            .is_some_and(|ns| ns.contains("xacro"))
        {
            return Err(cx.err(
                n,
                format!(
                    "a xacro element (<xacro:{}>): this file is xacro, not URDF; {}",
                    n.tag_name().name(),
                    xacro_advice(path)
                ),
            ));
        }
        for a in n.attributes() {
            if a.value().contains("$(") || a.value().contains("${") {
                return Err(cx.err(
                    n,
                    format!(
                        "`{}` = \"{}\" is a xacro expression: this file is xacro, not URDF; {}",
                        a.name(),
                        a.value(),
                        xacro_advice(path)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The link pairs of an SRDF's `<disable_collisions link1 link2/>` in `text`, checked
/// against `urdf`; `path` names the file in messages.
pub fn parse_srdf(path: &Path, text: &str, urdf: &Urdf) -> Result<Vec<(usize, usize)>> {
    let file = crate::term::shown(&path).to_string();
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| Error::input(format!("{file}: not a valid SRDF (XML): {e}")))?;
    let cx = Ctx { file, doc: &doc };
    let mut out = Vec::new();
    for d in doc
        .descendants()
        .filter(|n| n.is_element() && n.has_tag_name("disable_collisions"))
    {
        let find = |a: &str| -> Result<usize> {
            let l = cx.attr(d, a)?;
            urdf.link(l).ok_or_else(|| {
                cx.err(
                    d,
                    format!(
                        "`{a}` = `{l}` is not a link of {}",
                        crate::term::shown(&urdf.path)
                    ),
                )
            })
        };
        let (a, b) = (find("link1")?, find("link2")?);
        out.push((a.min(b), a.max(b)));
    }
    Ok(out)
}
