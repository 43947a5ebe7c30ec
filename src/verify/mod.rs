//! Verification against the true surfaces (contract §8; thesis §2.1.2, the "second method"
//! the thesis ran in ADAMS on ~1 % of the configurations).
//!
//! The bits of a `.cspace` are exact over the *sample points*. Here the same scene is checked
//! against its *surfaces* (the meshes before sampling, [`surface`]): at random grid
//! configurations ([`sample`]), and along the straight-line motion between the rows of a path
//! by conservative advancement ([`path`], [`plot`]).

pub mod path;
pub mod plot;
pub mod sample;
pub mod surface;

use std::path::Path;

use serde::Deserialize;

use crate::cspace::Header;
use crate::engine::capsule::{self, Capsule};
use crate::engine::certify;
use crate::error::{Error, Result};
use crate::math::{DIso, Iso};
use crate::scene::{mesh, sample as scene_sample, Scene};
use surface::{Kind, Surface};

/// Floating-point slack [mm] of the build's f32 sample points against these f64 surfaces: the
/// band inside which backends may disagree (contract §3).
pub const TOL_MM: f64 = crate::engine::query::BAND_MM as f64;

/// A scene's bodies as surfaces, with what the checks need per body and per pair.
pub struct Model {
    pub scene: Scene,
    pub surfaces: Vec<Surface>,
    /// Capsule around each surface (mesh vertices or points), for the pair cull.
    capsules: Vec<Capsule>,
    /// Per body, `(joint, reach)`: every surface point lies within `reach` of that joint's
    /// pivot in every pose (certify.rs's bound over the samples, plus the covering radius).
    reaches: Vec<Vec<(usize, f64)>>,
}

#[derive(Deserialize)]
struct BodyEntry {
    name: String,
    mesh: Option<String>,
    translate: Option<[f64; 3]>,
}

#[derive(Deserialize)]
struct SceneBodies {
    #[serde(default)]
    body: Vec<BodyEntry>,
}

impl Model {
    /// Surfaces of every body of `scene`: a body declared with `mesh =` gets that mesh's
    /// triangles (after `translate`, exactly as the loader adds it before sampling); any other
    /// body (a point cloud, or one a scene extension made) is its own points.
    pub fn new(scene: &Scene) -> Result<Model> {
        let f = crate::term::shown(&scene.path).to_string();
        let text = crate::input::read_text(&scene.path, crate::input::Kind::Scene)?;
        let raw: SceneBodies = toml::from_str(&text)
            .map_err(|e| Error::input(format!("{f}: {}", e.to_string().trim_end())))?;
        let dir = scene.path.parent().unwrap_or(Path::new("."));
        let cover = scene
            .point_spacing
            .map_or(0.0, |d| scene_sample::covering_radius(d) as f64);
        let mut surfaces = Vec::with_capacity(scene.bodies.len());
        let mut capsules = Vec::with_capacity(scene.bodies.len());
        let mut reaches = Vec::with_capacity(scene.bodies.len());
        for (b, body) in scene.bodies.iter().enumerate() {
            let entry = raw.body.iter().find(|e| e.name == body.name);
            let s = match entry.and_then(|e| e.mesh.as_ref().map(|m| (e, m))) {
                Some((e, m)) => {
                    let tris = mesh::load_mesh(&dir.join(m))?;
                    crate::resources::check_memory(
                        &format!(
                            "{f}: body `{}`: a surface of {} triangles",
                            body.name,
                            tris.len()
                        ),
                        crate::resources::estimate(tris.len() as u64, 200.0, 0),
                    )?;
                    let t = e.translate.unwrap_or([0.0; 3]);
                    let t = crate::math::Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32);
                    let tris: Vec<_> = tris.into_iter().map(|t3| t3.map(|v| v + t)).collect();
                    Surface::from_triangles(&tris)
                }
                None => Surface::from_points(&body.points),
            };
            capsules.push(Capsule::fit(&s.vertices()));
            let r = if s.kind == Kind::Mesh { cover } else { 0.0 };
            reaches.push(
                certify::reaches(scene, b)
                    .into_iter()
                    .map(|(j, x)| (j, x + r))
                    .collect(),
            );
            surfaces.push(s);
        }
        Ok(Model {
            scene: scene.clone(),
            surfaces,
            capsules,
            reaches,
        })
    }

    /// The scene, or its `[[cspace]]` group, whose axes are the file's (by name, in order);
    /// refuses a file built from another scene (`scene_sha256`).
    pub fn scene_for_file(scene: &Scene, header: &Header, file: &Path) -> Result<Scene> {
        if header.scene_sha256 != scene.sha256 {
            return Err(Error::input(format!(
                "{}: scene_sha256 {} is not that of {} ({}): the file was built from another scene",
                crate::term::shown(&file),
                if header.scene_sha256.is_empty() {
                    "(missing)"
                } else {
                    &header.scene_sha256
                },
                crate::term::shown(&scene.path),
                scene.sha256
            )));
        }
        let names: Vec<&str> = header.axes.iter().map(|a| a.name.as_str()).collect();
        let s = Self::scene_for_axes(scene, &names)
            .map_err(|e| e.context(crate::term::shown(&file)))?;
        for (a, j) in header.axes.iter().zip(&s.joints) {
            if a != &j.axis {
                return Err(Error::input(format!(
                    "{}: axis `{}` ({:?}) differs from the scene's ({:?})",
                    crate::term::shown(&file),
                    a.name,
                    a,
                    j.axis
                )));
            }
        }
        Ok(s)
    }

    /// The scene, or its `[[cspace]]` group, whose joints are exactly `names` (in order).
    pub fn scene_for_axes(scene: &Scene, names: &[&str]) -> Result<Scene> {
        let of = |s: &Scene| s.joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>();
        if of(scene) == names {
            return Ok(scene.clone());
        }
        scene
            .groups
            .iter()
            .map(|g| scene.group_scene(g))
            .find(|s| of(s) == names)
            .ok_or_else(|| {
                Error::input(format!(
                    "axes {names:?} are neither the joints of {} ({:?}) nor those of one of its [[cspace]] groups",
                    crate::term::shown(&scene.path),
                    of(scene)
                ))
            })
    }

    /// Pose of every body at joint angles `deg` (one per scene joint), f64:
    /// `R_1(θ_1) ∘ … ∘ R_k(θ_k)` (contract §1).
    pub fn poses(&self, deg: &[f64]) -> Vec<DIso> {
        let rot: Vec<DIso> = self
            .scene
            .joints
            .iter()
            .zip(deg)
            .map(|(j, &a)| j.rotation_f64(a))
            .collect();
        (0..self.scene.bodies.len())
            .map(|b| {
                self.scene
                    .chain(b)
                    .iter()
                    .fold(DIso::IDENTITY, |t, &j| t * rot[j])
            })
            .collect()
    }

    /// Lower bound on the distance of pair `(a, b)` from their capsules [mm] (never above the
    /// true distance: the capsules hold every vertex, hence every triangle).
    pub fn capsule_bound(&self, a: usize, b: usize, poses: &[DIso]) -> f64 {
        let f = |t: &DIso| Iso::from_mat3_translation(t.matrix3.as_mat3(), t.translation.as_vec3());
        let (ca, cb) = (&self.capsules[a], &self.capsules[b]);
        capsule::lower_bound(
            ca.transformed(&f(&poses[a])),
            ca.radius,
            cb.transformed(&f(&poses[b])),
            cb.radius,
        ) as f64
    }

    /// Exact surface distance of pair `(a, b)` [mm], or `limit` when it is at least `limit`.
    pub fn distance(&self, a: usize, b: usize, poses: &[DIso], limit: f64) -> f64 {
        let t = poses[b].inverse() * poses[a];
        surface::distance(&self.surfaces[a], &self.surfaces[b], &t, limit)
    }

    /// Smallest surface distance over the checked pairs, capped at `limit`, and the pair.
    pub fn min_distance(&self, poses: &[DIso], limit: f64) -> (f64, Option<(usize, usize)>) {
        let mut best = limit;
        let mut pair = None;
        for &(a, b) in &self.scene.pairs {
            if self.capsule_bound(a, b, poses) >= best {
                continue;
            }
            let d = self.distance(a, b, poses, best);
            if d < best {
                best = d;
                pair = Some((a, b));
            }
        }
        (best, pair)
    }

    /// Largest displacement [mm] of any surface point of body `b` when the joints move by
    /// `dtheta` [deg] (certify.rs's reach bound: turning `J_i` by φ moves a point by at most
    /// `reach_i·φ`).
    pub fn displacement_bound(&self, b: usize, dtheta: &[f64]) -> f64 {
        self.reaches[b]
            .iter()
            .map(|&(j, r)| r * dtheta[j].abs().to_radians())
            .sum()
    }

    /// Names of a pair.
    pub fn pair_names(&self, a: usize, b: usize) -> [String; 2] {
        [
            self.scene.bodies[a].name.clone(),
            self.scene.bodies[b].name.clone(),
        ]
    }
}

/// √3/2·d_m: surfaces closer than `δ − this` always have a sample pair within δ (contract §1).
pub fn sampling_gap(point_spacing: Option<f64>) -> f64 {
    point_spacing.map_or(0.0, |d| 3f64.sqrt() / 2.0 * d)
}
