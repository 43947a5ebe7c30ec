//! `drive --plot RUN.png`: the C-space trajectory over the obstacles (like thesis Fig. 4.21) and
//! speed, acceleration and jerk against time per axis (like Fig. 4.19), drawn with
//! [`crate::render`].

use std::path::Path;

use super::obstacle::Obstacle;
use super::scenario::Scenario;
use super::sim::Row;
use crate::error::Result;
use crate::render::{
    angle_ticks, colormap, line_chart, nice_ticks, AxesStyle, Canvas, Frame, Series,
};

/// Most points per time-plot curve: longer runs keep each bucket's minimum and maximum, so
/// spikes stay visible.
const MAX_POINTS: usize = 1500;

/// One quantity of the run per axis index.
type PerAxis<'a> = Box<dyn Fn(usize) -> Vec<f64> + 'a>;

/// Draw the run into `path` (PNG, written atomically).
pub fn plot(sc: &Scenario, obstacles: &[Obstacle], rows: &[Row], path: &Path) -> Result<()> {
    let (w, h) = (1200, 1260);
    let mut c = Canvas::new(w, h, colormap::BACKGROUND);
    let er = sc.elevation_range;

    // the C-space: traverse across, elevation up; obstacles, limits, trajectory
    let st = AxesStyle::new("traverse [deg]", "elevation [deg]", "");
    let left = st.left_margin("-180");
    let f = Frame::new(
        left,
        30,
        w as i32 - left - 30,
        470,
        (-180.0, 180.0),
        (er[0], er[1]),
    );
    let (x0, y0) = f.map(-180.0, er[0]);
    let (x1, y1) = f.map(180.0, er[1]);
    c.fill_box(x0, y1, x1, y0, colormap::FREE);
    for o in obstacles.iter().filter(|o| !o.elv_limit) {
        let col = if o.active_from.is_finite() {
            colormap::TARGET
        } else {
            colormap::OCCUPIED
        };
        let (a0, b0) = f.map(o.rect.t[0], o.rect.e[1]);
        let (a1, b1) = f.map(o.rect.t[1], o.rect.e[0]);
        c.fill_box(a0, b0, a1, b1, col);
    }
    let mut seg: Vec<(f64, f64)> = vec![f.map(sc.start[0], sc.start[1])];
    let mut prev = sc.start[0];
    for r in rows.iter().step_by((rows.len() / 20_000).max(1)) {
        if (r.pos[0] - prev).abs() > 180.0 {
            c.polyline(&seg, 2.0, colormap::PATH); // wrapped at ±180°
            seg.clear();
        }
        seg.push(f.map(r.pos[0], r.pos[1]));
        prev = r.pos[0];
    }
    c.polyline(&seg, 2.0, colormap::PATH);
    let (sx, sy) = f.map(sc.start[0], sc.start[1]);
    c.disc(sx, sy, 5.0, colormap::START);
    if let Some(r) = rows.last() {
        let (ex, ey) = f.map(r.pos[0], r.pos[1]);
        c.disc(ex, ey, 5.0, colormap::INK);
    }
    f.draw_axes(
        &mut c,
        &st,
        &angle_ticks(-180.0, 180.0, 12),
        &nice_ticks(er[0], er[1], 8),
    );
    c.text(
        f.left,
        8,
        "C-space trajectory (start green, end black; hatches orange)",
        1,
        colormap::INK,
    );

    // time plots: speed, acceleration, jerk per axis
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let jerk = |a: usize| -> Vec<f64> {
        let mut prev = 0.0;
        rows.iter()
            .map(|r| {
                let j = (r.acc[a] - prev) / sc.dt;
                prev = r.acc[a];
                j
            })
            .collect()
    };
    let quantities: [(&str, &str, PerAxis); 3] = [
        (
            "speed",
            "[deg/s]",
            Box::new(|a| rows.iter().map(|r| r.vel[a]).collect()),
        ),
        (
            "acceleration",
            "[deg/s/s]",
            Box::new(|a| rows.iter().map(|r| r.acc[a]).collect()),
        ),
        ("jerk", "[deg/s/s/s]", Box::new(jerk)),
    ];
    let names = ["traverse", "elevation"];
    let (pw, ph) = (w as i32 / 2, 220);
    for (qi, (q, unit, get)) in quantities.iter().enumerate() {
        for (a, name) in names.iter().enumerate() {
            let v = get(a);
            let pts = envelope(&t, &v);
            let st = AxesStyle::new("time [s]", &format!("{name} {q} {unit}"), "");
            let lm = st.left_margin("-2000.0");
            let top = 560 + qi as i32 * (ph + 10);
            line_chart(
                &mut c,
                a as i32 * pw + lm,
                top,
                pw - lm - 20,
                ph - st.bottom_margin() - 10,
                &[Series {
                    label: "",
                    color: colormap::PATH,
                    points: &pts,
                }],
                &st,
                None,
                None,
            );
        }
    }
    c.save(path)
}

/// `(t, v)` points, at most [`MAX_POINTS`], keeping each bucket's extremes.
fn envelope(t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    if t.len() <= MAX_POINTS {
        return t.iter().copied().zip(v.iter().copied()).collect();
    }
    let per = t.len().div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for (tc, vc) in t.chunks(per).zip(v.chunks(per)) {
        let (mut lo, mut hi) = (0, 0);
        for k in 0..vc.len() {
            if vc[k] < vc[lo] {
                lo = k;
            }
            if vc[k] > vc[hi] {
                hi = k;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push((tc[a], vc[a]));
        if b != a {
            out.push((tc[b], vc[b]));
        }
    }
    out
}
