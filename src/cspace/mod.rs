//! The C-space as data: grid axes, the packed occupancy bitmap, and the `.cspace` file
//! (contract §2). Everything downstream (planner, exports, master–slave) reads these.

pub mod axis;
pub mod bitmap;
pub mod file;
pub mod grid;

pub use axis::Axis;
pub use bitmap::Bitmap;
pub use file::{CSpaceFile, Header, SectionInfo};
pub use grid::Grid;
