//! Regenerates the bundled scenes under `meshes/` (their meshes and scene files):
//! `cargo run --example gen_meshes`.
//!
//! The thesis gives no CAD, only heights and point counts (§2.2 Table 2.2, §3.4, §3.2.3), so
//! the shapes are boxes sized to those figures. The formats vary on purpose (binary and ASCII
//! STL, OBJ, PLY) so every loader is exercised by the bundled scenes.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::fmt::Write as _;
use std::path::Path;

type V = [f32; 3];
type Tri = [V; 3];

/// Largest cell edge [mm] when a box face is cut into a grid: right isosceles cells of this size
/// sample at the lattice spacing the covering guarantee needs for d_m = 5 mm (see
/// `scene::sample`), so the bundled clouds come out near the thesis's point counts.
const CELL: f32 = 11.8;

/// Axis-aligned box `[lo, hi]`, each face cut into a grid of near-square cells, two outward
/// triangles a cell.
fn cuboid(lo: V, hi: V) -> Vec<Tri> {
    let mut out = Vec::new();
    // Each face: fixed axis `f` at value lo/hi, spanned by axes `u`, `v` (right-handed for +f).
    for (f, u, v) in [(0usize, 1usize, 2usize), (1, 2, 0), (2, 0, 1)] {
        for (val, flip) in [(lo[f], true), (hi[f], false)] {
            let nu = ((hi[u] - lo[u]) / CELL).ceil().max(1.0) as usize;
            let nv = ((hi[v] - lo[v]) / CELL).ceil().max(1.0) as usize;
            let pt = |i: usize, j: usize| -> V {
                let mut p = [0.0; 3];
                p[f] = val;
                p[u] = lo[u] + (hi[u] - lo[u]) * i as f32 / nu as f32;
                p[v] = lo[v] + (hi[v] - lo[v]) * j as f32 / nv as f32;
                p
            };
            for i in 0..nu {
                for j in 0..nv {
                    let (a, b, c, d) = (pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j + 1));
                    if flip {
                        out.push([a, c, b]);
                        out.push([a, d, c]);
                    } else {
                        out.push([a, b, c]);
                        out.push([a, c, d]);
                    }
                }
            }
        }
    }
    out
}

fn normal(t: &Tri) -> V {
    let u = [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]];
    let v = [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-30);
    [n[0] / l, n[1] / l, n[2] / l]
}

fn write_stl_binary(path: &Path, tris: &[Tri]) {
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        for v in std::iter::once(normal(t)).chain(t.iter().copied()) {
            for x in v {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, out).unwrap();
}

fn write_stl_ascii(path: &Path, name: &str, tris: &[Tri]) {
    let mut s = format!("solid {name}\n");
    for t in tris {
        let n = normal(t);
        writeln!(
            s,
            "  facet normal {} {} {}\n    outer loop",
            n[0], n[1], n[2]
        )
        .unwrap();
        for v in t {
            writeln!(s, "      vertex {} {} {}", v[0], v[1], v[2]).unwrap();
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    writeln!(s, "endsolid {name}").unwrap();
    std::fs::write(path, s).unwrap();
}

fn write_obj(path: &Path, tris: &[Tri]) {
    let mut s = String::from("# confmap gen_meshes\n");
    for t in tris {
        for v in t {
            writeln!(s, "v {} {} {}", v[0], v[1], v[2]).unwrap();
        }
    }
    for k in 0..tris.len() {
        writeln!(s, "f {} {} {}", 3 * k + 1, 3 * k + 2, 3 * k + 3).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

fn write_ply(path: &Path, tris: &[Tri]) {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment confmap gen_meshes\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        3 * tris.len(),
        tris.len()
    );
    for t in tris {
        for v in t {
            writeln!(s, "{} {} {}", v[0], v[1], v[2]).unwrap();
        }
    }
    for k in 0..tris.len() {
        writeln!(s, "3 {} {} {}", 3 * k, 3 * k + 1, 3 * k + 2).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

/// Turret parts at the origin, barrel along +z at the zero pose (traverse 0°, elevation 0°).
/// Height 305 mm (thesis §2.2); trunnion (elevation pivot) at y = 270.
const TRUNNION_Y: f32 = 270.0;
fn hull() -> Vec<Tri> {
    let mut t = cuboid([-11.8, 0.0, -11.8], [11.8, 246.0, 11.8]); // column
    t.extend(cuboid([-41.3, 246.0, -29.5], [41.3, 305.0, 29.5])); // head, 305 mm high, 305 mm high
    t
}
fn gun() -> Vec<Tri> {
    let mut t = cuboid([-5.9, 264.1, 30.0], [5.9, 275.9, 450.0]); // barrel, 450 mm from trunnion
    t.extend(cuboid([-11.8, 258.2, -17.2], [11.8, 281.8, 30.0])); // breech, inside the head, inside the head
    t
}
fn pole(height: f32) -> Vec<Tri> {
    cuboid([-11.8, 0.0, -11.8], [11.8, height, 11.8])
}
fn wall(height: f32) -> Vec<Tri> {
    cuboid([-75.0, 0.0, -10.0], [75.0, height, 10.0])
}

fn turret_toml(s: &mut String, k: usize, x: f32, step: f32) {
    let emax = 60.0;
    writeln!(
        s,
        "[[joint]]\nname = \"t{k}\"\nparent = \"world\"\naxis = [0.0, 1.0, 0.0]\npivot = [{x:.1}, 0.0, 0.0]\nmin = 0.0\nmax = {:.1}\nstep = {step:.1}\nwrap = true\n",
        360.0 - step
    )
    .unwrap();
    writeln!(
        s,
        "[[joint]]\nname = \"e{k}\"\nparent = \"t{k}\"\naxis = [-1.0, 0.0, 0.0]   # positive elevation raises the barrel\npivot = [{x:.1}, {TRUNNION_Y:.1}, 0.0]\nmin = -10.0\nmax = {emax:.1}\nstep = {step:.1}\n"
    )
    .unwrap();
    writeln!(s, "[[body]]\nname = \"H{k}\"\njoint = \"t{k}\"\nmesh = \"../parts/hull.stl\"\ntranslate = [{x:.1}, 0.0, 0.0]\n").unwrap();
    writeln!(s, "[[body]]\nname = \"G{k}\"\njoint = \"e{k}\"\nmesh = \"../parts/gun.stl\"\ntranslate = [{x:.1}, 0.0, 0.0]\n").unwrap();
}

fn obstacle_toml(s: &mut String, name: &str, mesh: &str, x: f32, z: f32) {
    writeln!(s, "[[body]]\nname = \"{name}\"\njoint = \"world\"\nmesh = \"../parts/{mesh}\"\ntranslate = [{x:.1}, 0.0, {z:.1}]\n").unwrap();
}

fn header(name: &str, what: &str) -> String {
    format!(
        "# {what}\n# Generated by `cargo run --example gen_meshes`; edit that file, not this one.\nname = \"{name}\"\nsafe_distance = 5.0     # δ [mm] (thesis §2.2)\npoint_spacing = 5.0     # d_m [mm]\nclearance_cap = 100.0\n\n"
    )
}

fn double_turret(step: f32, name: &str) -> String {
    let mut s = header(
        name,
        &format!(
            "Double turret after thesis §2.2/§3.2: two turrets, five obstacles, {step}° grid."
        ),
    );
    turret_toml(&mut s, 1, -300.0, step);
    turret_toml(&mut s, 2, 300.0, step);
    for (n, m, x, z) in [
        ("O1", "pole350.obj", -300.0, 300.0),
        ("O2", "pole350.obj", 300.0, 300.0),
        ("O3", "pole350.obj", -300.0, -300.0),
        ("O4", "wall485.ply", 0.0, -360.0),
        ("O5", "pole350.obj", 300.0, -300.0),
    ] {
        obstacle_toml(&mut s, n, m, x, z);
    }
    s
}

/// The triple turret; `groups`: the two aligned pair groups (thesis §3.4), else one joint 6-D
/// C-space (issue 13, W5).
fn triple_turret(groups: bool) -> String {
    let mut s = if groups {
        header(
            "triple-turret",
            "Aligned triple turret after thesis §3.4: three turrets, eight obstacles, 5° grid.",
        )
    } else {
        header(
            "triple-turret-6d",
            "Triple turret of thesis §3.4 as one joint 6-D C-space (the pair scene without groups), 5° grid.",
        )
    };
    for (k, x) in [(1, -600.0), (2, 0.0), (3, 600.0)] {
        turret_toml(&mut s, k, x, 5.0);
    }
    for (n, m, x, z) in [
        ("O1", "pole350.obj", -600.0, -300.0),
        ("O2", "pole250.obj", -300.0, 300.0),
        ("O3", "wall485.ply", 0.0, -360.0),
        ("O4", "pole330.obj", 300.0, 300.0),
        ("O5", "pole350.obj", 600.0, -300.0),
        ("O6", "pole330.obj", -900.0, 0.0),
        ("O7", "pole250.obj", 900.0, 0.0),
        ("O8", "pole350.obj", 300.0, -350.0),
    ] {
        obstacle_toml(&mut s, n, m, x, z);
    }
    if !groups {
        return s;
    }
    s.push_str("[[cspace]]\nname = \"pair12\"\njoints = [\"t1\", \"e1\", \"t2\", \"e2\"]\n\n");
    s.push_str("[[cspace]]\nname = \"pair23\"\njoints = [\"t2\", \"e2\", \"t3\", \"e3\"]\n");
    s
}

/// Dual-arm SCARA after thesis §3.2.3: two planar 2-link arms in one layer, limits Eq. 3.18/3.19,
/// 5° grid → 22×26×22×26. Link lengths are ours (the thesis cites [20] without dimensions).
fn scara() -> String {
    let mut s = header(
        "dual-arm-scara",
        "Dual-arm SCARA after thesis §3.2.3 (limits Eq. 3.18/3.19), 22×26×22×26 grid.",
    );
    let arms = [
        (1, 2, 0.0f32, 80.0, 185.0, -150.0, -25.0),
        (3, 4, 300.0, -5.0, 100.0, 25.0, 150.0),
    ];
    for (a, b, x, min1, max1, min2, max2) in arms {
        writeln!(s, "[[joint]]\nname = \"a{a}\"\nparent = \"world\"\naxis = [0.0, 1.0, 0.0]\npivot = [{x:.1}, 0.0, 0.0]\nmin = {min1:.1}\nmax = {max1:.1}\nstep = 5.0\n").unwrap();
        writeln!(s, "[[joint]]\nname = \"a{b}\"\nparent = \"a{a}\"\naxis = [0.0, 1.0, 0.0]\npivot = [{:.1}, 0.0, 0.0]\nmin = {min2:.1}\nmax = {max2:.1}\nstep = 5.0\n", x + 200.0).unwrap();
        writeln!(s, "[[body]]\nname = \"L{a}\"\njoint = \"a{a}\"\nmesh = \"link.stl\"\ntranslate = [{x:.1}, 0.0, 0.0]\n").unwrap();
        writeln!(s, "[[body]]\nname = \"L{b}\"\njoint = \"a{b}\"\nmesh = \"link.stl\"\ntranslate = [{:.1}, 0.0, 0.0]\n", x + 200.0).unwrap();
    }
    s
}

/// The double turret as a URDF (contract §7), y up like the scene: the same meshes (in mm, so
/// `scale` 0.001) and the same pivots, so it builds bit-identically to `scene.toml`. Mesh
/// origins cancel the joint origins (`0 −0.27 0` under a trunnion at `0 0.27 0`): the
/// placed vertices are then exactly the TOML scene's.
fn double_turret_urdf() -> String {
    let mm = "scale=\"0.001 0.001 0.001\"";
    let mesh = |f: &str| format!("<mesh filename=\"{f}\" {mm}/>");
    let mut s = String::from("<?xml version=\"1.0\"?>\n<!-- Double turret after thesis §2.2/§3.2 as a URDF; written by examples/gen_meshes.rs, edit that file. -->\n<robot name=\"double_turret\">\n  <link name=\"ground\"/>\n");
    for k in 1..=2 {
        writeln!(
            s,
            "  <link name=\"H{k}\">\n    <collision><geometry>{}</geometry></collision>\n  </link>",
            mesh("package://confmap_parts/hull.stl")
        )
        .unwrap();
        writeln!(s, "  <link name=\"G{k}\">\n    <collision><origin xyz=\"0 -0.27 0\"/><geometry>{}</geometry></collision>\n  </link>", mesh("package://confmap_parts/gun.stl")).unwrap();
    }
    let obstacles = [
        ("O1", "package://confmap_parts/pole350.obj", "-0.3 0 0.3"),
        ("O2", "package://confmap_parts/pole350.obj", "0.3 0 0.3"),
        ("O3", "package://confmap_parts/pole350.obj", "-0.3 0 -0.3"),
        ("O4", "../../parts/wall485.ply", "0 0 -0.36"),
        ("O5", "package://confmap_parts/pole350.obj", "0.3 0 -0.3"),
    ];
    for (n, f, _) in obstacles {
        writeln!(
            s,
            "  <link name=\"{n}\">\n    <collision><geometry>{}</geometry></collision>\n  </link>",
            mesh(f)
        )
        .unwrap();
    }
    for (k, x) in [(1, "-0.3"), (2, "0.3")] {
        writeln!(s, "  <joint name=\"t{k}\" type=\"continuous\">\n    <parent link=\"ground\"/><child link=\"H{k}\"/>\n    <origin xyz=\"{x} 0 0\"/><axis xyz=\"0 1 0\"/>\n  </joint>").unwrap();
        writeln!(s, "  <joint name=\"e{k}\" type=\"revolute\">\n    <parent link=\"H{k}\"/><child link=\"G{k}\"/>\n    <origin xyz=\"0 0.27 0\"/><axis xyz=\"-1 0 0\"/>\n    <limit lower=\"-0.2\" upper=\"1.1\" effort=\"0\" velocity=\"1\"/>\n  </joint>").unwrap();
    }
    for (n, _, xyz) in obstacles {
        writeln!(s, "  <joint name=\"fix_{n}\" type=\"fixed\">\n    <parent link=\"ground\"/><child link=\"{n}\"/><origin xyz=\"{xyz}\"/>\n  </joint>").unwrap();
    }
    s.push_str("</robot>\n");
    s
}

/// A scene of the double turret URDF with the grid of `double_turret(step, …)`.
fn double_turret_urdf_scene(step: f32, name: &str) -> String {
    let mut s = header(
        name,
        &format!("Double turret from its URDF (urdf/double_turret.urdf), {step}° grid: builds bit-identically to the TOML scene."),
    );
    s.push_str("[packages]\nconfmap_parts = \"../parts\"\n\n[[robot]]\nname = \"dt\"\nurdf = \"urdf/double_turret.urdf\"\n\n");
    for k in 1..=2 {
        writeln!(s, "[[robot.axis]]\njoint = \"t{k}\"\nmin = 0.0\nmax = {:.1}\nstep = {step:.1}\nwrap = true\n", 360.0 - step).unwrap();
        writeln!(
            s,
            "[[robot.axis]]\njoint = \"e{k}\"\nmin = -10.0\nmax = 60.0\nstep = {step:.1}\n"
        )
        .unwrap();
    }
    s
}

/// A 6-axis arm of our own design as a URDF (z up, metres, as ROS has it): links mix meshes
/// (in metres, no `scale`) and primitives; link_3 has two collision elements (one body).
/// At the zero pose the upper arm stands vertical and the forearm points along +x.
fn arm_urdf() -> String {
    let link = |name: &str, geo: &str| format!("  <link name=\"{name}\">\n{geo}  </link>\n");
    let col = |origin: &str, g: &str| {
        format!("    <collision><origin {origin}/><geometry>{g}</geometry></collision>\n")
    };
    let mut s = String::from("<?xml version=\"1.0\"?>\n<!-- A 6-axis arm for the dual-arm cell; written by examples/gen_meshes.rs, edit that file. -->\n<robot name=\"cell_arm\">\n");
    s += &link(
        "base_link",
        &col(
            "xyz=\"0 0 0.06\"",
            "<cylinder radius=\"0.09\" length=\"0.12\"/>",
        ),
    );
    s += &link(
        "link_1",
        &col(
            "xyz=\"0 0 0\"",
            "<mesh filename=\"package://cell_arm/meshes/shoulder.stl\"/>",
        ),
    );
    s += &link(
        "link_2",
        &col(
            "xyz=\"0 0 0\"",
            "<mesh filename=\"package://cell_arm/meshes/upper_arm.stl\"/>",
        ),
    );
    s += &link(
        "link_3",
        &(col("xyz=\"0 0 0\"", "<sphere radius=\"0.055\"/>")
            + &col(
                "xyz=\"0.16 0 0\" rpy=\"0 1.5707963267948966 0\"",
                "<cylinder radius=\"0.035\" length=\"0.32\"/>",
            )),
    );
    s += &link(
        "link_4",
        &col("xyz=\"0.05 0 0\"", "<box size=\"0.1 0.07 0.07\"/>"),
    );
    s += &link("link_5", &col("xyz=\"0 0 0\"", "<sphere radius=\"0.04\"/>"));
    s += &link(
        "link_6",
        &col("xyz=\"0 0 0\"", "<mesh filename=\"meshes/tool.stl\"/>"),
    );
    s += "  <link name=\"tool0\"/>\n";
    let joints = [
        ("joint_1", "base_link", "link_1", "0 0 0.12", "0 0 1", 2.9),
        ("joint_2", "link_1", "link_2", "0 0 0.18", "0 1 0", 2.0),
        ("joint_3", "link_2", "link_3", "0 0 0.4", "0 1 0", 2.5),
        ("joint_4", "link_3", "link_4", "0.32 0 0", "1 0 0", 3.0),
        ("joint_5", "link_4", "link_5", "0.1 0 0", "0 1 0", 2.0),
        ("joint_6", "link_5", "link_6", "0.04 0 0", "1 0 0", 3.0),
    ];
    for (n, p, c, xyz, axis, lim) in joints {
        writeln!(s, "  <joint name=\"{n}\" type=\"revolute\">\n    <parent link=\"{p}\"/><child link=\"{c}\"/>\n    <origin xyz=\"{xyz}\" rpy=\"0 0 0\"/><axis xyz=\"{axis}\"/>\n    <limit lower=\"-{lim}\" upper=\"{lim}\" effort=\"100\" velocity=\"2\"/>\n  </joint>").unwrap();
    }
    s += "  <joint name=\"flange\" type=\"fixed\">\n    <parent link=\"link_6\"/><child link=\"tool0\"/><origin xyz=\"0.12 0 0\"/>\n  </joint>\n</robot>\n";
    s
}

/// MoveIt-style SRDF of the arm: the pairs `confmap collision-matrix meshes/dual_arm_cell/scene.toml
/// --robot left` proves `Never` over the whole joint ranges (parent–child pairs are skipped by
/// the loader anyway). Until 2026-12-17 this also disabled `link_1`–`link_3` and
/// `link_4`–`link_6`, which collide in parts of the full ranges (not at the cell's held wrists).
fn arm_srdf() -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<!-- written by examples/gen_meshes.rs: the Never pairs of `confmap collision-matrix` -->\n<robot name=\"cell_arm\">\n");
    for (a, b) in [
        ("base_link", "link_2"),
        ("link_3", "link_5"),
        ("link_3", "link_6"),
    ] {
        writeln!(
            s,
            "  <disable_collisions link1=\"{a}\" link2=\"{b}\" reason=\"Never\"/>"
        )
        .unwrap();
    }
    s += "</robot>\n";
    s
}

/// Two arms facing each other 0.8 m apart (URDF z turned to the scene's y by `base_rpy`), the
/// base and shoulder joints as C-space axes, the wrists held.
fn dual_arm_cell() -> String {
    let mut s = String::from("# Dual-arm cell from URDF: two 6-axis arms facing each other, 4 axes, wrists held.\n# Generated by `cargo run --example gen_meshes`; edit that file, not this one.\nname = \"dual-arm-cell\"\nsafe_distance = 10.0    # δ [mm]\npoint_spacing = 8.0     # d_m [mm]; δ ≥ √3/2·d_m (thesis Eq. 2.17)\nclearance_cap = 100.0\n\n[packages]\ncell_arm = \"urdf\"\n\n");
    for (name, x, yaw, hold) in [
        (
            "left",
            -400.0,
            0.0,
            "joint_3 = 20.0\njoint_4 = 30.0\njoint_5 = -20.0",
        ),
        (
            "right",
            400.0,
            180.0,
            "joint_3 = 10.0\njoint_5 = 15.0\njoint_6 = 45.0",
        ),
    ] {
        writeln!(s, "[[robot]]\nname = \"{name}\"\nurdf = \"urdf/arm.urdf\"\nsrdf = \"urdf/arm.srdf\"\nbase_translate = [{x:.1}, 0.0, 0.0]\nbase_rpy = [-90.0, {yaw:.1}, 0.0]   # URDF z up → scene y up\n").unwrap();
        s.push_str("[[robot.axis]]\njoint = \"joint_1\"\nmin = -90.0\nmax = 90.0\nstep = 5.0\n\n[[robot.axis]]\njoint = \"joint_2\"\nmin = -45.0\nmax = 45.0\nstep = 5.0\n\n");
        writeln!(s, "[robot.hold]\n{hold}\n").unwrap();
    }
    s
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes");
    let parts = root.join("parts");
    std::fs::create_dir_all(&parts).unwrap();
    write_stl_binary(&parts.join("hull.stl"), &hull());
    write_stl_ascii(&parts.join("gun.stl"), "gun", &gun());
    for h in [250.0, 330.0, 350.0] {
        write_obj(&parts.join(format!("pole{h}.obj")), &pole(h));
    }
    write_ply(&parts.join("wall485.ply"), &wall(485.0));
    for (dir, file, text) in [
        (
            "double_turret",
            "scene.toml",
            double_turret(2.0, "double-turret"),
        ),
        (
            "double_turret",
            "scene_5deg.toml",
            double_turret(5.0, "double-turret-5deg"),
        ),
        (
            "double_turret",
            "scene_0p5deg.toml",
            double_turret(0.5, "double-turret-0p5deg"),
        ),
        (
            "double_turret",
            "scene_urdf.toml",
            double_turret_urdf_scene(2.0, "double-turret-urdf"),
        ),
        (
            "double_turret",
            "scene_urdf_5deg.toml",
            double_turret_urdf_scene(5.0, "double-turret-urdf-5deg"),
        ),
        (
            "double_turret/urdf",
            "double_turret.urdf",
            double_turret_urdf(),
        ),
        ("triple_turret", "scene.toml", triple_turret(true)),
        ("triple_turret", "scene_6d.toml", triple_turret(false)),
        ("dual_arm_scara", "scene.toml", scara()),
    ] {
        std::fs::create_dir_all(root.join(dir)).unwrap();
        std::fs::write(root.join(dir).join(file), text).unwrap();
    }
    // SCARA link: 200 mm between pivots, 40 mm wide, 30 mm high, rounded ends left square.
    std::fs::create_dir_all(root.join("dual_arm_scara")).unwrap();
    write_stl_binary(
        &root.join("dual_arm_scara").join("link.stl"),
        &cuboid([-20.0, 0.0, -20.0], [220.0, 30.0, 20.0]),
    );
    // Dual-arm cell: arm meshes in metres (ROS convention).
    let cell = root.join("dual_arm_cell");
    std::fs::create_dir_all(cell.join("urdf/meshes")).unwrap();
    std::fs::write(cell.join("scene.toml"), dual_arm_cell()).unwrap();
    std::fs::write(cell.join("urdf/arm.urdf"), arm_urdf()).unwrap();
    std::fs::write(cell.join("urdf/arm.srdf"), arm_srdf()).unwrap();
    let m = cell.join("urdf/meshes");
    write_stl_binary(
        &m.join("shoulder.stl"),
        &cuboid([-0.07, -0.07, 0.0], [0.07, 0.07, 0.18]),
    );
    write_stl_binary(
        &m.join("upper_arm.stl"),
        &cuboid([-0.04, -0.05, -0.03], [0.04, 0.05, 0.43]),
    );
    write_stl_ascii(
        &m.join("tool.stl"),
        "tool",
        &cuboid([0.0, -0.015, -0.015], [0.12, 0.015, 0.015]),
    );
    println!("wrote {}", root.display());
}
