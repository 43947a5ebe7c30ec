//! Scenes (contract §1): TOML, meshes, point clouds, sampling, kinematics.
