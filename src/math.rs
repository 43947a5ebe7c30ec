//! The one place that names the math crate (parry's habit).

/// Rigid transform, f32 (fast paths).
pub use glam::Affine3A as Iso;
pub use glam::{DAffine3, DMat3, DVec3, Mat3, Quat, Vec3, Vec3A};
/// Rigid transform, f64 (the reference backend).
pub type DIso = DAffine3;
