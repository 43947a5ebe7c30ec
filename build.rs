//! Build script: bundles `meshes/` (the scenes and their generated meshes, about 0.5 MB) into the
//! binary, so `confmap` runs its main job from any folder (`confmap scenes`), and records the git
//! commit for `confmap --version`.

use std::path::{Path, PathBuf};

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("manifest dir"));
    let mut files = Vec::new();
    collect(&root, Path::new("meshes"), &mut files);
    files.sort();
    let mut src = String::from(
        "/// Every file under `meshes/` at build time: (path relative to the repository, bytes).\n\
         pub static FILES: &[(&str, &[u8])] = &[\n",
    );
    for f in &files {
        let rel = f.to_str().expect("mesh paths are UTF-8");
        let abs = root.join(f);
        src.push_str(&format!(
            "    ({rel:?}, include_bytes!({:?})),\n",
            abs.to_str().expect("UTF-8 path")
        ));
    }
    src.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("out dir")).join("bundle.rs");
    std::fs::write(&out, src).expect("write bundle.rs");
    println!("cargo:rerun-if-changed=meshes");
    println!("cargo:rerun-if-changed=build.rs");
    git_commit(&root);
}

fn collect(root: &Path, rel: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(root.join(rel)) else {
        return;
    };
    for e in rd.flatten() {
        let p = rel.join(e.file_name());
        match e.file_type() {
            Ok(t) if t.is_dir() => collect(root, &p, out),
            Ok(t) if t.is_file() => out.push(p),
            _ => {}
        }
    }
}

/// `CONFMAP_GIT_COMMIT`: the short commit, or `unknown` outside a git checkout (a crate
/// tarball). Rebuilt when HEAD or the branch it names moves.
fn git_commit(root: &Path) {
    let git = |args: &[&str]| -> Option<String> {
        let o = std::process::Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .filter(|s| !s.is_empty())
    };
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=CONFMAP_GIT_COMMIT={commit}");
    // Only files that exist: a missing one would rerun this script on every build.
    let watch = |p: String| {
        if Path::new(&p).is_file() {
            println!("cargo:rerun-if-changed={p}");
        }
    };
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        watch(format!("{dir}/HEAD"));
    }
    if let (Some(common), Some(r)) = (
        git(&["rev-parse", "--path-format=absolute", "--git-common-dir"]),
        git(&["symbolic-ref", "-q", "HEAD"]),
    ) {
        watch(format!("{common}/{r}"));
        watch(format!("{common}/packed-refs"));
    }
}
