//! Helpers shared by the GPU tests: adapters per software backend, and seeded random scenes.
#![allow(dead_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use confmap::gpu::{GpuContext, Require};
use rand::{Rng, SeedableRng};

/// How many random cases (`CONFMAP_TEST_CASES`, else `default`).
pub fn cases(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

pub fn require_gpu() -> bool {
    std::env::var("CONFMAP_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// The software backends CI exercises: Vulkan (lavapipe) and GL/EGL (llvmpipe).
pub const BACKENDS: &[(&str, wgpu::Backends)] = &[
    ("vulkan", wgpu::Backends::VULKAN),
    ("gl", wgpu::Backends::GL),
];

/// A context on `backends`, or `None` with a loud message (a failure when
/// `CONFMAP_REQUIRE_GPU=1`).
pub fn context(name: &str, backends: wgpu::Backends) -> Option<GpuContext> {
    ensure_runtime_dir();
    match GpuContext::with_backends(backends, Require::Any) {
        Ok(c) => {
            eprintln!("gpu test: {name}: adapter {}", c.describe());
            Some(c)
        }
        Err(e) if require_gpu() => panic!("CONFMAP_REQUIRE_GPU=1 but no {name} adapter: {e}"),
        Err(e) => {
            eprintln!("\n!!!!! gpu test SKIPPED for backend {name}: {e}\n!!!!! (set CONFMAP_REQUIRE_GPU=1 to make this a failure)\n");
            None
        }
    }
}

/// EGL wants a private runtime directory; make one when the environment has none.
pub fn ensure_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let d = std::env::temp_dir().join(format!("confmap-xdg-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&d);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700));
        }
        std::env::set_var("XDG_RUNTIME_DIR", d);
    }
}

/// Write a random small scene (2–4 revolute joints in random trees, rods of points on them,
/// one or two fixed obstacles) into `dir`; returns the scene file.
pub fn random_scene(dir: &Path, seed: u64) -> PathBuf {
    random_scene_steps(dir, seed, &[20.0, 30.0, 40.0, 45.0], 3)
}

/// The block tests' random scene `seed`: fine steps (1–5°, even seeds: blocks settle much)
/// or coarse ones (20–45°), 10 steps either side of 0; loaded.
pub fn random_block_scene(dir: &Path, seed: u64) -> confmap::scene::Scene {
    let steps: &[f64] = if seed.is_multiple_of(2) {
        &[1.0, 2.0, 4.0, 5.0]
    } else {
        &[20.0, 30.0, 40.0, 45.0]
    };
    confmap::scene::Scene::load(&random_scene_steps(dir, seed, steps, 10)).unwrap()
}

/// [`random_scene`] with joint steps drawn from `steps` [deg] (each dividing 360) and
/// `half` steps either side of 0 on the joints that do not wrap.
pub fn random_scene_steps(dir: &Path, seed: u64, steps: &[f64], half: usize) -> PathBuf {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // Even seeds: j1 on the world and j2 on j0, so pairs (b1, b2) have interleaved joints
    // ({1} against {0, 2}) and pairs (b0, b2) a shared prefix.
    let shaped = seed.is_multiple_of(2);
    let nj = if shaped {
        rng.random_range(3..=4usize)
    } else {
        rng.random_range(2..=4usize)
    };
    let mut toml = format!(
        "name = \"random-{seed}\"\nsafe_distance = {:.3}\nclearance_cap = {:.1}\n",
        rng.random_range(3.0..12.0),
        rng.random_range(30.0..120.0)
    );
    let mut pivots = Vec::new();
    for j in 0..nj {
        let parent = if shaped && j == 1 {
            "world".into()
        } else if shaped && j == 2 {
            "j0".into()
        } else if j > 0 && rng.random_bool(0.6) {
            format!("j{}", rng.random_range(0..j))
        } else {
            "world".into()
        };
        let pivot = [
            rng.random_range(-120.0..120.0f64),
            rng.random_range(-60.0..60.0f64),
            rng.random_range(-60.0..60.0f64),
        ];
        let axis = [
            rng.random_range(-1.0..1.0f64),
            rng.random_range(0.2..1.0f64),
            rng.random_range(-1.0..1.0f64),
        ];
        let step = steps[rng.random_range(0..steps.len())];
        let (min, max, wrap) = if rng.random_bool(0.6) {
            (0.0, 360.0 - step, true)
        } else {
            (-step * half as f64, step * half as f64, false)
        };
        writeln!(
            toml,
            "[[joint]]\nname = \"j{j}\"\nparent = \"{parent}\"\naxis = {axis:?}\npivot = {pivot:?}\nmin = {min}\nmax = {max}\nstep = {step}\nwrap = {wrap}\n"
        )
        .unwrap();
        pivots.push(pivot);
    }
    let body = |name: String, joint: String, at: [f64; 3], rng: &mut rand_chacha::ChaCha8Rng| {
        let n = rng.random_range(20..160usize);
        let d = [
            rng.random_range(-1.0..1.0f64),
            rng.random_range(-1.0..1.0f64),
            rng.random_range(-1.0..1.0f64),
        ];
        let len = rng.random_range(60.0..220.0f64);
        let mut xyz = String::new();
        for _ in 0..n {
            let t = rng.random_range(0.0..1.0f64) * len;
            writeln!(
                xyz,
                "{} {} {}",
                at[0] + d[0] * t + rng.random_range(-6.0..6.0),
                at[1] + d[1] * t + rng.random_range(-6.0..6.0),
                at[2] + d[2] * t + rng.random_range(-6.0..6.0)
            )
            .unwrap();
        }
        let file = format!("{name}.xyz");
        (name, joint, file, xyz)
    };
    let mut bodies = Vec::new();
    for (j, p) in pivots.iter().enumerate() {
        bodies.push(body(format!("b{j}"), format!("j{j}"), *p, &mut rng));
    }
    for k in 0..rng.random_range(1..=2usize) {
        let at = [
            rng.random_range(-150.0..150.0f64),
            rng.random_range(-80.0..80.0f64),
            rng.random_range(-80.0..80.0f64),
        ];
        bodies.push(body(format!("f{k}"), "world".into(), at, &mut rng));
    }
    for (name, joint, file, xyz) in bodies {
        std::fs::write(dir.join(&file), xyz).unwrap();
        writeln!(
            toml,
            "[[body]]\nname = \"{name}\"\njoint = \"{joint}\"\npoints = \"{file}\"\n"
        )
        .unwrap();
    }
    let path = dir.join(format!("random-{seed}.toml"));
    std::fs::write(&path, toml).unwrap();
    path
}
