//! Exports for controllers and people (issue 6, contract §6): a C header + source
//! ([`c`]), NumPy arrays ([`npy`]), PNG pictures ([`png`]) and the master–slave rectangle
//! atlas ([`rects`]), the End Damping controller's data ([`controller`]). Each builds its output in memory and refuses what it cannot do with an
//! [`crate::Error::Input`] before anything is written.

pub mod c;
pub mod controller;
pub mod npy;
pub mod path_csv;
pub mod png;
pub mod rects;
pub mod section;
