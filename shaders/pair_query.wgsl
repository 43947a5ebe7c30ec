// Stage `pair_query` (issue 10): persistent lanes take the survivors of the block stage
// (`engine::block::bound_survivors`, on the CPU) from a queue, one after another, so every
// lane traverses and none idles on a configuration the bounds settled or waits for the longest
// traversal of its SIMD group. The relative transform
// T = pb_inv[ib] * pa[ia] and the exact dual sphere-tree traversal of `src/build/query.rs`
// (thesis Eq. 2.16 over the sample points). CPU twin: `src/gpu/twin_pair_query.rs`. Needs
// `common.wgsl` prepended.
//
// Two entry points: `threshold_main` (occupancy only: codes) and `min_distance_main` (codes
// and f32 clearance). A survivor's code goes into the top bits of its own `work` entry, its
// clearance into `clearance[i]`: the host reads back only the survivors. In min-distance mode
// `clearance[i]` comes in holding the survivor's level (`engine::known`: what an earlier
// pair's table already bounds the clearance by), and the search starts bounded by
// min(level, query_cap).

@group(0) @binding(0) var<uniform> P: PairParams;
@group(0) @binding(1) var<storage, read> nodes: array<Node>;
@group(0) @binding(2) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> poses: array<Pose>;
@group(0) @binding(4) var<storage, read_write> work: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> clearance: array<f32>;
// One save slot per lane (issue 20): a traversal still in flight when its lane has run
// `P.budget` steps of this dispatch is saved here and resumed by the same lane in the next
// round. Header: [0] survivor index + 1 (0: empty), [1] stack depth, [2] steps so far,
// [3] stack high-water, [4] flag, [5] f32 bits (threshold: found_near, near; min-distance:
// 0, best2), [6], [7] unused; then the stack: (node of A, node of B) per entry, and in
// min-distance mode the entry's lower bound (f32 bits) as a third word.
@group(0) @binding(6) var<storage, read_write> saved: array<u32>;

// Keep in sync with `gpu::structs::SLOT_WORDS`.
const SLOT_WORDS: u32 = 8u + 3u * STACK;


fn node_a(i: u32) -> Node {
    return nodes[P.node_a + i];
}

fn node_b(i: u32) -> Node {
    return nodes[P.node_b + i];
}

// Keep in sync with `query::BOX_REL`.
const BOX_REL: f32 = 1e-6;

// An f16 half extent (`gpu::pack::half_words`, rounded up there) decoded by integer operations
// (`unpack2x16float` needs a capability some adapters lack), never below its value: a
// subnormal (below 6.1e-5 mm) reads as 2⁻¹⁵·(1 + m/1024), f16's infinity (past 65 504 mm) as
// 3e38, so that box never bounds anything and no infinity enters the kernel.
fn half_up(b: u32) -> f32 {
    let e = (b >> 10u) & 0x1fu;
    let v = bitcast<f32>(((e + 112u) << 23u) | ((b & 0x3ffu) << 13u));
    return select(v, 3.0e38, e == 31u);
}

// Twin: `query::node_bound` (the box's half extents rounded up to f16) of the child pair of
// (na, nb) whose node on the split side (A's when `sa`) is `ci`: only that child node is
// loaded (the other side's node is the parent's).
fn child_bound(t: Pose, na: Node, nb: Node, sa: bool, ci: u32, slack: f32) -> f32 {
    let k = nodes[select(P.node_b, P.node_a, sa) + ci];
    let ca = select(na.center, k.center, sa);
    let cb = select(k.center, nb.center, sa);
    let ra = select(na.radius, k.radius, sa);
    let rb = select(k.radius, nb.radius, sa);
    let d = pose_point(t, ca) - cb;
    let sphere = length(d) - ra - rb - slack;
    let hxy = select(k.half_xy, nb.half_xy, sa);
    let hz = select(k.half_z, nb.half_z, sa);
    let h = vec3<f32>(half_up(hxy & 0xffffu), half_up(hxy >> 16u), half_up(hz));
    let ad = abs(d);
    let outside = length(max(ad - h, vec3<f32>(0.0)));
    let boxed = outside - BOX_REL * dot(ad + h, vec3<f32>(1.0)) - ra - slack;
    return max(sphere, boxed);
}

// Twin: `query::split_a`.
fn split_a(na: Node, nb: Node) -> bool {
    return na.count == 0u && (nb.count > 0u || na.radius >= nb.radius);
}

// Point `k` of a leaf, or its last point past the end: a repeated point never changes a
// minimum, so leaves need no guards.
fn leaf_point(base: u32, n: Node, k: u32) -> vec3<f32> {
    return points[base + n.right_or_first + min(k, max(n.count, 1u) - 1u)].xyz;
}

// Smallest squared distance between the points of leaf `na` of A (moved by `t`) and leaf `nb`
// of B, written out for LEAF_SIZE = 8 with no loop: Mesa's gallivm (llvmpipe, lavapipe) ends
// every loop of a shader after 65 535 iterations counted together (LP_MAX_TGSI_LOOP_ITERATIONS,
// docs/gpu.md), so a lane's loops are its node loop (one iteration a step, at most `P.budget`
// a dispatch) and the copies of its stack to and from its save slot (at most STACK each); a
// traversal the limit cuts short anyway is detected (`put_unfinished`), never incomplete.
fn leaf_min2(t: Pose, na: Node, nb: Node) -> f32 {
    let a0 = pose_point(t, leaf_point(P.point_a, na, 0u));
    let a1 = pose_point(t, leaf_point(P.point_a, na, 1u));
    let a2 = pose_point(t, leaf_point(P.point_a, na, 2u));
    let a3 = pose_point(t, leaf_point(P.point_a, na, 3u));
    let a4 = pose_point(t, leaf_point(P.point_a, na, 4u));
    let a5 = pose_point(t, leaf_point(P.point_a, na, 5u));
    let a6 = pose_point(t, leaf_point(P.point_a, na, 6u));
    let a7 = pose_point(t, leaf_point(P.point_a, na, 7u));
    var m = 3.0e38;
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 0u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 1u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 2u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 3u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 4u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 5u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 6u)));
    m = min(m, min8(a0, a1, a2, a3, a4, a5, a6, a7, leaf_point(P.point_b, nb, 7u)));
    return m;
}

fn d2(a: vec3<f32>, q: vec3<f32>) -> f32 {
    let d = a - q;
    return dot(d, d);
}

fn min8(a0: vec3<f32>, a1: vec3<f32>, a2: vec3<f32>, a3: vec3<f32>, a4: vec3<f32>, a5: vec3<f32>,
        a6: vec3<f32>, a7: vec3<f32>, q: vec3<f32>) -> f32 {
    return min(min(min(d2(a0, q), d2(a1, q)), min(d2(a2, q), d2(a3, q))),
               min(min(d2(a4, q), d2(a5, q)), min(d2(a6, q), d2(a7, q))));
}


// Twin: `cpu::classify` turning a finished threshold walk into code bits.
fn threshold_code(hit: bool, found_near: bool, near: f32) -> u32 {
    if hit {
        return CODE_COLLIDE | CODE_DEEP;
    }
    var c = 0u;
    if found_near {
        c = CODE_BAND;
        if sqrt(near) <= P.thr {
            c |= CODE_COLLIDE;
        }
    }
    return c;
}

// Twin: `cpu::code_of_distance`.
fn code_of_distance(d: f32, thr: f32) -> u32 {
    var c = 0u;
    if d <= thr {
        c |= CODE_COLLIDE;
    }
    if abs(d - thr) <= BAND_MM {
        c |= CODE_BAND;
    } else if d < thr {
        c |= CODE_DEEP;
    }
    return c;
}

// `poses` holds only the batch's window of each chain (`gpu::pair_query::batches`): A's poses
// from `ia0`, B's inverses from `ib0`.
fn relative(ia: u32, ib: u32) -> Pose {
    return pose_mul(poses[P.pose_b_inv + ib - P.ib0], poses[P.pose_a + ia - P.ia0]);
}

fn slack_of(ia: u32, ib: u32) -> f32 {
    return pose_slack(poses[P.pose_a + ia - P.ia0].t.xyz, poses[P.pose_b_inv + ib - P.ib0].t.xyz);
}

fn put_stats(overflow: bool, high_water: u32, steps: u32) {
    if overflow {
        atomicAdd(&work[STAT_OVERFLOW], 1u);
    }
    if P.debug != 0u {
        atomicMax(&work[STAT_STACK_HW], high_water);
        atomicMax(&work[STAT_MAX_STEPS], steps);
        atomicAdd(&work[STAT_STEPS], steps);
    }
}

// A traversal the implementation cut short although its lane stayed within `P.budget` steps
// (Mesa's loop limit, docs/gpu.md, counts them all): a fault, never on a conforming run.
fn put_unfinished() {
    atomicAdd(&work[STAT_UNFINISHED], 1u);
}

// Lane `g`'s save slot: the header of an in-flight traversal (its stack is copied by the
// caller, which owns it as a private array).
fn save_header(g: u32, i: u32, sp: u32, steps: u32, high_water: u32, flag: bool, f: f32) {
    let b = g * SLOT_WORDS;
    saved[b] = i + 1u;
    saved[b + 1u] = sp;
    saved[b + 2u] = steps;
    saved[b + 3u] = high_water;
    saved[b + 4u] = select(0u, 1u, flag);
    saved[b + 5u] = bitcast<u32>(f);
    atomicAdd(&work[STAT_SAVES], 1u);
}

// Lane index over a 2-D dispatch: its save slot.
fn lane_of(gid: vec3<u32>) -> u32 {
    return gid.y * P.row_pitch + gid.x;
}

// Longest traversal per group of 8 lanes (one 256-bit SIMD batch of llvmpipe), debug only.
var<workgroup> group_steps: array<atomic<u32>, 8>;

// Debug: add 8 × the longest traversal of each 8-lane group to the lane-steps word, so
// steps / lane-steps is the fraction of lanes busy during the traversal stage. `P.debug` is
// uniform, so the barrier is in uniform control flow.
fn lane_stats(li: u32, steps: u32) {
    if P.debug != 0u {
        atomicMax(&group_steps[li / 8u], steps);
        workgroupBarrier();
        if li % 8u == 0u {
            atomicAdd(&work[STAT_LANE_STEPS], 8u * atomicLoad(&group_steps[li / 8u]));
        }
    }
}

// Configuration (ia, ib) of survivor entry `v`.
fn config_of(v: u32) -> vec2<u32> {
    let k = P.start + (v & LOCAL_MASK);
    return vec2<u32>(k / P.nb, k % P.nb);
}

// Both entry points: persistent lanes (issue 10) with bounded work per dispatch (issue 20).
// A lane first resumes the traversal it saved in the previous round, if any, then takes
// survivors from the round's queue one after another. After `P.budget` node-pair steps in
// this dispatch it stops: a traversal still in flight is saved to the lane's slot (stack,
// depth, counters, best distance so far) and the next round's same lane resumes it where it
// stopped. So no dispatch runs more than `P.budget` steps per lane, no traversal is restarted
// or cut short, and Mesa's loop limit and driver watchdogs never see a long dispatch. Each
// traversal is the twin of `query::threshold` / `query::min_distance` (without the witness
// hint, which never changes a result), its state in plain locals (kept in registers) except
// while saved. Both push only child pairs their bound does not prune (min-distance keeps each
// entry's bound, as `query::min_distance` does); the results are the same as pruning on pop.
//
// WHILE-WHILE (Aila & Laine 2009, "Understanding the efficiency of ray traversal on GPUs"):
// the threshold walk's inner loop expands node pairs until it meets a leaf pair, then the leaf
// work runs once for the SIMD group's lanes together; with one step per iteration (if-if)
// every iteration paid for the leaf work of any lane that had one. W1 occupancy on llvmpipe
// (`CONFMAP_TRACE=1`): traversal 2.06 → 1.10 s. The min-distance walk, whose leaf pairs come
// in runs (nearest first), keeps one step per iteration: while-while measured no faster there.
//
// Structured by construction (issue 9): one loop whose condition carries every exit (queue
// empty, budget spent), the leaf work written out, no `return` inside the loop, every push
// checked against STACK (an overflow ends the walk as a fault). A conforming implementation
// leaves the loop with no traversal in flight or with its step budget spent (the traversal is
// then saved); a lane that has one in flight and budget left was cut short by the
// implementation (`put_unfinished`).

@compute @workgroup_size(64)
fn threshold_main(@builtin(local_invocation_index) li: u32,
                  @builtin(global_invocation_id) gid: vec3<u32>) {
    let hi = P.thr + BAND_MM;
    let lo = max(P.thr - BAND_MM, 0.0);
    let lo2 = lo * lo;
    let hi2 = hi * hi;
    let g = lane_of(gid);
    // Traversal stack: (node of A, node of B), body-local indices.
    var stack: array<vec2<u32>, STACK>;
    var have = false;
    var alive = true;
    var iters = 0u;
    var i = 0u;
    var v = 0u;
    var t: Pose;
    var slack = 0.0;
    var sp = 0u;
    var steps = 0u;
    var high_water = 0u;
    var overflow = false;
    var hit = false;
    var found_near = false;
    var near = 3.0e38;
    // Resume this lane's saved traversal (the same block as in `min_distance_main`, which
    // saves `best2` where this saves `found_near` and `near`; the stack copy is written out
    // in both, see the save below).
    if P.resume != 0u {
        let b = g * SLOT_WORDS;
        let s = saved[b];
        if s != 0u {
            saved[b] = 0u;
            atomicAdd(&work[STAT_RESUMES], 1u);
            i = s - 1u;
            v = atomicLoad(&work[STATS_WORDS + i]);
            let c = config_of(v);
            t = relative(c.x, c.y);
            slack = slack_of(c.x, c.y);
            sp = min(saved[b + 1u], STACK);
            steps = saved[b + 2u];
            high_water = saved[b + 3u];
            found_near = saved[b + 4u] != 0u;
            near = bitcast<f32>(saved[b + 5u]);
            for (var k = 0u; k < sp; k += 1u) {
                stack[k] = vec2<u32>(saved[b + 8u + 2u * k], saved[b + 9u + 2u * k]);
            }
            have = true;
        }
    }
    while alive {
        if !have {
            if iters >= P.budget {
                alive = false;
            } else {
                // The load first: once the queue is empty the counter stops growing, so it
                // cannot wrap however many rounds a long traversal keeps the tile going.
                var q = P.len;
                if atomicLoad(&work[STAT_NEXT]) < P.len {
                    q = atomicAdd(&work[STAT_NEXT], 1u);
                }
                if q >= P.len {
                    alive = false;
                } else {
                    i = q; // the queue is the survivor list, in order
                    v = atomicLoad(&work[STATS_WORDS + i]);
                    let c = config_of(v);
                    t = relative(c.x, c.y);
                    slack = slack_of(c.x, c.y);
                    stack[0] = vec2<u32>(0u, 0u);
                    sp = 1u;
                    steps = 0u;
                    high_water = 1u;
                    overflow = false;
                    hit = false;
                    found_near = false;
                    near = 3.0e38;
                    have = true;
                }
            }
        }
        if have {
            // Inner node pairs until a leaf pair within reach (see WHILE-WHILE above).
            var leaf = false;
            var la: Node;
            var lb: Node;
            while sp > 0u && !leaf && !overflow && iters < P.budget {
                iters += 1u;
                sp -= 1u;
                steps += 1u;
                let e = stack[sp];
                let na = node_a(e.x);
                let nb = node_b(e.y);
                // Every entry is within reach: its bound was checked when it was pushed (the
                // root's is not needed: the walk starts with it).
                if na.count > 0u && nb.count > 0u {
                    leaf = true;
                    la = na;
                    lb = nb;
                } else if sp + 2u <= STACK {
                    // Push only child pairs within reach: a pair the bound prunes then costs
                    // no iteration (W1: 11.9 M → 6.6 M steps); the nearer one last, so it is
                    // walked first and a deep hit ends the walk sooner (→ 4.9 M steps). The
                    // order never changes a code: any hit gives the same code, and without
                    // one every pair within reach is visited.
                    let sa = split_a(na, nb);
                    let c0 = select(vec2<u32>(e.x, nb.right_or_first), vec2<u32>(na.right_or_first, e.y), sa);
                    let c1 = select(vec2<u32>(e.x, e.y + 1u), vec2<u32>(e.x + 1u, e.y), sa);
                    let d0 = child_bound(t, na, nb, sa, select(c0.y, c0.x, sa), slack);
                    let d1 = child_bound(t, na, nb, sa, select(c1.y, c1.x, sa), slack);
                    let near_first = d1 <= d0;
                    let far_d = select(d1, d0, near_first);
                    let near_d = select(d0, d1, near_first);
                    if far_d <= hi {
                        stack[sp] = select(c1, c0, near_first);
                        sp += 1u;
                    }
                    if near_d <= hi {
                        stack[sp] = select(c0, c1, near_first);
                        sp += 1u;
                    }
                    high_water = max(high_water, sp);
                } else {
                    overflow = true;
                }
            }
            if leaf {
                let m = leaf_min2(t, la, lb);
                if m <= hi2 {
                    hit = hit || m < lo2;
                    near = min(near, m);
                    found_near = true;
                }
            }
            if sp == 0u || hit || overflow {
                atomicStore(&work[STATS_WORDS + i], v | (threshold_code(hit, found_near, near) << CODE_SHIFT));
                put_stats(overflow, high_water, steps);
                have = false;
            } else if iters >= P.budget {
                alive = false;
            }
        }
    }
    // Still in flight: saved at the budget, or cut short by the implementation (a fault).
    if have {
        if iters >= P.budget {
            save_header(g, i, sp, steps, high_water, found_near, near);
            // Written out, not a function over a pointer to the stack: that measured 2.5 %
            // slower on llvmpipe (5° scene with clearance).
            let b = g * SLOT_WORDS + 8u;
            for (var k = 0u; k < sp; k += 1u) {
                saved[b + 2u * k] = stack[k].x;
                saved[b + 2u * k + 1u] = stack[k].y;
            }
        } else {
            put_unfinished();
        }
    }
    lane_stats(li, iters);
}

@compute @workgroup_size(64)
fn min_distance_main(@builtin(local_invocation_index) li: u32,
                     @builtin(global_invocation_id) gid: vec3<u32>) {
    let g = lane_of(gid);
    // Traversal stack: (node of A, node of B), body-local indices.
    var stack: array<vec2<u32>, STACK>;
    // Each entry's lower bound, computed once when it is pushed (as `query::min_distance`):
    // an entry the bound already prunes when popped costs no node loads.
    var bounds: array<f32, STACK>;
    var have = false;
    var alive = true;
    var iters = 0u;
    var i = 0u;
    var v = 0u;
    var t: Pose;
    var slack = 0.0;
    var sp = 0u;
    var steps = 0u;
    var high_water = 0u;
    var overflow = false;
    var best2 = 0.0;
    var best = 0.0;
    if P.resume != 0u {
        let b = g * SLOT_WORDS;
        let s = saved[b];
        if s != 0u {
            saved[b] = 0u;
            atomicAdd(&work[STAT_RESUMES], 1u);
            i = s - 1u;
            v = atomicLoad(&work[STATS_WORDS + i]);
            let c = config_of(v);
            t = relative(c.x, c.y);
            slack = slack_of(c.x, c.y);
            sp = min(saved[b + 1u], STACK);
            steps = saved[b + 2u];
            high_water = saved[b + 3u];
            best2 = bitcast<f32>(saved[b + 5u]);
            best = sqrt(best2);
            for (var k = 0u; k < sp; k += 1u) {
                stack[k] = vec2<u32>(saved[b + 8u + 3u * k], saved[b + 9u + 3u * k]);
                bounds[k] = bitcast<f32>(saved[b + 10u + 3u * k]);
            }
            have = true;
        }
    }
    while alive {
        if !have {
            if iters >= P.budget {
                alive = false;
            } else {
                // The load first: once the queue is empty the counter stops growing, so it
                // cannot wrap however many rounds a long traversal keeps the tile going.
                var q = P.len;
                if atomicLoad(&work[STAT_NEXT]) < P.len {
                    q = atomicAdd(&work[STAT_NEXT], 1u);
                }
                if q >= P.len {
                    alive = false;
                } else {
                    i = q; // the queue is the survivor list, in order
                    v = atomicLoad(&work[STATS_WORDS + i]);
                    let c = config_of(v);
                    t = relative(c.x, c.y);
                    slack = slack_of(c.x, c.y);
                    stack[0] = vec2<u32>(0u, 0u);
                    bounds[0] = -3.0e38;
                    sp = 1u;
                    steps = 0u;
                    high_water = 1u;
                    overflow = false;
                    let level = min(P.query_cap, clearance[i]);
                    best2 = level * level;
                    best = sqrt(best2);
                    have = true;
                }
            }
        }
        if have {
            iters += 1u;
            sp -= 1u;
            steps += 1u;
            let e = stack[sp];
            if bounds[sp] < best {
                let na = node_a(e.x);
                let nb = node_b(e.y);
                if na.count > 0u && nb.count > 0u {
                    best2 = min(best2, leaf_min2(t, na, nb));
                    best = sqrt(best2);
                } else if sp + 2u <= STACK {
                    // Visit the nearer child pair first so the bound tightens early; push only
                    // child pairs the bound does not already prune.
                    let sa = split_a(na, nb);
                    let c0 = select(vec2<u32>(e.x, e.y + 1u), vec2<u32>(e.x + 1u, e.y), sa);
                    let c1 = select(vec2<u32>(e.x, nb.right_or_first), vec2<u32>(na.right_or_first, e.y), sa);
                    let d0 = child_bound(t, na, nb, sa, select(c0.y, c0.x, sa), slack);
                    let d1 = child_bound(t, na, nb, sa, select(c1.y, c1.x, sa), slack);
                    let near_first = d0 <= d1;
                    let far_d = select(d0, d1, near_first);
                    let near_d = select(d1, d0, near_first);
                    if far_d < best {
                        stack[sp] = select(c0, c1, near_first);
                        bounds[sp] = far_d;
                        sp += 1u;
                    }
                    if near_d < best {
                        stack[sp] = select(c1, c0, near_first);
                        bounds[sp] = near_d;
                        sp += 1u;
                    }
                    high_water = max(high_water, sp);
                } else {
                    overflow = true;
                }
            }
            if sp == 0u || overflow {
                atomicStore(&work[STATS_WORDS + i], v | (code_of_distance(best, P.thr) << CODE_SHIFT));
                clearance[i] = min(best, P.cap);
                put_stats(overflow, high_water, steps);
                have = false;
            } else if iters >= P.budget {
                alive = false;
            }
        }
    }
    // Still in flight: saved at the budget, or cut short by the implementation (a fault).
    if have {
        if iters >= P.budget {
            save_header(g, i, sp, steps, high_water, false, best2);
            // Written out, not a function over a pointer to the stack: that measured 2.5 %
            // slower on llvmpipe (5° scene with clearance).
            let b = g * SLOT_WORDS + 8u;
            for (var k = 0u; k < sp; k += 1u) {
                saved[b + 3u * k] = stack[k].x;
                saved[b + 3u * k + 1u] = stack[k].y;
                saved[b + 3u * k + 2u] = bitcast<u32>(bounds[k]);
            }
        } else {
            put_unfinished();
        }
    }
    lane_stats(li, iters);
}
