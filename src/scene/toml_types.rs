//! The scene file as typed by the user (contract §1); unknown fields are refused.

use serde::Deserialize;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SceneToml {
    pub name: String,
    pub safe_distance: f64,
    pub point_spacing: Option<f64>,
    pub clearance_cap: Option<f64>,
    #[serde(default)]
    pub joint: Vec<JointToml>,
    #[serde(default)]
    pub body: Vec<BodyToml>,
    #[serde(default)]
    pub ignore: Vec<IgnoreToml>,
    #[serde(default)]
    pub cspace: Vec<GroupToml>,
    /// Contract §7.
    #[serde(default)]
    pub robot: Vec<super::robot::RobotToml>,
    #[serde(default)]
    pub packages: std::collections::BTreeMap<String, String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct JointToml {
    pub name: String,
    pub parent: String,
    /// Exactly 3 values (checked in `bounds::vec3`, so a wrong length is named, not truncated).
    pub axis: Vec<f64>,
    pub pivot: Vec<f64>,
    pub min: f64,
    pub max: f64,
    pub step: f64,
    #[serde(default)]
    pub wrap: bool,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct BodyToml {
    pub name: String,
    pub joint: String,
    pub mesh: Option<String>,
    pub points: Option<String>,
    pub translate: Option<Vec<f64>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct IgnoreToml {
    pub a: String,
    pub b: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct GroupToml {
    pub name: String,
    pub joints: Vec<String>,
}
