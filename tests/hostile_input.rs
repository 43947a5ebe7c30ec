//! Hostile input, input side (issue 15): one test per class of bad input a hostile but fair user
//! tried — path traversal through names, silently accepted nonsense, hangs, unbounded
//! allocations, wrong results, unclear messages. Each runs the real binary in a fresh temp dir
//! and asserts exit code 2, a message naming the file/field/value, and that nothing was written
//! (the temp dir holds exactly the files the test put there, and nothing appeared beside it).

#[path = "common/arm.rs"]
mod arm;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Every run is killed after this long: a hang fails the test instead of blocking CI.
const TIMEOUT: Duration = Duration::from_secs(60);

/// Run the binary in `dir` with `env`, killed after [`TIMEOUT`]: (exit code, stdout, stderr).
fn run_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_confmap"));
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > TIMEOUT {
            child.kill().unwrap();
            let _ = child.wait();
            panic!("confmap {args:?} hung for more than {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn run(dir: &Path, args: &[&str]) -> (i32, String, String) {
    run_env(dir, args, &[])
}

/// All paths under `dir`, relative.
fn listing(dir: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            out.insert(p.strip_prefix(dir).unwrap().to_path_buf());
            if p.is_dir() && !p.is_symlink() {
                stack.push(p);
            }
        }
    }
    out
}

/// A sandbox: `root/work` is the working dir, `root` shows anything written beside it.
struct Sandbox {
    _root: tempfile::TempDir,
    root: PathBuf,
    dir: PathBuf,
}

impl Sandbox {
    fn new() -> Sandbox {
        let root_td = tempfile::tempdir().unwrap();
        let root = root_td.path().to_path_buf();
        let dir = root.join("work");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("plate.stl"), PLATE_STL).unwrap();
        Sandbox {
            _root: root_td,
            root,
            dir,
        }
    }

    fn write(&self, name: &str, text: impl AsRef<[u8]>) {
        std::fs::write(self.dir.join(name), text).unwrap();
    }

    /// Run and assert: exit 2, stderr mentions every needle, nothing new under the sandbox.
    fn refused(&self, args: &[&str], env: &[(&str, &str)], needles: &[&str]) -> String {
        let before = listing(&self.root);
        let (code, out, err) = run_env(&self.dir, args, env);
        assert_eq!(
            code, 2,
            "{args:?}: expected exit 2, got {code}\nstdout {out}\nstderr {err}"
        );
        for n in needles {
            assert!(err.contains(n), "{args:?}: message lacks {n:?}: {err}");
        }
        assert_eq!(
            listing(&self.root),
            before,
            "{args:?} wrote something: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        err
    }
}

const PLATE_STL: &str = arm::PLATE_STL;

/// A two-joint arm over a fixed plate (as in tests/cli_build.rs).
const SCENE: &str = arm::ARM_SCENE;

/// The scene with `from` replaced by `to` (asserting it occurred).
fn patched(from: &str, to: &str) -> String {
    assert!(SCENE.contains(from), "{from}");
    SCENE.replacen(from, to, 1)
}

fn build_refused(s: &Sandbox, scene: &str, needles: &[&str]) -> String {
    s.write("scene.toml", scene);
    s.refused(&["build", "scene.toml", "--backend", "cpu"], &[], needles)
}

// --- security: names become file names -------------------------------------------------------

#[test]
fn names_that_leave_out_are_refused() {
    let s = Sandbox::new();
    build_refused(
        &s,
        &patched(r#"name = "arm""#, r#"name = "../../x/evil""#),
        &["scene.toml", "`name`", "../../x/evil"],
    );
    let grouped = format!("{SCENE}\n[[cspace]]\nname = \"../g\"\njoints = [\"j1\"]\n");
    build_refused(&s, &grouped, &["[[cspace]] #1", "../g"]);
    // Control characters reach the message escaped, never raw.
    let err = build_refused(
        &s,
        &patched(r#"name = "link""#, r#"name = "a\u001b[31mred""#),
        &["[[body]] #1"],
    );
    assert!(!err.contains('\u{1b}'), "raw escape in {err:?}");
    build_refused(
        &s,
        &patched(r#"name = "j1""#, r#"name = "/etc/j1""#),
        &["[[joint]] #1"],
    );
}

// --- silently accepted nonsense --------------------------------------------------------------

#[test]
fn vectors_of_the_wrong_length_are_refused() {
    let s = Sandbox::new();
    build_refused(
        &s,
        &patched("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 1.0, 0.0, 7.0]"),
        &["scene.toml", "[[joint]] #1", "`axis` has 4 values"],
    );
    build_refused(
        &s,
        &patched("translate = [5.0, 0.0, 10.0]", "translate = [5.0, 0.0]"),
        &["[[body]] #1", "`translate` has 2 values"],
    );
}

#[test]
fn scenes_without_axes_or_with_empty_groups_are_refused() {
    let s = Sandbox::new();
    let no_joints = "name = \"x\"\nsafe_distance = 2.0\npoint_spacing = 2.0\n\n[[body]]\nname = \"floor\"\njoint = \"world\"\nmesh = \"plate.stl\"\n";
    build_refused(&s, no_joints, &["scene.toml", "no [[joint]]"]);
    let empty = format!("{SCENE}\n[[cspace]]\nname = \"g\"\njoints = []\n");
    build_refused(&s, &empty, &["[[cspace]] #1", "`joints` is empty"]);
}

// --- hangs and unbounded allocation in sampling ----------------------------------------------

#[test]
fn spacing_zero_or_nan_is_refused_before_sampling() {
    let s = Sandbox::new();
    for v in ["0.0", "-1.0", "nan", "inf"] {
        build_refused(
            &s,
            &patched("point_spacing = 2.0", &format!("point_spacing = {v}")),
            &["scene.toml", "`point_spacing`"],
        );
    }
}

#[test]
fn samplings_beyond_memory_are_refused_before_allocating() {
    let s = Sandbox::new();
    // 0.01 mm spacing on a 20 mm plate: ≈ 10⁷ points, over a 256 MiB budget.
    s.write(
        "scene.toml",
        patched("point_spacing = 2.0", "point_spacing = 0.01")
            .replace("safe_distance = 2.0", "safe_distance = 0.01"),
    );
    s.refused(
        &["build", "scene.toml", "--backend", "cpu"],
        &[("CONFMAP_MEMORY_LIMIT", "256M")],
        &[
            "scene.toml",
            "sampling",
            "point_spacing",
            "refused before allocating",
        ],
    );
    // One 200 m triangle at d_m = 5: ≈ 4·10⁹ points, over any machine's memory.
    s.write("big.stl", "solid b\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 200000 0 0\nvertex 0 200000 0\nendloop\nendfacet\nendsolid b\n");
    let scene = patched(
        r#"mesh = "plate.stl"
translate = [0.0, 0.0, 25.0]"#,
        r#"mesh = "big.stl""#,
    )
    .replace("point_spacing = 2.0", "point_spacing = 5.0")
    .replace("safe_distance = 2.0", "safe_distance = 5.0");
    build_refused(&s, &scene, &["sampling", "GiB"]);
    // Counting stops past the budget: the refusal says so, not a saturated size
    // ("needs about 17179869184.0 GiB").
    s.write("scene.toml", &scene);
    s.refused(
        &["build", "scene.toml", "--backend", "cpu"],
        &[("CONFMAP_MEMORY_LIMIT", "1M")],
        &[
            "sampling",
            "(more points than the budget holds) needs more than the 1.0 MiB of memory available",
        ],
    );
}

#[test]
fn coordinates_whose_transforms_overflow_are_refused() {
    let s = Sandbox::new();
    build_refused(
        &s,
        &patched(
            "translate = [5.0, 0.0, 10.0]",
            "translate = [0.0, 0.0, 1e39]",
        ),
        &["[[body]] #1", "`translate`", "1e39"],
    );
    build_refused(
        &s,
        &patched("pivot = [0.0, 0.0, 0.0]", "pivot = [0.0, 0.0, 1e300]"),
        &["[[joint]] #1", "`pivot`"],
    );
    s.write(
        "far.stl",
        PLATE_STL.replace("vertex 20 0 0", "vertex 3e38 0 0"),
    );
    build_refused(
        &s,
        &patched(r#"mesh = "plate.stl""#, r#"mesh = "far.stl""#),
        &["far.stl", "within ±"],
    );
    s.write(
        "nan.stl",
        PLATE_STL.replace("vertex 20 0 0", "vertex nan 0 0"),
    );
    build_refused(
        &s,
        &patched(r#"mesh = "plate.stl""#, r#"mesh = "nan.stl""#),
        &["nan.stl"],
    );
    for (field, v) in [("min", "-1e300"), ("step", "1e-300")] {
        let from = if field == "min" {
            "min = 0.0"
        } else {
            "step = 30.0"
        };
        build_refused(
            &s,
            &patched(from, &format!("{field} = {v}")),
            &["[[joint]] #1"],
        );
    }
}

// --- wrong results ---------------------------------------------------------------------------

#[test]
fn huge_axis_vectors_normalise_to_the_same_grid() {
    let s = Sandbox::new();
    let build = |axis: &str, out: &str| {
        s.write("scene.toml", patched("axis = [1.0, 0.0, 0.0]", axis));
        let (code, _, err) = run(
            &s.dir,
            &["build", "scene.toml", "--backend", "cpu", "-o", out],
        );
        assert_eq!(code, 0, "{err}");
        confmap::cspace::CSpaceFile::read(&s.dir.join(out)).unwrap()
    };
    let a = build("axis = [1.0, 1.0, 0.0]", "a.cspace");
    let b = build("axis = [1e200, 1e200, 0.0]", "b.cspace");
    assert_eq!(a.occupancy, b.occupancy);
    assert!(
        a.occupancy.count_ones() > 0,
        "the test scene must collide somewhere"
    );
}

// --- input paths that are not regular files --------------------------------------------------

#[test]
fn mesh_paths_that_are_not_regular_files_are_refused_without_reading() {
    let s = Sandbox::new();
    // A FIFO nobody writes to: opening it would block forever (the runner's timeout catches it).
    let fifo = s.dir.join("pipe.stl");
    let ok = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(ok.success());
    build_refused(
        &s,
        &patched(r#"mesh = "plate.stl""#, r#"mesh = "pipe.stl""#),
        &["pipe.stl", "not a regular file"],
    );
    build_refused(
        &s,
        &patched(r#"mesh = "plate.stl""#, r#"mesh = "/dev/zero""#),
        &["/dev/zero", "not a regular file"],
    );
    std::fs::create_dir(s.dir.join("dir.stl")).unwrap();
    build_refused(
        &s,
        &patched(r#"mesh = "plate.stl""#, r#"mesh = "dir.stl""#),
        &["dir.stl", "directory"],
    );
    // The scene itself, too.
    s.refused(
        &["build", "/dev/zero"],
        &[],
        &["/dev/zero", "not a regular file"],
    );
}

// --- meshes: nonsense and unclear messages ---------------------------------------------------

#[test]
fn malformed_meshes_get_plain_messages() {
    let s = Sandbox::new();
    let with_mesh = |name: &str| patched(r#"mesh = "plate.stl""#, &format!("mesh = \"{name}\""));
    s.write("empty.stl", "");
    build_refused(&s, &with_mesh("empty.stl"), &["empty.stl", "empty"]);
    // Binary STL whose header claims 1000 triangles but holds one.
    let mut stl = vec![0u8; 80];
    stl.extend(1000u32.to_le_bytes());
    stl.extend([0u8; 50]);
    s.write("short.stl", &stl);
    let err = build_refused(
        &s,
        &with_mesh("short.stl"),
        &["short.stl", "declares 1000 triangles", "134 bytes"],
    );
    assert!(!err.contains("fill whole buffer"), "{err}");
    s.write("two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n");
    build_refused(
        &s,
        &with_mesh("two.obj"),
        &["two.obj", "line 4", "at least 3 vertices"],
    );
    // PLY claiming 4·10⁹ vertices in a few bytes: refused from the header, no parser internals.
    s.write(
        "huge.ply",
        "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
    );
    build_refused(
        &s,
        &with_mesh("huge.ply"),
        &["huge.ply", "4000000000", "`vertex`"],
    );
    s.write("bad.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 zero\n3 0 0 0\n");
    build_refused(
        &s,
        &with_mesh("bad.ply"),
        &["bad.ply", "not a valid PLY", "expected a `ply` header"],
    );
}

// --- grids beyond memory ---------------------------------------------------------------------

#[test]
fn grids_beyond_memory_are_refused_with_the_estimate() {
    let s = Sandbox::new();
    // 4.04·10⁹ configurations (below 2³²): 72 000 × 56 112 ≈ 4.04e9.
    let huge = patched("max = 330.0\nstep = 30.0", "max = 359.995\nstep = 0.005").replace(
        "min = -30.0\nmax = 30.0\nstep = 15.0",
        "min = -28.0555\nmax = 28.0555\nstep = 0.001",
    );
    s.write("scene.toml", &huge);
    let sc = confmap::scene::Scene::load(&s.dir.join("scene.toml")).unwrap();
    let n: f64 = sc.axes().iter().map(|a| a.count as f64).product();
    assert!((4.0e9..4.1e9).contains(&n), "{n}");
    let need = confmap::engine::memory_needed(&sc, &Default::default());
    // The pair table alone is a byte a configuration (the link's poses are kept per row of
    // `j2` against the fixed floor, `cpu::Poses`: 96 B a row).
    assert!(need as f64 > n, "{need} B for {n} configurations");
    s.refused(
        &["build", "scene.toml", "--backend", "cpu"],
        &[("CONFMAP_MEMORY_LIMIT", "2G")],
        &["scene.toml", "GiB"],
    );
    // 540 M configurations on 2 axes (36 000 × 15 001).
    let two = patched("max = 330.0\nstep = 30.0", "max = 359.99\nstep = 0.01")
        .replace("step = 15.0", "step = 0.004");
    s.write("scene.toml", &two);
    let sc = confmap::scene::Scene::load(&s.dir.join("scene.toml")).unwrap();
    let n: f64 = sc.axes().iter().map(|a| a.count as f64).product();
    assert!((5.3e8..5.5e8).contains(&n), "{n}");
    let need = confmap::engine::memory_needed(&sc, &Default::default());
    assert!(need as f64 > n, "{need} B for {n} configurations");
    s.refused(
        &["build", "scene.toml", "--backend", "cpu"],
        &[("CONFMAP_MEMORY_LIMIT", "256M")],
        &["scene.toml", "MiB"],
    );
}

// --- drive: scenarios ------------------------------------------------------------------------

const SCENARIO: &str = r#"dt = 0.001
duration = 2.0
start = [0.0, 10.0]
elevation_range = [-10.0, 60.0]
barrier = [1.0, 1.0]

[limits]
velocity = [57.3, 57.3]
acceleration = [114.6, 114.6]
jerk = [2000.0, 2000.0]

[[obstacle]]
traverse = [20.0, 25.0]
elevation = [-10.0, 30.0]

[command]
kind = "steps"
steps = [[0.0, 0.0, 0.0]]
"#;

fn scenario(from: &str, to: &str) -> String {
    assert!(SCENARIO.contains(from), "{from}");
    SCENARIO.replacen(from, to, 1)
}

fn drive_refused(s: &Sandbox, text: &str, extra: &[&str], env: &[(&str, &str)], needles: &[&str]) {
    s.write("run.toml", text);
    let mut args = vec!["drive", "run.toml", "-o", "run.csv"];
    args.extend(extra);
    let mut n = vec!["run.toml"];
    n.extend(needles);
    s.refused(&args, env, &n);
}

#[test]
fn drive_refuses_a_start_inside_a_permanent_obstacle() {
    let s = Sandbox::new();
    drive_refused(
        &s,
        &scenario("start = [0.0, 10.0]", "start = [22.0, 10.0]"),
        &[],
        &[],
        &["obstacle[0]", "inside"],
    );
    // Active before t = 0 counts as permanent.
    let before = scenario(
        "elevation = [-10.0, 30.0]",
        "elevation = [-10.0, 30.0]\nactive_from = -1.0",
    )
    .replace("start = [0.0, 10.0]", "start = [22.0, 10.0]");
    drive_refused(&s, &before, &[], &[], &["obstacle[0]", "inside"]);
}

#[test]
fn drive_counts_a_hatch_opening_around_the_turret_as_emergency_not_collision() {
    let s = Sandbox::new();
    s.write(
        "run.toml",
        scenario(
            "elevation = [-10.0, 30.0]",
            "elevation = [-10.0, 30.0]\nactive_from = 0.5",
        )
        .replace("start = [0.0, 10.0]", "start = [22.0, 10.0]"),
    );
    let (code, out, err) = run(&s.dir, &["drive", "run.toml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["collided"], false, "{v}");
    assert!(v["emergency_steps"].as_u64().unwrap() > 0, "{v}");
}

#[test]
fn drive_refuses_non_finite_and_degenerate_scenarios() {
    let s = Sandbox::new();
    let nan = scenario(
        "elevation = [-10.0, 30.0]",
        "elevation = [-10.0, 30.0]\nactive_from = nan",
    );
    drive_refused(&s, &nan, &[], &[], &["obstacle[0].active_from", "NaN"]);
    drive_refused(
        &s,
        &scenario("duration = 2.0", "duration = 0.0004"),
        &[],
        &[],
        &["duration", "no control step"],
    );
    drive_refused(
        &s,
        &scenario("start = [0.0, 10.0]", "start = [0.0, 10.0, 3.0]"),
        &[],
        &[],
        &["start", "3 values"],
    );
    drive_refused(
        &s,
        &scenario(
            "steps = [[0.0, 0.0, 0.0]]",
            "steps = [[0.0, 0.0, 0.0, 1.0]]",
        ),
        &[],
        &[],
        &["command.steps[0]", "4 values"],
    );
    drive_refused(
        &s,
        &scenario(
            "acceleration = [114.6, 114.6]",
            "acceleration = [1e-300, 114.6]",
        ),
        &[],
        &[],
        &["limits.acceleration[0]", "accepted range"],
    );
    drive_refused(
        &s,
        &scenario("dt = 0.001", "dt = 1e-320"),
        &[],
        &[],
        &["dt"],
    );
}

#[test]
fn drive_plot_of_too_many_steps_is_refused_up_front() {
    let s = Sandbox::new();
    // 10⁸ steps with --plot: ≈ 12 GiB of rows, over a 1 GiB budget.
    let long = scenario("duration = 2.0", "duration = 100000.0");
    drive_refused(
        &s,
        &long,
        &["--plot", "run.png"],
        &[("CONFMAP_MEMORY_LIMIT", "1G")],
        &[
            "--plot of 100000000 control steps",
            "refused before allocating",
        ],
    );
}

#[test]
fn a_memory_budget_that_is_not_a_size_is_refused_before_any_work() {
    let s = Sandbox::new();
    s.write("scene.toml", SCENE);
    for bad in ["8GB", "lots", "1.5G", "-1"] {
        s.refused(
            &["build", "scene.toml", "--backend", "cpu"],
            &[("CONFMAP_MEMORY_LIMIT", bad)],
            &["CONFMAP_MEMORY_LIMIT", bad, "not a size"],
        );
    }
    // The units people write are understood (a build that fits runs).
    for good in ["8GiB", "8G", "8589934592"] {
        let (code, _, err) = run_env(
            &s.dir,
            &[
                "build",
                "scene.toml",
                "--backend",
                "cpu",
                "-o",
                "out.cspace",
            ],
            &[("CONFMAP_MEMORY_LIMIT", good)],
        );
        assert_eq!(code, 0, "{good}: {err}");
    }
}

// --- precision (issue 25, item 6) -------------------------------------------------------------

/// The arm scene with everything (pivots, both bodies) moved by `dx` mm along x.
fn shifted(dx: f64) -> String {
    SCENE
        .replace(
            "pivot = [0.0, 0.0, 0.0]",
            &format!("pivot = [{dx:e}, 0.0, 0.0]"),
        )
        .replace(
            "translate = [5.0, 0.0, 10.0]",
            &format!("translate = [{:e}, 0.0, 10.0]", dx + 5.0),
        )
        .replace(
            "translate = [0.0, 0.0, 25.0]",
            &format!("translate = [{dx:e}, 0.0, 25.0]"),
        )
}

#[test]
fn scenes_far_from_the_origin_give_the_same_bits_or_a_refusal() {
    let s = Sandbox::new();
    let bits = |name: &str, text: &str| {
        s.write(name, text);
        let out = format!("{name}.cspace");
        let (code, _, err) = run(&s.dir, &["build", name, "--backend", "cpu", "-o", &out]);
        assert_eq!(code, 0, "{name}: {err}");
        confmap::cspace::CSpaceFile::read(&s.dir.join(&out))
            .unwrap()
            .occupancy
    };
    let at_origin = bits("origin.toml", SCENE);
    assert!(
        at_origin.count_ones() > 0,
        "the arm touches the floor somewhere"
    );
    // 10 m away: f32 still resolves ~1 µm, so every bit is the same.
    assert_eq!(
        bits("near.toml", &shifted(1e4)),
        at_origin,
        "10 m from the origin"
    );
    // 10⁷ km away (and 100 km): f32 resolves only metres (or ~1 cm): refused, naming what and
    // how far, never a file with silently different bits.
    for dx in [1e10, 1e8] {
        s.write("far.toml", shifted(dx));
        s.refused(
            &["build", "far.toml", "--backend", "cpu", "-o", "far.cspace"],
            &[],
            &[
                "far.toml",
                "from the scene's origin",
                "f32",
                "safe_distance",
            ],
        );
        // verify reads the same scene: it refuses too instead of agreeing with wrong bits.
        s.refused(
            &["verify", "far.toml", "origin.toml.cspace"],
            &[],
            &["from the scene's origin"],
        );
    }
}

#[test]
fn environment_variables_are_parsed_strictly_before_any_work() {
    let s = Sandbox::new();
    s.write("scene.toml", SCENE);
    for (var, bad) in [
        ("RAYON_NUM_THREADS", "lots"),
        ("RAYON_NUM_THREADS", "99999999"),
        ("RAYON_NUM_THREADS", "-1"),
        ("CONFMAP_PROGRESS_INTERVAL_S", "NaN"),
        ("CONFMAP_PROGRESS_INTERVAL_S", "0"),
        ("CONFMAP_SLAB", "many"),
        ("CONFMAP_TEST_SLOW_WRITE_MS", "1e9"),
    ] {
        s.refused(
            &["build", "scene.toml", "--backend", "cpu"],
            &[(var, bad)],
            &[var, bad],
        );
    }
    let long = "9".repeat(100_000);
    let err = s.refused(
        &["build", "scene.toml", "--backend", "cpu"],
        &[("RAYON_NUM_THREADS", &long)],
        &["RAYON_NUM_THREADS"],
    );
    assert!(
        err.len() < 400,
        "echoed input is capped: {} bytes",
        err.len()
    );
    let (code, _, err) = run_env(
        &s.dir,
        &["build", "scene.toml", "--backend", "cpu", "-o", "t.cspace"],
        &[("RAYON_NUM_THREADS", "1")],
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn the_budget_is_the_process_limit_too_not_only_memavailable() {
    let s = Sandbox::new();
    // 4.04 G configurations: about 4.8 GiB, refused under a 2 GiB `ulimit -v` with exit 2
    // naming that limit (before issue 25 it read MemAvailable only and died of SIGABRT).
    let huge = patched("max = 330.0\nstep = 30.0", "max = 359.995\nstep = 0.005").replace(
        "min = -30.0\nmax = 30.0\nstep = 15.0",
        "min = -28.0555\nmax = 28.0555\nstep = 0.001",
    );
    s.write("scene.toml", &huge);
    let bin = env!("CARGO_BIN_EXE_confmap");
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -v 2097152 && exec '{bin}' build scene.toml --backend cpu"
        ))
        .current_dir(&s.dir)
        .env_remove("CONFMAP_MEMORY_LIMIT")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("ulimit -v"), "names the limit: {err}");
}

#[test]
fn echoed_input_is_capped() {
    let s = Sandbox::new();
    // A 10 MB key: the TOML error quotes its line, cut to a few hundred characters.
    s.write("scene.toml", format!("{} = 1\n", "k".repeat(10_000_000)));
    let err = s.refused(
        &["build", "scene.toml"],
        &[],
        &["scene.toml", "more characters"],
    );
    assert!(
        err.len() < 5000,
        "{} bytes (each line at most 1000 characters)",
        err.len()
    );
}
