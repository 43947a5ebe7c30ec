//! The two-joint arm over a fixed plate that the CLI and hostile-input/output tests build:
//! one copy of its scene text and plate mesh.
#![allow(dead_code)]

/// The plate: a 20 mm square of two facets (ASCII STL).
pub const PLATE_STL: &str = "solid b
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 20 0 0
vertex 0 20 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex 20 0 0
vertex 20 20 0
vertex 0 20 0
endloop
endfacet
endsolid b
";

/// A two-joint arm (`j1` about y, wrapping, 30° steps; `j2` about x, ±30°, 15° steps) with a
/// plate `link` on `j2` over a fixed plate `floor`; meshes `plate.stl`. Named "arm".
pub const ARM_SCENE: &str = r#"name = "arm"
safe_distance = 2.0
point_spacing = 2.0

[[joint]]
name = "j1"
parent = "world"
axis = [0.0, 1.0, 0.0]
pivot = [0.0, 0.0, 0.0]
min = 0.0
max = 330.0
step = 30.0
wrap = true

[[joint]]
name = "j2"
parent = "j1"
axis = [1.0, 0.0, 0.0]
pivot = [0.0, 0.0, 0.0]
min = -30.0
max = 30.0
step = 15.0

[[body]]
name = "link"
joint = "j2"
mesh = "plate.stl"
translate = [5.0, 0.0, 10.0]

[[body]]
name = "floor"
joint = "world"
mesh = "plate.stl"
translate = [0.0, 0.0, 25.0]
"#;

/// [`ARM_SCENE`] named `name`.
pub fn arm_scene_named(name: &str) -> String {
    ARM_SCENE.replacen("name = \"arm\"", &format!("name = {name:?}"), 1)
}
