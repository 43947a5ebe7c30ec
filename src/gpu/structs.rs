//! `#[repr(C)]` Pod structs shared with WGSL: only 32-bit scalars, explicit padding. Each says
//! which WGSL struct it mirrors; the WGSL side says which Rust struct. `Node` and `Capsule`
//! live with their builders (`engine::sphere_tree`, `engine::capsule`) and are uploaded as is.

use bytemuck::{Pod, Zeroable};

use crate::engine::capsule::Capsule;
use crate::math::Iso;

/// An affine map as its four columns (x, y, z axes, translation), w unused.
/// Keep in sync with `struct Pose` in `shaders/common.wgsl` (64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPose {
    pub x: [f32; 4],
    pub y: [f32; 4],
    pub z: [f32; 4],
    pub t: [f32; 4],
}

impl GpuPose {
    pub fn from_iso(t: &Iso) -> GpuPose {
        let c = |v: glam::Vec3A| [v.x, v.y, v.z, 0.0];
        GpuPose {
            x: c(t.matrix3.x_axis),
            y: c(t.matrix3.y_axis),
            z: c(t.matrix3.z_axis),
            t: c(t.translation),
        }
    }

    pub fn to_iso(&self) -> Iso {
        let v = |a: [f32; 4]| glam::Vec3A::new(a[0], a[1], a[2]);
        Iso {
            matrix3: glam::Mat3A::from_cols(v(self.x), v(self.y), v(self.z)),
            translation: v(self.t),
        }
    }
}

/// Uniform parameters of one `pair_query` dispatch (one tile of one pair table).
/// Keep in sync with `struct PairParams` in `shaders/common.wgsl` (160 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PairParams {
    /// Configurations of chain A (rows) and chain B (columns).
    pub na: u32,
    pub nb: u32,
    /// First pair-table configuration `ia * nb + ib` of the tile, and the tile's length.
    pub start: u32,
    pub len: u32,
    /// Body A's first node / point in the scene-wide `nodes` / `points` buffers; same for B.
    pub node_a: u32,
    pub point_a: u32,
    pub node_b: u32,
    pub point_b: u32,
    /// The batch's pose window (`pair_query::batches`): the slot in `poses` of chain A's
    /// pose `ia0` and of chain B's inverse pose `ib0`; the kernel reads A's pose `ia` at
    /// `pose_a + ia − ia0`. A plan's own params describe its whole host list (`ia0 = ib0 = 0`).
    pub pose_a: u32,
    pub pose_b_inv: u32,
    pub ia0: u32,
    /// Invocations per dispatch row (`groups_x * WORKGROUP`), for 2-D dispatch.
    pub row_pitch: u32,
    /// Collision threshold [mm].
    pub thr: f32,
    /// Stored clearances saturate here [mm].
    pub cap: f32,
    /// Cull radius: beyond it the pair is free and saturated.
    pub reach: f32,
    /// Bound of the min-distance search: `max(cap, thr + 2 · BAND_MM)`.
    pub query_cap: f32,
    pub cap_a: Capsule,
    pub cap_b: Capsule,
    /// 1: count traversal steps and the stack high-water mark into the stats words.
    pub debug: u32,
    /// See `ia0`.
    pub ib0: u32,
    /// Unused (was the former stage `cull`'s); the struct keeps its size.
    pub _unused: u32,
    /// Stage `pair_query`: 1 when lanes may have traversals saved by the previous round to
    /// resume first. Queue item `q` is survivor `q`; the queue's counter runs on over a tile's
    /// rounds.
    pub resume: u32,
    /// Node-pair steps one lane runs in one dispatch, at most (at least 1): a traversal still
    /// in flight then is saved to the lane's slot and resumed by the next round (issue 20).
    pub budget: u32,
    pub _pad: [u32; 3],
}

/// Invocations per workgroup; keep in sync with `@workgroup_size` in `shaders/pair_query.wgsl`.
pub const WORKGROUP: u32 = 64;
/// u32 stats words at the head of the `work` buffer; keep in sync with `STATS_WORDS` in
/// `common.wgsl`.
pub const STATS_WORDS: usize = 12;
/// Survivor entries hold the configuration relative to the batch's first in their low 24 bits
/// and the code in the top 4 (`common.wgsl`: `LOCAL_MASK`, `CODE_SHIFT`): a batch spans at
/// most 2²⁴ configurations.
pub const LOCAL_BITS: u32 = 24;
pub const CODE_SHIFT: u32 = 28;
/// u32 words of one lane's save slot in stage `pair_query` (`SLOT_WORDS` in
/// `shaders/pair_query.wgsl`): an 8-word header and the traversal stack, up to three words an
/// entry (two node indices; min-distance mode adds the entry's lower bound).
pub const SLOT_WORDS: usize = 8 + 3 * crate::engine::query::STACK;

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sizes_match_wgsl() {
        assert_eq!(std::mem::size_of::<GpuPose>(), 64);
        assert_eq!(std::mem::size_of::<PairParams>(), 160);
        assert_eq!(std::mem::size_of::<Capsule>(), 32);
        assert_eq!(std::mem::size_of::<crate::engine::sphere_tree::Node>(), 32);
    }

    #[test]
    fn pose_round_trips() {
        let t = Iso::from_rotation_y(0.3) * Iso::from_translation(glam::Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(GpuPose::from_iso(&t).to_iso(), t);
    }
}
