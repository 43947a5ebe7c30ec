//! Every WGSL stage validates with naga (the version wgpu 30.0.2 uses), with no adapter
//! needed; the shared structs have the sizes of their `#[repr(C)]` Rust twins.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::Path;

const STAGES: &[&str] = &["pair_query"];

fn source(stage: &str) -> String {
    let common = std::fs::read_to_string("shaders/common.wgsl").unwrap();
    let s = std::fs::read_to_string(Path::new("shaders").join(format!("{stage}.wgsl"))).unwrap();
    format!("{common}\n{s}")
}

fn validate(src: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(src).map_err(|e| e.emit_to_string(src))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(src))?;
    Ok(module)
}

#[test]
fn every_stage_validates() {
    for stage in STAGES {
        if let Err(e) = validate(&source(stage)) {
            panic!("shaders/{stage}.wgsl does not validate:\n{e}");
        }
    }
    // Every file in shaders/ is a stage or common.wgsl.
    for f in std::fs::read_dir("shaders").unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().to_string();
        let stem = name.trim_end_matches(".wgsl");
        assert!(
            stem == "common" || STAGES.contains(&stem),
            "{name} is not listed as a stage"
        );
    }
}

#[test]
fn a_broken_shader_fails_validation() {
    let src = source("pair_query").replace("fn config_of(v: u32)", "fn config_of(v: f32)");
    assert!(validate(&src).is_err(), "a type error must be caught");
    let src = source("pair_query").replace("let d0 = ", "let target = ");
    assert!(validate(&src).is_err(), "`target` is reserved in WGSL");
}

/// Byte sizes of the shared structs as naga lays them out.
#[test]
fn shared_structs_match_rust() {
    let module = validate(&source("pair_query")).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let want = [
        ("Node", 32u32),
        ("Capsule", 32),
        ("Pose", 64),
        ("PairParams", 160),
    ];
    for (name, size) in want {
        let (h, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("struct {name} missing"));
        assert_eq!(layouter[h].size, size, "WGSL struct {name}");
    }
    #[cfg(feature = "gpu")]
    {
        assert_eq!(std::mem::size_of::<confmap::gpu::structs::GpuPose>(), 64);
        assert_eq!(
            std::mem::size_of::<confmap::gpu::structs::PairParams>(),
            160
        );
    }
    assert_eq!(
        std::mem::size_of::<confmap::engine::sphere_tree::Node>(),
        32
    );
    assert_eq!(std::mem::size_of::<confmap::engine::capsule::Capsule>(), 32);
}

#[test]
fn shared_structs_say_keep_in_sync() {
    let common = std::fs::read_to_string("shaders/common.wgsl").unwrap();
    for rust in ["sphere_tree.rs", "capsule.rs", "src/gpu/structs.rs"] {
        assert!(
            common.contains(rust),
            "common.wgsl does not point to {rust}"
        );
    }
    for f in [
        "src/engine/sphere_tree.rs",
        "src/engine/capsule.rs",
        "src/gpu/structs.rs",
    ] {
        let s = std::fs::read_to_string(f).unwrap();
        assert!(
            s.contains("Keep in sync") && s.contains("common.wgsl"),
            "{f}"
        );
    }
}

#[cfg(feature = "gpu")]
#[test]
fn constants_match_rust() {
    // The kernels loop over leaves with fixed trip counts: a WGSL LEAF_SIZE below the CPU's
    // would silently skip points.
    let src = source("common");
    let want = [
        ("LEAF_SIZE", confmap::gpu::GPU_LEAF_SIZE.to_string()),
        ("STACK", confmap::engine::query::STACK.to_string()),
        ("CODE_COLLIDE", confmap::engine::CODE_COLLIDE.to_string()),
        ("CODE_BAND", confmap::engine::CODE_BAND.to_string()),
        ("CODE_DEEP", confmap::engine::CODE_DEEP.to_string()),
        (
            "STATS_WORDS",
            confmap::gpu::structs::STATS_WORDS.to_string(),
        ),
        ("CODE_SHIFT", confmap::gpu::structs::CODE_SHIFT.to_string()),
    ];
    for (name, v) in want {
        let line = format!("const {name}: u32 = {v}u;");
        assert!(src.contains(&line), "shaders/common.wgsl lacks `{line}`");
    }
    assert!(
        src.contains(&format!(
            "const BAND_MM: f32 = {:e};",
            confmap::engine::query::BAND_MM
        )),
        "BAND_MM differs"
    );
    // Issue 20: a lane's save slot, header and stack, sized alike on both sides.
    assert!(
        source("pair_query").contains("const SLOT_WORDS: u32 = 8u + 3u * STACK;")
            && confmap::gpu::structs::SLOT_WORDS == 8 + 3 * confmap::engine::query::STACK,
        "SLOT_WORDS differs between shaders/pair_query.wgsl and gpu::structs"
    );
    for (name, v) in [
        ("SEG_REL_SLACK", confmap::engine::capsule::SEG_REL_SLACK),
        ("SEG_ABS_SLACK", confmap::engine::capsule::SEG_ABS_SLACK),
    ] {
        let line = format!("const {name}: f32 = {v:e};");
        assert!(src.contains(&line), "shaders/common.wgsl lacks `{line}`");
    }
}

/// Issue 9: the kernels must be structured by construction: no `return` inside a loop body
/// (every exit rides in the loop condition) and every push checked against STACK.
#[test]
fn kernels_have_no_return_inside_loops() {
    let src = source("pair_query");
    let mut depth_loop: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    for (n, line) in src.lines().enumerate() {
        let l = line.trim();
        if l.starts_with("//") {
            continue;
        }
        if l.starts_with("while ") || l.starts_with("for ") || l.starts_with("loop ") {
            depth_loop.push(depth);
        }
        if l.starts_with("return") && !depth_loop.is_empty() {
            panic!("pair_query.wgsl line {}: `return` inside a loop", n + 1);
        }
        depth += l.matches('{').count();
        depth = depth.saturating_sub(l.matches('}').count());
        while depth_loop.last().is_some_and(|&d| depth <= d) {
            depth_loop.pop();
        }
    }
    assert!(
        src.matches("sp + 2u <= STACK").count() >= 2,
        "every traversal checks its pushes against STACK"
    );
}
