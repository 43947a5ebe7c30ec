//! Plot furniture: a data→pixel [`Frame`], axes with ticks and labels, a colour bar, a legend.

use super::canvas::{Canvas, HAlign, Rgb, VAlign};
use super::colormap::{GRID, INK};
use super::font;

/// A rectangle of the canvas showing data `x` × `y` (y up: `y.0` at the bottom edge).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub left: i32,
    pub top: i32,
    pub width: i32,
    pub height: i32,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Frame {
    /// Frame at pixel rectangle (`left`, `top`, `width`, `height`) showing `x` × `y`.
    pub fn new(left: i32, top: i32, width: i32, height: i32, x: (f64, f64), y: (f64, f64)) -> Self {
        Frame {
            left,
            top,
            width,
            height,
            x,
            y,
        }
    }
    /// Pixel x of data x.
    pub fn px(&self, x: f64) -> f64 {
        self.left as f64 + (x - self.x.0) / (self.x.1 - self.x.0) * self.width as f64
    }
    /// Pixel y of data y (y up).
    pub fn py(&self, y: f64) -> f64 {
        (self.top + self.height) as f64
            - (y - self.y.0) / (self.y.1 - self.y.0) * self.height as f64
    }
    /// Pixel position of a data point.
    pub fn map(&self, x: f64, y: f64) -> (f64, f64) {
        (self.px(x), self.py(y))
    }
    /// Right edge in pixels.
    pub fn right(&self) -> i32 {
        self.left + self.width
    }
    /// Bottom edge in pixels.
    pub fn bottom(&self) -> i32 {
        self.top + self.height
    }

    /// Frame box, outward ticks with labels at `xticks`/`yticks`, and axis labels; with
    /// `grid`, light grid lines at the ticks (draw the data first, then call this).
    pub fn draw_axes(&self, c: &mut Canvas, ax: &AxesStyle, xticks: &[f64], yticks: &[f64]) {
        let s = ax.scale;
        if ax.grid {
            for &t in xticks {
                let x = self.px(t).round() as i32;
                c.fill_rect(x, self.top, 1, self.height, GRID);
            }
            for &t in yticks {
                let y = self.py(t).round() as i32;
                c.fill_rect(self.left, y, self.width, 1, GRID);
            }
        }
        c.stroke_rect(
            self.left - 1,
            self.top - 1,
            self.width + 2,
            self.height + 2,
            1,
            INK,
        );
        let tick = 4 * s;
        let xstep = min_gap(xticks);
        for &t in xticks {
            let x = self.px(t).round() as i32;
            c.fill_rect(x, self.bottom() + 1, 1, tick, INK);
            let lab = format!("{}{}", fmt_tick(t, xstep), ax.unit);
            c.text_at(
                x,
                self.bottom() + tick + 3 * s,
                &lab,
                s,
                HAlign::Center,
                VAlign::Top,
                INK,
            );
        }
        let ystep = min_gap(yticks);
        let mut ylab_w = 0;
        for &t in yticks {
            let y = self.py(t).round() as i32;
            c.fill_rect(self.left - 1 - tick, y, tick, 1, INK);
            let lab = format!("{}{}", fmt_tick(t, ystep), ax.unit);
            ylab_w = ylab_w.max(font::text_width(&lab, s));
            c.text_at(
                self.left - tick - 4 * s,
                y,
                &lab,
                s,
                HAlign::Right,
                VAlign::Middle,
                INK,
            );
        }
        if !ax.xlabel.is_empty() {
            let y = self.bottom() + tick + 3 * s + font::LINE_H * s + 4 * s;
            c.text_at(
                self.left + self.width / 2,
                y,
                &ax.xlabel,
                s,
                HAlign::Center,
                VAlign::Top,
                INK,
            );
        }
        if !ax.ylabel.is_empty() {
            let x = self.left - tick - 4 * s - ylab_w - 6 * s - 4 * s;
            c.text_vertical(x, self.top + self.height / 2, &ax.ylabel, s, INK);
        }
    }
}

/// How [`Frame::draw_axes`] labels the axes.
#[derive(Clone, Debug, PartialEq)]
pub struct AxesStyle {
    pub xlabel: String,
    pub ylabel: String,
    /// Appended to every tick label, e.g. `"°"`.
    pub unit: String,
    /// Integer font scale.
    pub scale: i32,
    /// Light grid lines at the ticks.
    pub grid: bool,
}

impl AxesStyle {
    /// Labels, unit, font scale 1, no grid.
    pub fn new(xlabel: &str, ylabel: &str, unit: &str) -> Self {
        AxesStyle {
            xlabel: xlabel.into(),
            ylabel: ylabel.into(),
            unit: unit.into(),
            scale: 1,
            grid: false,
        }
    }
    /// Pixels that the y tick labels and y label need left of a frame (for layout).
    pub fn left_margin(&self, longest_ytick: &str) -> i32 {
        let s = self.scale;
        4 * s
            + 4 * s
            + font::text_width(&format!("{longest_ytick}{}", self.unit), s)
            + 10 * s
            + 7 * s
            + 4
    }
    /// Pixels that the x tick labels and x label need below a frame (for layout).
    pub fn bottom_margin(&self) -> i32 {
        let s = self.scale;
        4 * s
            + 3 * s
            + font::LINE_H * s
            + if self.xlabel.is_empty() {
                0
            } else {
                4 * s + font::LINE_H * s
            }
            + 4
    }
}

fn min_gap(t: &[f64]) -> f64 {
    t.windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min)
}

/// Tick label for `v` with as many decimals as a tick spacing of `step` needs.
pub fn fmt_tick(v: f64, step: f64) -> String {
    let dec = if !step.is_finite() || step <= 0.0 || step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    };
    let s = format!("{:.*}", dec, v);
    if s.starts_with('-') && s[1..].chars().all(|ch| ch == '0' || ch == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// At most `max` ticks at "nice" values (1, 2, 5 × 10^k) covering [lo, hi].
pub fn nice_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    let span = (hi - lo).abs();
    if !(span.is_finite() && span > 0.0) || max == 0 {
        return vec![lo];
    }
    let mag = 10f64.powf((span / max as f64).log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|m| m * mag)
        .find(|&st| ((span / st).floor() as usize) < max)
        .unwrap_or(10.0 * mag);
    ticks_with_step(lo.min(hi), lo.max(hi), step)
}

/// At most `max` ticks for an angle range [lo, hi] in degrees, at multiples of 1, 2, 5, 10,
/// 15, 30, 45, 90 or 180°.
pub fn angle_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    let span = (hi - lo).abs();
    if span < 5.0 || max == 0 {
        return nice_ticks(lo, hi, max);
    }
    match [1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 45.0, 90.0, 180.0, 360.0]
        .into_iter()
        .find(|&st| ((span / st).floor() as usize) < max)
    {
        Some(step) => ticks_with_step(lo.min(hi), lo.max(hi), step),
        // Spans of many turns (a hostile axis): powers of ten, still at most `max` ticks.
        None => nice_ticks(lo, hi, max),
    }
}

/// Multiples of `step` in [lo, hi]; at most 1000 of them, so no range (lo, hi up to ±1e308)
/// can make a tick list without bound (`as i64` saturates; the count is checked first).
fn ticks_with_step(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    if !(first.is_finite() && last.is_finite()) || last - first > 1000.0 {
        return vec![lo];
    }
    (first as i64..=last as i64)
        .map(|k| k as f64 * step)
        .collect()
}

/// Vertical colour bar at (x, y), `w`×`h`, `lo` at the bottom; ticks and `label` to its right.
/// Returns the total width used.
#[allow(clippy::too_many_arguments)]
pub fn colorbar(
    c: &mut Canvas,
    x: i32,
    y: i32,
    w: i32,
    h: i32,
    cmap: &dyn Fn(f64) -> Rgb,
    lo: f64,
    hi: f64,
    label: &str,
    scale: i32,
) -> i32 {
    for row in 0..h {
        let t = 1.0 - (row as f64 + 0.5) / h as f64;
        c.fill_rect(x, y + row, w, 1, cmap(t));
    }
    c.stroke_rect(x - 1, y - 1, w + 2, h + 2, 1, INK);
    let ticks = nice_ticks(lo, hi, 6);
    let step = min_gap(&ticks);
    let mut maxw = 0;
    for t in ticks {
        let py = y + h - ((t - lo) / (hi - lo) * h as f64).round() as i32;
        c.fill_rect(x + w + 1, py, 4 * scale, 1, INK);
        let lab = fmt_tick(t, step);
        maxw = maxw.max(font::text_width(&lab, scale));
        c.text_at(
            x + w + 6 * scale,
            py,
            &lab,
            scale,
            HAlign::Left,
            VAlign::Middle,
            INK,
        );
    }
    let lx = x + w + 6 * scale + maxw + 6 * scale + 4 * scale;
    c.text_vertical(lx, y + h / 2, label, scale, INK);
    lx + 4 * scale - x
}

/// Legend: a column of colour swatches with labels, top-left at (x, y). Returns (w, h).
pub fn legend(c: &mut Canvas, x: i32, y: i32, entries: &[(Rgb, &str)], scale: i32) -> (i32, i32) {
    let sw = 9 * scale;
    let line = font::LINE_H * scale + 4 * scale;
    let mut w = 0;
    for (k, (col, lab)) in entries.iter().enumerate() {
        let yy = y + k as i32 * line;
        c.fill_rect(x, yy, sw, 7 * scale, *col);
        c.stroke_rect(x, yy, sw, 7 * scale, 1, INK);
        let tw = c.text(x + sw + 4 * scale, yy, lab, scale, INK);
        w = w.max(sw + 4 * scale + tw);
    }
    (w, entries.len() as i32 * line)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn ticks() {
        assert_eq!(
            nice_ticks(0.0, 100.0, 6),
            vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]
        );
        assert_eq!(
            angle_ticks(0.0, 358.0, 9),
            vec![0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]
        );
        assert_eq!(
            angle_ticks(-10.0, 60.0, 8),
            vec![-10.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
        assert_eq!(fmt_tick(0.5, 0.5), "0.5");
        assert_eq!(fmt_tick(-0.0, 1.0), "0");
        assert_eq!(fmt_tick(45.0, 45.0), "45");
        for (lo, hi, m) in [
            (0.0, 1.0, 5),
            (-3.0, 17.0, 4),
            (0.001, 0.002, 3),
            (5.0, 5.0, 3),
        ] {
            let t = nice_ticks(lo, hi, m);
            assert!(!t.is_empty() && t.len() <= m.max(1), "{lo} {hi} {m}: {t:?}");
            assert!(t
                .iter()
                .all(|&v| v >= lo.min(hi) - 1e-9 && v <= hi.max(lo) + 1e-9));
        }
    }
    #[test]
    fn frame_maps_corners() {
        let f = Frame::new(10, 20, 100, 50, (0.0, 360.0), (-10.0, 60.0));
        assert_eq!(f.map(0.0, -10.0), (10.0, 70.0));
        assert_eq!(f.map(360.0, 60.0), (110.0, 20.0));
    }
}
