//! Pictures drawn with `plotters`: an RGB [`Canvas`] (rectangles, thick lines, polylines, discs,
//! text in the embedded DejaVu Sans font) that also writes SVG, colour maps, plot furniture (a data→pixel [`Frame`], axes with ticks
//! and labels, colour bar, legend), a ready line chart, and PNG output that goes through
//! [`crate::error::write_atomic_with`] (never a half-written file under the final name).
//!
//! Used by `confmap export --format png` (C-space sections, montages, circular displays) and
//! `confmap drive --plot` (trajectories over rectangles, time plots).
//!
//! # Example
//!
//! ```
//! use confmap::render::{Canvas, Frame, AxesStyle, angle_ticks, colormap, line_chart, Series};
//!
//! let mut c = Canvas::new(420, 300, colormap::BACKGROUND);
//! // A 2-D data frame: traverse 0..360° across, elevation -10..60° up.
//! let st = AxesStyle::new("traverse t [deg]", "elevation e [deg]", "");
//! let left = st.left_margin("-10");
//! let f = Frame::new(left, 10, 400 - left, 280 - st.bottom_margin(), (0.0, 360.0), (-10.0, 60.0));
//! let (x0, y0) = f.map(20.0, -10.0);
//! let (x1, y1) = f.map(25.0, 30.0);
//! c.fill_box(x0, y0, x1, y1, colormap::OCCUPIED);          // an obstacle rectangle
//! c.polyline(&[f.map(0.0, 10.0), f.map(90.0, 20.0)], 2.0, colormap::PATH);
//! f.draw_axes(&mut c, &st, &angle_ticks(0.0, 360.0, 9), &angle_ticks(-10.0, 60.0, 8));
//! c.text(f.left + 4, 12, "t = 0 s", 1, colormap::INK);
//!
//! // A time plot with a legend, on its own canvas.
//! let mut p = Canvas::new(400, 200, colormap::BACKGROUND);
//! let pos: Vec<(f64, f64)> = (0..100).map(|k| (k as f64 * 0.1, (k as f64 * 0.1).sin())).collect();
//! let st = AxesStyle::new("time [s]", "position [deg]", "");
//! line_chart(&mut p, 60, 10, 330, 150, &[Series { label: "pos_t", color: colormap::PATH, points: &pos }],
//!            &st, None, None);
//! # let dir = tempfile::tempdir().unwrap();
//! c.save_png(&dir.path().join("frame.png")).unwrap();
//! ```

pub mod base64;
pub mod canvas;
pub mod chart;
pub mod colormap;
pub mod font;
pub mod plot;

pub use canvas::{is_svg, Canvas, HAlign, Rgb, VAlign};
pub use chart::{line_chart, Series};
pub use plot::{angle_ticks, colorbar, fmt_tick, legend, nice_ticks, AxesStyle, Frame};
