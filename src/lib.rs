//! confmap: robot configuration spaces from point clouds (thesis ch. 2), path planning on them
//! (ch. 3), and End Damping collision avoidance for manually driven turrets (ch. 4).
//!
//! The module layout follows the pipeline:
//! `scene` (TOML, meshes, sampling, kinematics) → `engine` (reference | cpu | gpu) →
//! `cspace` (bitmap, `.cspace` file) → `plan` | `damp` | `export`.

pub mod bench;
pub mod cli;
pub mod cspace;
pub mod damp;
pub mod engine;
pub mod env;
pub mod error;
pub mod export;
pub mod fuzzing;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod input;
pub mod math;
pub mod matrix;
pub mod output;
pub mod plan;
pub mod progress;
pub mod render;
pub mod resources;
pub mod scene;
pub mod term;
pub mod verify;
pub mod view;

pub use error::{Error, Result};
