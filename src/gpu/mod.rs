//! GPU backend (issue 3): WGSL compute kernels through wgpu, bit-compatible with the `cpu`
//! backend outside the ±`BAND_MM` band around δ.
//!
//! Pipeline: `context` (device setup, built once) → `pack` (trees, pair decomposition, chain
//! poses and the bounds' world points, shared with the CPU) → per pair table the block stage
//! (`engine::block::bound_survivors` on the CPU: whole blocks settled by bounds, the
//! survivors listed) and, per batch of survivors, `shaders/pair_query.wgsl` (one traversal
//! per survivor; CPU twin `twin_pair_query`), hosted by `pair_query` → `build` (pair tables,
//! folded on the CPU by `engine::finish`). `bench` times it against the `cpu` backend, stage
//! by stage.

pub mod bench;
pub mod build;
pub mod context;
pub mod pack;
pub mod pair_query;
pub mod structs;
pub mod twin_pair_query;

pub use build::build_gpu;
pub use context::{GpuContext, Require};

/// Sphere-tree leaf size of the GPU trees. Keep in sync with `LEAF_SIZE` in
/// `shaders/common.wgsl` (checked by `tests/gpu_shaders.rs`). Smaller than the CPU's: the
/// kernels loop over leaves with fixed trip counts, and lavapipe (Mesa 22.3) miscompiles the
/// traversal with 16-point leaves (docs/gpu.md).
pub const GPU_LEAF_SIZE: usize = 8;
