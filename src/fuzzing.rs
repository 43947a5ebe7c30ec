//! Entry points of the fuzz targets (`fuzz/`, issue 15) and of the corpus replay test
//! (`tests/fuzz_corpus.rs`): each takes untrusted bytes through one input reader. Any result is
//! fine; a panic, a hang or an allocation beyond the memory budget is a bug.

use std::path::Path;

use crate::cspace::CSpaceFile;
use crate::damp::{sim, Scenario};
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Folder that `.cspace` paths inside fuzzed scenarios resolve against: never created.
const NOWHERE: &str = "/nonexistent/confmap-fuzz";

/// Most control steps a fuzzed scenario is simulated for.
pub const MAX_FUZZ_STEPS: f64 = 2000.0;

fn text(bytes: &[u8]) -> Result<&str> {
    std::str::from_utf8(bytes).map_err(|_| Error::input("not UTF-8"))
}

/// A mesh (format from `path`'s extension) from bytes.
pub fn mesh(path: &Path, bytes: &[u8]) -> Result<usize> {
    crate::scene::mesh::mesh_from_bytes(path, bytes).map(|t| t.len())
}

/// A point cloud (format from `path`'s extension) from bytes.
pub fn points(path: &Path, bytes: &[u8]) -> Result<usize> {
    crate::scene::mesh::points_from_bytes(path, bytes).map(|p| p.len())
}

/// The folder fuzzed scenes resolve meshes against: created once per process with a small mesh
/// (`plate.stl`, `plate.obj`) and cloud (`cloud.xyz`), so fuzzing reaches sampling and pairs.
fn scene_dir() -> &'static Path {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("confmap-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&d);
        let _ = std::fs::write(d.join("plate.stl"), PLATE_STL);
        let _ = std::fs::write(
            d.join("plate.obj"),
            "v 0 0 0\nv 20 0 0\nv 0 20 0\nf 1 2 3\n",
        );
        let _ = std::fs::write(d.join("cloud.xyz"), "0 0 0\n1 0 0\n0 1 0\n");
        d
    })
}

const PLATE_STL: &str = "solid b\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 20 0 0\n\
vertex 0 20 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 20 0 0\nvertex 20 20 0\n\
vertex 0 20 0\nendloop\nendfacet\nendsolid b\n";

/// A scene file from bytes; on success also its grid estimate (what `build` checks first).
pub fn scene(bytes: &[u8]) -> Result<u64> {
    let sc = Scene::parse(text(bytes)?, Path::new("fuzz.toml"), scene_dir())?;
    Ok(crate::engine::memory_needed(&sc, &Default::default()))
}

/// A scenario from bytes; accepted ones run for at most [`MAX_FUZZ_STEPS`] steps.
pub fn scenario(bytes: &[u8]) -> Result<usize> {
    let mut sc = Scenario::parse(text(bytes)?, Path::new(NOWHERE))?;
    sc.duration = sc.duration.min(MAX_FUZZ_STEPS * sc.dt);
    sim::run(&sc, Default::default(), |_| {}).map(|s| s.steps)
}

/// A `.cspace` file from bytes.
pub fn cspace(bytes: &[u8]) -> Result<usize> {
    CSpaceFile::parse(bytes).map(|f| f.configs())
}

/// A URDF from bytes: its link and joint count.
pub fn urdf(bytes: &[u8]) -> Result<usize> {
    crate::scene::urdf::Urdf::parse(Path::new("fuzz.urdf"), text(bytes)?)
        .map(|u| u.links.len() + u.joints.len())
}

/// The URDF an SRDF is fuzzed against: a root with two children, so `disable_collisions`
/// can name real links.
const SRDF_ROBOT: &str = r#"<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
<joint name="ja" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="jb" type="fixed"><parent link="base"/><child link="b"/></joint></robot>"#;

/// An SRDF from bytes, against [`SRDF_ROBOT`]: the disabled pair count.
pub fn srdf(bytes: &[u8]) -> Result<usize> {
    let u = crate::scene::urdf::Urdf::parse(Path::new("r.urdf"), SRDF_ROBOT)?;
    crate::scene::urdf::parse_srdf(Path::new("fuzz.srdf"), text(bytes)?, &u).map(|p| p.len())
}

/// A path CSV from bytes, for the axes `t1,e1,t2,e2` (the double turret's), every column needed.
pub fn path_csv(bytes: &[u8]) -> Result<usize> {
    let axes: Vec<crate::cspace::Axis> = ["t1", "e1", "t2", "e2"]
        .iter()
        .map(|n| crate::cspace::Axis {
            name: n.to_string(),
            min: -180.0,
            step: 2.0,
            count: 180,
            wrap: true,
        })
        .collect();
    crate::export::path_csv::PathCsv::parse(text(bytes)?, "fuzz.csv", &axes, &[0, 1, 2, 3])
        .map(|p| p.rows.len())
}

/// Replay one corpus file through the reader its folder names (`scene_toml`, `mesh_stl`,
/// `mesh_obj`, `mesh_ply`, `points_xyz`, `cspace_file`, `scenario_toml`, `urdf`, `srdf`,
/// `path_csv`; `cli_args` belongs to the command line's `fuzz_args`, a layer above this one).
pub fn replay(target: &str, bytes: &[u8]) -> Option<Result<u64>> {
    let n = |r: Result<usize>| r.map(|x| x as u64);
    Some(match target {
        "scene_toml" => scene(bytes),
        "mesh_stl" => n(mesh(Path::new("f.stl"), bytes)),
        "mesh_obj" => n(mesh(Path::new("f.obj"), bytes)),
        "mesh_ply" => n(mesh(Path::new("f.ply"), bytes)),
        "points_xyz" => {
            let ply = points(Path::new("f.ply"), bytes);
            n(points(Path::new("f.xyz"), bytes)).or(n(ply))
        }
        "cspace_file" => n(cspace(bytes)),
        "scenario_toml" => n(scenario(bytes)),
        "urdf" => n(urdf(bytes)),
        "srdf" => n(srdf(bytes)),
        "path_csv" => n(path_csv(bytes)),
        _ => return None,
    })
}
