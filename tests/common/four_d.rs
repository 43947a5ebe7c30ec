//! A synthetic 4-D C-space for the master–slave tests (tests/damp_drive.rs,
//! tests/export_controller.rs).
#![allow(dead_code)]

use std::path::Path;

use confmap::cspace::{Axis, Bitmap, CSpaceFile, Grid};

/// A 4-D C-space t1, e1, t2, e2 (5° grid) whose t2/e2 section depends on the slave (t1, e1):
/// a lower-hang block under turret 1's barrel direction, fixed blocks elsewhere.
pub fn synthetic_4d(path: &Path) {
    let t = |n: &str| Axis {
        name: n.into(),
        min: 0.0,
        step: 5.0,
        count: 72,
        wrap: true,
    };
    let e = |n: &str| Axis {
        name: n.into(),
        min: -10.0,
        step: 5.0,
        count: 15,
        wrap: false,
    };
    let axes = vec![t("t1"), e("e1"), t("t2"), e("e2")];
    let grid = Grid::new(axes.clone());
    let mut occ = Bitmap::new(grid.len());
    for i in 0..grid.len() {
        let idx = grid.unindex(i);
        let a = grid.angles(&idx);
        let (t1, e1, t2, e2) = (a[0], a[1], a[2], a[3]);
        let d = |x: f64, y: f64| ((x - y + 540.0) % 360.0) - 180.0;
        let hit = (d(t2, t1 + 180.0).abs() <= 10.0 && e2 <= e1 - 4.0) // turret 1's barrel
            || ((d(t2, 90.0)).abs() <= 7.0 && e2 >= 45.0) // an upper-hang block
            || ((d(t2, 300.0)).abs() <= 5.0 && e2 <= 5.0); // a lower-hang block
        occ.set(i, hit);
    }
    CSpaceFile::new("synthetic-double", "", 5.0, None, 100.0, axes, occ, None)
        .write(path)
        .unwrap();
}
