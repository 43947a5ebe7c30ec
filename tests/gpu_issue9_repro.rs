//! Issue 9, the minimal reproducer: the threshold kernel missed collisions because the capsule
//! cull's segment distance was not a lower bound in f32 — our WGSL, not Mesa.
//!
//! The first version culled a pair when `seg_seg_dist(...)·(1 − 1e-5) − 1e-3 − r_a − r_b` exceeded
//! the cull radius, `seg_seg_dist` being Ericson's distance *at his closest parameters*. For
//! near-parallel segments `a·e − b²` cancels in f32, the parameters are noise, and the distance
//! at them exceeds the true minimum by up to millimetres. The threshold kernel culls at
//! `δ + 1e-3` (tight), the min-distance kernel at the 100 mm clearance cap (loose), which is why
//! only the former missed the contacts. The CPU backend ran the same formula and was right only
//! by the luck of different rounding (it composes its world poses differently).
//!
//! This test runs the old formula (kept verbatim below) and the new bound on both software
//! adapters and in Rust on the same inputs: the old one exceeds the exact f64 distance on the
//! GPU and on the CPU alike (so the fault is the formula, not the driver), the new one never does.
#![cfg(feature = "gpu")]

mod common;

use confmap::engine::capsule::{seg_seg_dist, seg_seg_lower_bound};
use confmap::math::{DVec3, Vec3A};
use rand::{Rng, SeedableRng};

/// The first version's WGSL, verbatim.
const OLD_WGSL: &str = r#"
fn seg_seg_dist_old(p1: vec3<f32>, q1: vec3<f32>, p2: vec3<f32>, q2: vec3<f32>) -> f32 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    let eps = 1e-12;
    var s = 0.0;
    var t = 0.0;
    if a <= eps && e <= eps {
        return length(r);
    }
    if a <= eps {
        s = 0.0;
        t = clamp(f / e, 0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if e <= eps {
            t = 0.0;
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
    return length((p1 + d1 * s) - (p2 + d2 * t));
}

@group(0) @binding(0) var<storage, read> segs: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec2<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i < arrayLength(&out) {
        let p1 = segs[4u * i].xyz;
        let q1 = segs[4u * i + 1u].xyz;
        let p2 = segs[4u * i + 2u].xyz;
        let q2 = segs[4u * i + 3u].xyz;
        out[i] = vec2<f32>(seg_seg_dist_old(p1, q1, p2, q2), seg_seg_lower_bound(p1, q1, p2, q2));
    }
}
"#;

fn exact(s: &[Vec3A; 4]) -> f64 {
    let d = |v: Vec3A| DVec3::new(v.x as f64, v.y as f64, v.z as f64);
    let (p1, q1, p2, q2) = (d(s[0]), d(s[1]), d(s[2]), d(s[3]));
    // Dense f64 search is exact enough here: the minimum of a convex function on the square,
    // by ternary search in s of the exact point–segment distance.
    let ps = |p: DVec3| {
        let ab = q2 - p2;
        let t = ((p - p2).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        (p2 + ab * t - p).length()
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if ps(p1 + (q1 - p1) * m1) <= ps(p1 + (q1 - p1) * m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    ps(p1 + (q1 - p1) * lo)
}

/// Near-parallel segment pairs (a gun along a hull edge at elevation 0°), at plant
/// coordinates, on which the old formula overestimates by more than 0.1 mm in Rust: the first
/// 64 found among at most 400 000 seeded candidates (a few hundred suffice).
fn cases() -> Vec<[Vec3A; 4]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut out = Vec::new();
    for _ in 0..400_000 {
        if out.len() == 64 {
            break;
        }
        let c = Vec3A::new(
            rng.random_range(-8e3..8e3),
            rng.random_range(-8e3..8e3),
            rng.random_range(-8e3..8e3),
        );
        let dir = Vec3A::new(rng.random(), rng.random(), rng.random()).normalize();
        let tilt = (dir + Vec3A::new(rng.random(), rng.random(), rng.random()) * 1e-4).normalize();
        let side = dir.any_orthonormal_vector() * rng.random_range(1.0..6.0f32);
        let l = rng.random_range(300.0..6000.0f32);
        let s = [
            c,
            c + dir * l,
            c + side + dir * (0.3 * l),
            c + side + tilt * (1.2 * l),
        ];
        // Cheap screen first (the f32 lower bound is within 1e-2 mm of the exact distance
        // here), the exact ternary search only for candidates.
        let quick =
            seg_seg_dist(s[0], s[1], s[2], s[3]) - seg_seg_lower_bound(s[0], s[1], s[2], s[3]);
        if quick > 0.1 && seg_seg_dist(s[0], s[1], s[2], s[3]) as f64 - exact(&s) > 0.1 {
            out.push(s);
        }
    }
    assert!(out.len() >= 8, "only {} reproducing cases found", out.len());
    out
}

#[test]
fn old_capsule_distance_overestimates_on_gpu_and_cpu_alike_new_bound_never_does() {
    common::ensure_runtime_dir();
    let cases = cases();
    let flat: Vec<[f32; 4]> = cases
        .iter()
        .flat_map(|s| s.iter().map(|v| [v.x, v.y, v.z, 0.0]))
        .collect();
    let mut worst_cpu_new = f64::NEG_INFINITY;
    for s in &cases {
        worst_cpu_new =
            worst_cpu_new.max(seg_seg_lower_bound(s[0], s[1], s[2], s[3]) as f64 - exact(s));
    }
    assert!(
        worst_cpu_new <= 0.0,
        "new bound above exact in Rust by {worst_cpu_new}"
    );
    let src = format!("{}\n{OLD_WGSL}", confmap::gpu::context::COMMON);
    for &(name, backends) in common::BACKENDS {
        let Some(ctx) = common::context(name, backends) else {
            continue;
        };
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("issue9"),
                source: wgpu::ShaderSource::Wgsl(src.clone().into()),
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("issue9"),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        let segs = ctx.upload("segs", bytemuck::cast_slice(&flat)).unwrap();
        let bytes = (cases.len() * 8) as u64;
        use wgpu::BufferUsages as U;
        let out = ctx.buffer("out", bytes, U::STORAGE | U::COPY_SRC).unwrap();
        let staging = ctx
            .buffer("staging", bytes, U::MAP_READ | U::COPY_DST)
            .unwrap();
        let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: segs.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
        }
        ctx.queue.submit([enc.finish()]);
        let raw = ctx.read_back(&out, &staging, bytes).unwrap();
        let res: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&raw[..bytes as usize]);
        let (mut worst_old, mut worst_new, mut over) = (f64::NEG_INFINITY, f64::NEG_INFINITY, 0);
        for (s, r) in cases.iter().zip(&res) {
            let e = exact(s);
            let old = r[0] as f64 * (1.0 - 1e-5) - 1e-3 - e;
            worst_old = worst_old.max(old);
            over += (old > 0.05) as usize;
            worst_new = worst_new.max(r[1] as f64 - e);
        }
        eprintln!(
            "issue 9 repro on {name} ({}): old capsule bound above the exact distance by up to \
             {worst_old:.3} mm ({over} of {} cases by > 0.05 mm); new bound at most {worst_new:.2e} mm",
            ctx.describe(),
            cases.len()
        );
        assert!(
            over > 0,
            "{name}: the old formula no longer reproduces the defect"
        );
        assert!(
            worst_new <= 0.0,
            "{name}: new bound above exact by {worst_new}"
        );
    }
}
