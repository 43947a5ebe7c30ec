//! The one place that names the math crate (parry's habit).

/// Rigid transform with f32 rotation matrix and translation.
pub use glam::Affine3A as Iso;
pub use glam::{Mat3, Quat, Vec3, Vec3A};
