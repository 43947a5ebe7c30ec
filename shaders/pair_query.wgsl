// Stage `pair_query`: one invocation per configuration (ia, ib) of a pair table tile.
// Cheapest first, as the CPU backend (`src/build/cpu.rs`, `eval_pair`): world root spheres,
// then world capsules, then the relative transform T = pb_inv[ib] * pa[ia] and the exact dual
// sphere-tree traversal of `src/build/query.rs` (thesis Eq. 2.16 over the sample points).
// CPU twin: `src/gpu/twin_pair_query.rs`. Needs `common.wgsl` prepended.
//
// Two entry points: `threshold_main` (occupancy only: codes) and `min_distance_main`
// (codes and f32 clearance). Codes go 4 bits per configuration into u32 words (atomicOr).

@group(0) @binding(0) var<uniform> P: PairParams;
@group(0) @binding(1) var<storage, read> nodes: array<Node>;
@group(0) @binding(2) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> poses: array<Pose>;
@group(0) @binding(4) var<storage, read_write> codes: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> clearance: array<f32>;


fn node_a(i: u32) -> Node {
    return nodes[P.node_a + i];
}

fn node_b(i: u32) -> Node {
    return nodes[P.node_b + i];
}

// Twin: `query::lower_bound` (less the pose-rounding slack, see there).
fn lower_bound(t: Pose, na: Node, nb: Node, slack: f32) -> f32 {
    let ca = pose_point(t, na.center);
    return length(ca - nb.center) - na.radius - nb.radius - slack;
}

// Twin: `query::split_a`.
fn split_a(na: Node, nb: Node) -> bool {
    return na.count == 0u && (nb.count > 0u || na.radius >= nb.radius);
}

// A's leaf points moved into B's frame. Every lane stores every slot (indices past the leaf
// repeat its last point and are never read): lavapipe (Mesa 22.3.6) loses stores to private
// arrays made under divergent branches (docs/gpu.md, `tests/gpu_issue9_repro.rs`), so no kernel
// stores to a private array inside a data-dependent branch.
fn load_leaf_a(leaf: ptr<function, array<vec3<f32>, LEAF_SIZE>>, t: Pose, na: Node) {
    let last = max(na.count, 1u) - 1u;
    for (var k = 0u; k < LEAF_SIZE; k++) {
        (*leaf)[k] = pose_point(t, points[P.point_a + na.right_or_first + min(k, last)].xyz);
    }
}

// What a traversal found, and what it cost (the stats words).
struct Trav {
    code: u32,
    dist: f32,
    steps: u32,
    high_water: u32,
    overflow: bool,
}

// Twin: `query::threshold` without the witness hint (the hint never changes a result), and
// `cpu::classify` turning its `Contact` into code bits.
//
// Structured by construction (issue 9): one loop whose condition carries every exit (stack
// empty, a deep hit, an overflow), fixed-trip leaf loops that only `break`, no `return` from
// inside a loop, every array index provably in range (`sp + 2 <= STACK` is checked before a
// push; an overflow stops the walk and is reported as a fault, never dropped).
fn threshold(t: Pose, slack: f32, thr: f32) -> Trav {
    let hi = thr + BAND_MM;
    let lo = max(thr - BAND_MM, 0.0);
    let lo2 = lo * lo;
    let hi2 = hi * hi;
    // Traversal stack of (node of A, node of B), body-local indices, and A's leaf points.
    var stack: array<vec2<u32>, STACK>;
    var leaf_a: array<vec3<f32>, LEAF_SIZE>;
    var near = 3.0e38;
    var found_near = false;
    var hit = false;
    var r: Trav;
    stack[0] = vec2<u32>(0u, 0u);
    var sp = 1u;
    r.high_water = 1u;
    while sp > 0u && !hit && !r.overflow {
        sp -= 1u;
        r.steps += 1u;
        let ia = stack[sp].x;
        let ib = stack[sp].y;
        let na = node_a(ia);
        let nb = node_b(ib);
        if lower_bound(t, na, nb, slack) <= hi {
            if na.count > 0u && nb.count > 0u {
                // A's leaf points, transformed into B's frame.
                load_leaf_a(&leaf_a, t, na);
                for (var jq = 0u; jq < LEAF_SIZE; jq++) {
                    if jq < nb.count {
                        let q = points[P.point_b + nb.right_or_first + jq].xyz;
                        for (var jp = 0u; jp < LEAF_SIZE; jp++) {
                            if jp < na.count {
                                let d = leaf_a[jp] - q;
                                let d2 = dot(d, d);
                                if d2 <= hi2 {
                                    hit = hit || d2 < lo2;
                                    near = min(near, d2);
                                    found_near = true;
                                }
                            }
                        }
                    }
                }
            } else if sp + 2u <= STACK {
                // Unconditional stores of selected values (see `load_leaf_a`).
                let sa = split_a(na, nb);
                stack[sp] = select(vec2<u32>(ia, nb.right_or_first), vec2<u32>(na.right_or_first, ib), sa);
                stack[sp + 1u] = select(vec2<u32>(ia, ib + 1u), vec2<u32>(ia + 1u, ib), sa);
                sp += 2u;
                r.high_water = max(r.high_water, sp);
            } else {
                r.overflow = true;
            }
        }
    }
    r.code = 0u;
    if hit {
        r.code = CODE_COLLIDE | CODE_DEEP;
    } else if found_near {
        let d = sqrt(near);
        r.code = CODE_BAND;
        if d <= thr {
            r.code |= CODE_COLLIDE;
        }
    }
    return r;
}

// Twin: `query::min_distance` without the witness hint: branch and bound, saturated at `cap`.
// Structured as `threshold` (every exit in the loop condition, pushes checked against STACK).
fn min_distance(t: Pose, slack: f32, cap: f32) -> Trav {
    // Traversal stack of (node of A, node of B), body-local indices, and A's leaf points.
    var stack: array<vec2<u32>, STACK>;
    var leaf_a: array<vec3<f32>, LEAF_SIZE>;
    var best2 = cap * cap;
    var best = sqrt(best2);
    var r: Trav;
    stack[0] = vec2<u32>(0u, 0u);
    var sp = 1u;
    r.high_water = 1u;
    while sp > 0u && !r.overflow {
        sp -= 1u;
        r.steps += 1u;
        let ia = stack[sp].x;
        let ib = stack[sp].y;
        let na = node_a(ia);
        let nb = node_b(ib);
        if lower_bound(t, na, nb, slack) < best {
            if na.count > 0u && nb.count > 0u {
                load_leaf_a(&leaf_a, t, na);
                for (var jq = 0u; jq < LEAF_SIZE; jq++) {
                    if jq < nb.count {
                        let q = points[P.point_b + nb.right_or_first + jq].xyz;
                        for (var jp = 0u; jp < LEAF_SIZE; jp++) {
                            if jp < na.count {
                                let d = leaf_a[jp] - q;
                                best2 = min(best2, dot(d, d));
                            }
                        }
                    }
                }
                best = sqrt(best2);
            } else if sp + 2u <= STACK {
                // Children in a fixed order (left first), as `threshold`: a data-dependent order
                // (nearer child first) gives wrong minima on Mesa 22.3.6 (docs/gpu.md).
                let sa = split_a(na, nb);
                stack[sp] = select(vec2<u32>(ia, nb.right_or_first), vec2<u32>(na.right_or_first, ib), sa);
                stack[sp + 1u] = select(vec2<u32>(ia, ib + 1u), vec2<u32>(ia + 1u, ib), sa);
                sp += 2u;
                r.high_water = max(r.high_water, sp);
            } else {
                r.overflow = true;
            }
        }
    }
    r.dist = best;
    return r;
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

// True when the root spheres or the capsules prove the pair farther apart than `reach`
// (both bounds conservative in f32: `common.wgsl`, twins in `capsule`).
fn culled(ia: u32, ib: u32) -> bool {
    let pa = poses[P.pose_a + ia];
    let pb = poses[P.pose_b + ib];
    let ra = node_a(0u);
    let rb = node_b(0u);
    let wa = pose_point(pa, ra.center);
    let wb = pose_point(pb, rb.center);
    let ls = sphere_lower_bound(wa, ra.radius, wb, rb.radius);
    let lc = capsule_lower_bound(
        pose_point(pa, P.cap_a.p0), pose_point(pa, P.cap_a.p1), P.cap_a.radius,
        pose_point(pb, P.cap_b.p0), pose_point(pb, P.cap_b.p1), P.cap_b.radius);
    return ls > P.reach || lc > P.reach;
}

// The tile-local configuration of this invocation (2-D dispatch when > 65535 groups).
fn local_index(gid: vec3<u32>) -> u32 {
    return gid.x + gid.y * P.row_pitch;
}

fn relative(ia: u32, ib: u32) -> Pose {
    return pose_mul(poses[P.pose_b_inv + ib], poses[P.pose_a + ia]);
}

fn slack_of(ia: u32, ib: u32) -> f32 {
    return pose_slack(poses[P.pose_a + ia].t.xyz, poses[P.pose_b_inv + ib].t.xyz);
}

fn put_code(lin: u32, c: u32) {
    if c != 0u {
        atomicOr(&codes[lin / CODES_PER_WORD], c << ((lin % CODES_PER_WORD) * 4u));
    }
}

// The stats words follow the tile's code words.
fn put_stats(r: Trav) {
    let base = (P.len + CODES_PER_WORD - 1u) / CODES_PER_WORD;
    if r.overflow {
        atomicAdd(&codes[base + STAT_OVERFLOW], 1u);
    }
    if P.debug != 0u {
        atomicMax(&codes[base + STAT_STACK_HW], r.high_water);
        atomicMax(&codes[base + STAT_MAX_STEPS], r.steps);
        atomicAdd(&codes[base + STAT_STEPS], r.steps);
    }
}

@compute @workgroup_size(64)
fn threshold_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let lin = local_index(gid);
    if lin < P.len {
        let k = P.start + lin;
        let ia = k / P.nb;
        let ib = k % P.nb;
        if !culled(ia, ib) {
            let r = threshold(relative(ia, ib), slack_of(ia, ib), P.thr);
            put_code(lin, r.code);
            put_stats(r);
        }
    }
}

@compute @workgroup_size(64)
fn min_distance_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let lin = local_index(gid);
    if lin < P.len {
        let k = P.start + lin;
        let ia = k / P.nb;
        let ib = k % P.nb;
        if culled(ia, ib) {
            clearance[lin] = P.cap;
        } else {
            let r = min_distance(relative(ia, ib), slack_of(ia, ib), P.query_cap);
            put_code(lin, code_of_distance(r.dist, P.thr));
            clearance[lin] = min(r.dist, P.cap);
            put_stats(r);
        }
    }
}
