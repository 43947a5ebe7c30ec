// Stage `cull` (issue 10), the first of a pair table tile's two stages: prove configurations
// free by bounds and compact the others (the survivors) into the `work` list for stage
// `pair_query`. Uniform work, no traversal: one invocation per (row ia, B-block j of
// CULL_BLOCK columns ib). CPU twin: `src/gpu/twin_cull.rs`. Needs `common.wgsl` prepended.
//
// Bounds, cheapest first, as the `cpu` backend (`src/build/cpu.rs`, `eval_pair`), on the
// same f32 world points composed on the CPU (`pack::PairPlan::cull`):
// 1. the whole block: A's root sphere against the ball holding B's root spheres over the
//    block (its representative centre plus the block's spread), then A's capsule against
//    the representative capsule inflated by the block's spread (every point of a block
//    pose's segment lies within the spread of the representative segment's point with the
//    same parameter, so the segment distance drops by at most the spread);
// 2. the same per sub-block of CULL_SUB columns of a block not culled whole;
// 3. per configuration of a sub-block not culled whole: root spheres, then capsules.
// A survivor is appended with one atomicAdd; the list's order does not matter.

@group(0) @binding(0) var<uniform> P: PairParams;
// Per pose of A then B: [root centre, root radius], [capsule p0], [capsule p1] (world, f32);
// then per B-block: [centre, root radius + spread], [p0, capsule spread], [p1], followed by the
// same three for each of its CULL_BLOCK / CULL_SUB sub-blocks.
@group(0) @binding(1) var<storage, read> cull: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> work: array<atomic<u32>>;

// Entry `a` of A against entry `b` of B (a pose, or a B-block whose `w`s carry its root
// radius plus spread and its capsule spread; 0 for a pose's capsule).
fn far(a: u32, b: u32) -> bool {
    let wa = cull[a];
    let wb = cull[b];
    let qb = cull[b + 1u];
    // `||` short-circuits: the capsule bound only where the spheres overlap.
    return sphere_lower_bound(wa.xyz, wa.w, wb.xyz, wb.w) > P.reach
        || capsule_lower_bound(cull[a + 1u].xyz, cull[a + 2u].xyz, P.cap_a.radius,
        qb.xyz, cull[b + 2u].xyz, P.cap_b.radius + qb.w) > P.reach;
}

@compute @workgroup_size(64)
fn cull_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let inv = gid.x + gid.y * P.row_pitch;
    let row = P.row0 + inv / P.blocks;
    let j = inv % P.blocks;
    let first = row * P.nb;
    // This invocation's configurations k, clipped to the tile [start, start + len).
    let lo = max(P.start, first + j * CULL_BLOCK);
    let hi = min(P.start + P.len, first + min((j + 1u) * CULL_BLOCK, P.nb));
    if row < P.na && lo < hi {
        let a = 3u * row;
        let blk = 3u * (P.na + P.nb) + 3u * (1u + CULL_BLOCK / CULL_SUB) * j;
        let whole = far(a, blk);
        if P.debug != 0u {
            atomicAdd(&work[STAT_BLOCKS], 1u);
            if whole {
                atomicAdd(&work[STAT_BLOCKS_CULLED], 1u);
            }
        }
        if !whole {
            // At most CULL_BLOCK / CULL_SUB + CULL_BLOCK iterations in all: far below Mesa's
            // loop limit (docs/gpu.md).
            for (var sub = 0u; sub < CULL_BLOCK / CULL_SUB; sub++) {
                let s0 = max(lo, first + j * CULL_BLOCK + sub * CULL_SUB);
                let s1 = min(hi, first + j * CULL_BLOCK + (sub + 1u) * CULL_SUB);
                if s0 < s1 && !far(a, blk + 3u * (1u + sub)) {
                    for (var k = s0; k < s1; k++) {
                        if !far(a, 3u * (P.na + k - first)) {
                            let slot = atomicAdd(&work[STAT_SURVIVORS], 1u);
                            if slot + STATS_WORDS < arrayLength(&work) {
                                atomicStore(&work[STATS_WORDS + slot], k - P.start);
                            }
                        }
                    }
                }
            }
        }
    }
}
