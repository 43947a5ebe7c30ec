// Shared structs and helpers of the confmap compute kernels. Prepended to every stage by the
// host (`src/gpu/context.rs`, `shader_source`); validated on its own and with each stage by
// `tests/gpu_shaders.rs`.

// Keep in sync with `Node` in src/build/sphere_tree.rs (32 bytes).
// Internal node: count == 0, left child = index + 1, right child = right_or_first.
// Leaf: points right_or_first .. right_or_first + count of its body.
struct Node {
    center: vec3<f32>,
    radius: f32,
    right_or_first: u32,
    count: u32,
    half_xy: u32,       // the node box's half extents as f16 rounded up (gpu::pack::half_words)
    half_z: u32,
}

// Keep in sync with `Capsule` in src/build/capsule.rs (32 bytes).
struct Capsule {
    p0: vec3<f32>,
    radius: f32,
    p1: vec3<f32>,
    pad: f32,
}

// Keep in sync with `GpuPose` in src/gpu/structs.rs (64 bytes): the columns of an affine
// map (glam `Affine3A`: x, y, z axes and translation; w components unused).
struct Pose {
    x: vec4<f32>,
    y: vec4<f32>,
    z: vec4<f32>,
    t: vec4<f32>,
}

// Keep in sync with `PairParams` in src/gpu/structs.rs (160 bytes).
struct PairParams {
    na: u32,            // configurations of chain A (rows)
    nb: u32,            // configurations of chain B (columns)
    start: u32,         // first pair-table configuration (ia * nb + ib) of this tile
    len: u32,           // configurations in this tile
    node_a: u32,        // body A's first node in `nodes`
    point_a: u32,       // body A's first point in `points`
    node_b: u32,
    point_b: u32,
    pose_a: u32,        // slot in `poses` of chain A's pose `ia0` (the batch's window)
    pose_b_inv: u32,    // slot in `poses` of chain B's inverse pose `ib0`
    ia0: u32,           // first chain-A configuration of the batch's pose window
    row_pitch: u32,     // invocations per dispatch row (2-D dispatch): groups_x * 64
    thr: f32,           // collision threshold [mm]
    cap: f32,           // stored clearance saturates here [mm]
    reach: f32,         // cull radius: beyond it the pair is free (and saturated)
    query_cap: f32,     // min-distance search bound: max(cap, thr + 2 * BAND_MM)
    cap_a: Capsule,
    cap_b: Capsule,
    debug: u32,         // 1: count traversal steps and stack high-water into the stats words
    ib0: u32,           // first chain-B configuration of the batch's pose window
    unused1: u32,       // (was the former stage `cull`'s)
    resume: u32,        // stage `pair_query`: 1 when lanes may have saved traversals to resume
    budget: u32,        // stage `pair_query`: node-pair steps of one lane in one dispatch, at most
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Keep in sync with src/build/mod.rs (CODE_*) and src/build/query.rs (BAND_MM, STACK).
const CODE_COLLIDE: u32 = 1u;
const CODE_BAND: u32 = 2u;
const CODE_DEEP: u32 = 4u;
const BAND_MM: f32 = 1e-3;
const STACK: u32 = 96u;
// Keep in sync with `gpu::GPU_LEAF_SIZE` (tests/gpu_shaders.rs checks).
const LEAF_SIZE: u32 = 8u;
// The `work` buffer of a batch (keep in sync with `gpu::pair_query::Stats` and
// `gpu::structs`): STATS_WORDS stats words, then one entry per survivor of the block stage, its
// configuration relative to the batch's first (`start`) in the low 24 bits; stage `pair_query`
// adds the code at CODE_SHIFT.
// Stats: [0] survivors (always), [1] traversals that overflowed their stack (always: a
// fault); debug only: [2] stack high-water, [3] most node-pair steps of one traversal, [4] all
// steps, [5], [6] unused, [7] lane-steps: per 8-lane group,
// 8 × its busiest lane's steps (active-lane fraction = steps / lane-steps); always: [8] the
// queue's next item, [9] traversals cut short by the implementation (a fault: never on a
// conforming run), [10] traversals resumed, [11] traversals saved at a round's step budget
// (both over the batch's rounds: saved − resumed are in flight).
const STAT_SURVIVORS: u32 = 0u;
const STAT_OVERFLOW: u32 = 1u;
const STAT_STACK_HW: u32 = 2u;
const STAT_MAX_STEPS: u32 = 3u;
const STAT_STEPS: u32 = 4u;
const STAT_LANE_STEPS: u32 = 7u;
const STAT_NEXT: u32 = 8u;
const STAT_UNFINISHED: u32 = 9u;
const STAT_RESUMES: u32 = 10u;
const STAT_SAVES: u32 = 11u;
const STATS_WORDS: u32 = 12u;
const LOCAL_MASK: u32 = 0x00ffffffu;
const CODE_SHIFT: u32 = 28u;

fn pose_point(t: Pose, p: vec3<f32>) -> vec3<f32> {
    return t.x.xyz * p.x + t.y.xyz * p.y + t.z.xyz * p.z + t.t.xyz;
}

fn pose_vector(t: Pose, v: vec3<f32>) -> vec3<f32> {
    return t.x.xyz * v.x + t.y.xyz * v.y + t.z.xyz * v.z;
}

// b * a (apply a first), as glam's `Affine3A * Affine3A`.
fn pose_mul(b: Pose, a: Pose) -> Pose {
    var r: Pose;
    r.x = vec4<f32>(pose_vector(b, a.x.xyz), 0.0);
    r.y = vec4<f32>(pose_vector(b, a.y.xyz), 0.0);
    r.z = vec4<f32>(pose_vector(b, a.z.xyz), 0.0);
    r.t = vec4<f32>(pose_point(b, a.t.xyz), 0.0);
    return r;
}

// Ericson's closest-point parameters (s, t) in [0, 1]^2 of segments p1 + s*d1 and p2 + t*d2,
// r = p1 - p2 (Real-Time Collision Detection §5.1.9). Twin: `capsule::closest_params`. Any
// values in the square are safe for `seg_seg_lower_bound`; accurate ones make it tight.
fn closest_params(d1: vec3<f32>, d2: vec3<f32>, r: vec3<f32>) -> vec2<f32> {
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    let eps = 1e-12;
    var s = 0.0;
    var t = 0.0;
    if a <= eps && e <= eps {
        s = 0.0;
        t = 0.0;
    } else if a <= eps {
        t = clamp(f / e, 0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if e <= eps {
            s = clamp(-c / a, 0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let denom = a * e - b * b;
            var s0 = 0.0;
            if denom > eps * a * e {
                s0 = clamp((b * f - c * e) / denom, 0.0, 1.0);
            }
            var t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = clamp(-c / a, 0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = clamp((b - c) / a, 0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    return vec2<f32>(s, t);
}

// Keep in sync with `capsule::SEG_REL_SLACK`, `capsule::SEG_ABS_SLACK` (tests/gpu_shaders.rs).
const SEG_REL_SLACK: f32 = 1e-5;
const SEG_ABS_SLACK: f32 = 1e-6;

// A lower bound on the distance between segments p1q1 and p2q2 that holds in f32: for any v,
// |r + s d1 - t d2| >= (v.r + min(0, v.d1) - max(0, v.d2)) / |v| over the unit square, with v the
// separation at Ericson's parameters; the proof and the f32 error budget are at the twin,
// `capsule::seg_seg_lower_bound`.
fn seg_seg_lower_bound(p1: vec3<f32>, q1: vec3<f32>, p2: vec3<f32>, q2: vec3<f32>) -> f32 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let st = closest_params(d1, d2, r);
    let v = r + d1 * st.x - d2 * st.y;
    let n = length(v);
    let mag = length(r) + length(d1) + length(d2);
    var lb = -SEG_ABS_SLACK * mag;
    if n > 0.0 {
        let l = (dot(v, r) + min(dot(v, d1), 0.0) - max(dot(v, d2), 0.0)) / n;
        lb = l - SEG_REL_SLACK * abs(l) - SEG_ABS_SLACK * mag;
    }
    return lb;
}

// Twin: `capsule::lower_bound`.
fn capsule_lower_bound(a0: vec3<f32>, a1: vec3<f32>, ra: f32, b0: vec3<f32>, b1: vec3<f32>, rb: f32) -> f32 {
    let d = seg_seg_lower_bound(a0, a1, b0, b1);
    let moved = max(length(a0), length(a1)) + max(length(b0), length(b1));
    return d - SEG_ABS_SLACK * moved - 1e-3 - ra - rb;
}

// Twin: `capsule::sphere_lower_bound`.
fn sphere_lower_bound(ca: vec3<f32>, ra: f32, cb: vec3<f32>, rb: f32) -> f32 {
    let d = length(ca - cb);
    return d * (1.0 - SEG_ABS_SLACK) - SEG_ABS_SLACK * (length(ca) + length(cb)) - ra - rb;
}

// Twin: `query::pose_slack`.
fn pose_slack(ta: vec3<f32>, tb_inv: vec3<f32>) -> f32 {
    return SEG_ABS_SLACK * (length(ta) + length(tb_inv));
}
