//! Forward kinematics (contract §1, thesis Eq. 2.9–2.12): a body carried by `J_k` with
//! ancestors `J_1 … J_{k−1}` moves as `p(θ) = R_1(θ_1) ∘ … ∘ R_k(θ_k)(p)`, the child rotation
//! applied first (Eq. 2.12: barrel elevation, then traverse with the hull).

use super::toml_types::JointToml;
use crate::cspace::axis::ANGLE_EPS;
use crate::cspace::Axis;
use crate::math::{DIso, DMat3, DVec3, Iso, Vec3};

/// A revolute joint: rotation about the line through `pivot` along `dir` (zero-pose world frame).
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    /// Unit direction.
    pub dir: DVec3,
    pub pivot: DVec3,
    /// The grid of this joint's C-space axis.
    pub axis: Axis,
}

impl Joint {
    pub(super) fn from_toml(j: &JointToml, parent: Option<usize>) -> Result<Joint, String> {
        use super::bounds::{direction3, unit_direction, vec3, MAX_ANGLE, MAX_AXIS_COUNT};
        let axis = direction3("axis", &j.axis)?;
        let pivot = vec3("pivot", &j.pivot)?;
        for (f, v) in [("min", j.min), ("max", j.max), ("step", j.step)] {
            if !v.is_finite() {
                return Err(format!(
                    "`{f}` = {} must be a finite number",
                    crate::term::num(v)
                ));
            }
            if v.abs() > MAX_ANGLE {
                return Err(format!(
                    "`{f}` = {} deg is beyond ±{MAX_ANGLE} deg",
                    crate::term::num(v)
                ));
            }
        }
        let dir = unit_direction(axis).ok_or("`axis` is the zero vector")?;
        if j.step <= 0.0 {
            return Err(format!("`step` = {} must be > 0", j.step));
        }
        if j.max < j.min {
            return Err(format!("`max` = {} is below `min` = {}", j.max, j.min));
        }
        let n = (j.max - j.min) / j.step;
        if n + 1.0 > MAX_AXIS_COUNT {
            return Err(format!(
                "(max − min) / step + 1 = {:.4e} grid values, more than {MAX_AXIS_COUNT:e} on one axis",
                n + 1.0
            ));
        }
        if (n - n.round()).abs() > 1e-6 {
            return Err(format!(
                "(max − min) / step = ({} − {}) / {} = {n} is not a whole number",
                j.max, j.min, j.step
            ));
        }
        let count = n.round() as usize + 1;
        if j.wrap && (j.max - j.min + j.step - 360.0).abs() > ANGLE_EPS {
            return Err(format!(
                "`wrap = true` needs max − min + step = 360, got {}",
                j.max - j.min + j.step
            ));
        }
        Ok(Joint {
            name: j.name.clone(),
            parent,
            dir,
            pivot: DVec3::from_array(pivot),
            axis: Axis {
                name: j.name.clone(),
                min: j.min,
                step: j.step,
                count,
                wrap: j.wrap,
            },
        })
    }

    /// Distance of `x` (zero-pose frame) to this joint's line [mm]: what a turn of the joint
    /// moves it by per radian, at most.
    pub fn line_distance(&self, x: DVec3) -> f64 {
        (x - self.pivot).cross(self.dir).length() / self.dir.length()
    }

    /// `R(θ)` about this joint's line, f64 (thesis Eq. 2.9–2.11 generalised to any axis).
    pub fn rotation_f64(&self, deg: f64) -> DIso {
        let r = DMat3::from_axis_angle(self.dir, deg.to_radians());
        DIso::from_mat3_translation(r, self.pivot - r * self.pivot)
    }

    /// `R(θ)`, f32.
    pub fn rotation(&self, deg: f64) -> Iso {
        let d = self.rotation_f64(deg);
        Iso::from_mat3_translation(d.matrix3.as_mat3(), d.translation.as_vec3())
    }

    /// Rotation table for every grid value of this joint, f64.
    pub fn table_f64(&self) -> Vec<DIso> {
        (0..self.axis.count)
            .map(|i| self.rotation_f64(self.axis.value(i)))
            .collect()
    }
}

/// Pose of a body carried by `chain` (root first) at grid indices `idx[k]` of `chain[k]`,
/// composed in f64 from per-joint tables: `R_1 ∘ … ∘ R_k`.
pub fn chain_pose_f64(
    tables: &[Vec<DIso>],
    chain: &[usize],
    idx_of: impl Fn(usize) -> usize,
) -> DIso {
    let mut t = DIso::IDENTITY;
    for &j in chain {
        t *= tables[j][idx_of(j)];
    }
    t
}

/// Apply a transform to f32 points in f64.
pub fn transform_points_f64(t: &DIso, pts: &[Vec3]) -> Vec<DVec3> {
    pts.iter()
        .map(|p| t.transform_point3(p.as_dvec3()))
        .collect()
}
