//! A ready-made line chart (time plots): series → frame, ticks, axes, legend.

use super::canvas::{Canvas, Rgb};
use super::colormap::BACKGROUND;
use super::plot::{legend, nice_ticks, AxesStyle, Frame};

/// One named curve.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    pub label: &'a str,
    pub color: Rgb,
    pub points: &'a [(f64, f64)],
}

/// Draw `series` in the pixel rectangle (`left`, `top`, `width`, `height`) (the data frame
/// itself; leave room for tick labels with [`AxesStyle::left_margin`] and
/// [`AxesStyle::bottom_margin`]). Ranges are the data bounds (y padded by 5 %), or `x`/`y`
/// when given. A legend goes in the top-right corner when any series has a label.
/// Curves are clipped to the frame (this lifts any clip the caller had set).
/// Returns the frame, for drawing more on top.
#[allow(clippy::too_many_arguments)]
pub fn line_chart(
    c: &mut Canvas,
    left: i32,
    top: i32,
    width: i32,
    height: i32,
    series: &[Series],
    style: &AxesStyle,
    x: Option<(f64, f64)>,
    y: Option<(f64, f64)>,
) -> Frame {
    let finite = |f: fn(&(f64, f64)) -> f64| {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for s in series {
            for p in s.points {
                let v = f(p);
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 1.0, hi + 1.0)
        } else {
            (lo, hi)
        }
    };
    let xr = x.unwrap_or_else(|| finite(|p| p.0));
    let yr = y.unwrap_or_else(|| {
        let (lo, hi) = finite(|p| p.1);
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    });
    let f = Frame::new(left, top, width, height, xr, yr);
    c.fill_rect(left, top, width, height, BACKGROUND);
    let xt = nice_ticks(xr.0, xr.1, (width / (60 * style.scale)).max(2) as usize);
    let yt = nice_ticks(yr.0, yr.1, (height / (30 * style.scale)).max(2) as usize);
    let mut st = style.clone();
    st.grid = true;
    // Grid first (under the curves), then curves, then the frame and ticks again on top.
    f.draw_axes(c, &st, &xt, &yt);
    // Curves stay inside the frame when the caller fixes a range the data leave.
    c.set_clip(Some([left, top, left + width, top + height]));
    for s in series {
        let pts: Vec<(f64, f64)> = s.points.iter().map(|&(a, b)| f.map(a, b)).collect();
        c.polyline(&pts, 1.5, s.color);
    }
    c.set_clip(None);
    st.grid = false;
    f.draw_axes(c, &st, &xt, &yt);
    let entries: Vec<(Rgb, &str)> = series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| (s.color, s.label))
        .collect();
    if !entries.is_empty() {
        let mut probe = Canvas::new(1, 1, BACKGROUND);
        let (w, h) = legend(&mut probe, 0, 0, &entries, style.scale);
        let lx = f.right() - w - 6 * style.scale;
        let ly = top + 4 * style.scale;
        c.fill_rect(lx - 3, ly - 3, w + 6, h + 2, BACKGROUND);
        legend(c, lx, ly, &entries, style.scale);
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn curves_land_on_their_data_and_the_legend_shows() {
        let mut c = Canvas::new(400, 220, BACKGROUND);
        let red = [200, 0, 0];
        let pts: Vec<(f64, f64)> = (0..=10).map(|k| (k as f64, 2.0)).collect();
        let low = [(0.0, 0.0), (10.0, 0.0)];
        let st = AxesStyle::new("t [s]", "x", "");
        let s = [
            Series {
                label: "flat",
                color: red,
                points: &pts,
            },
            Series {
                label: "",
                color: [0, 0, 200],
                points: &low,
            },
        ];
        let f = line_chart(
            &mut c,
            60,
            10,
            320,
            160,
            &s,
            &st,
            Some((0.0, 10.0)),
            Some((-1.0, 3.0)),
        );
        let (x, y) = f.map(3.3, 2.0);
        assert_eq!(c.get(x as i32, y as i32), Some(red));
        let (x, y) = f.map(6.1, 0.0);
        assert_eq!(c.get(x as i32, y as i32), Some([0, 0, 200]));
        // The legend swatch (top right of the frame) is red: only the labelled series is listed.
        let swatch = (f.right() - 80..f.right()).any(|x| c.get(x, 16) == Some(red));
        assert!(swatch);
    }
}
