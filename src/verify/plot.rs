//! `verify --path … --plot PROFILE.png`: surface clearance along the path against time, with
//! δ drawn and the minimum marked (like thesis Figs. 2.20 and 3.18), through
//! [`crate::render::line_chart`].

use std::path::Path;

use super::path::PathReport;
use crate::error::Result;
use crate::render::{colormap, line_chart, AxesStyle, Canvas, Series};

/// Draw the clearance profile `(t, mm)` and the report's minimum into `out` (PNG, atomic).
pub fn plot(profile: &[(f64, f64)], report: &PathReport, out: &Path) -> Result<()> {
    let (w, h) = (1000u32, 420u32);
    let mut c = Canvas::new(w, h, colormap::BACKGROUND);
    let st = AxesStyle::new("time [s]", "surface clearance [mm]", "");
    let left = st.left_margin("100.0");
    let (t0, t1) = profile
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (t0, t1) = if t1 > t0 {
        (t0, t1)
    } else {
        (t0 - 1.0, t0 + 1.0)
    };
    let delta = [(t0, report.safe_distance), (t1, report.safe_distance)];
    let min = [(report.at_t_s, report.min_clearance_mm)];
    let title = format!(
        "min {:.3} mm at t = {:.3} s{}{}",
        report.min_clearance_mm,
        report.at_t_s,
        report
            .pair
            .as_ref()
            .map_or(String::new(), |p| format!(" ({}-{})", p[0], p[1])),
        if report.collides { " - COLLIDES" } else { "" }
    );
    let top = 30;
    let f = line_chart(
        &mut c,
        left,
        top,
        w as i32 - left - 20,
        h as i32 - top - st.bottom_margin() - 10,
        &[
            Series {
                label: "clearance",
                color: colormap::PATH,
                points: profile,
            },
            Series {
                label: "safe distance",
                color: colormap::OCCUPIED,
                points: &delta,
            },
        ],
        &st,
        Some((t0, t1)),
        Some((
            0.0,
            profile
                .iter()
                .map(|p| p.1)
                .fold(report.safe_distance * 2.0, f64::max)
                * 1.05,
        )),
    );
    let (x, y) = f.map(min[0].0, min[0].1);
    c.disc(x, y, 4.0, colormap::TARGET);
    c.text(left, 8, &title, 1, colormap::INK);
    c.save_png(out)
}
