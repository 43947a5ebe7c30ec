//! `export --format png`: pictures of C-space sections (thesis Figs. 2.15–2.18).
//!
//! - 2 axes: one picture, horizontal × vertical, every grid cell a square of `cell` pixels,
//!   centred on its grid value; ticks in degrees.
//! - 3 axes: a montage of the 2-D slices along the third axis, each slice titled with its angle
//!   (the thesis draws the 3-D sections of Figs. 2.15/2.16 as solids; slices show the same
//!   data without hiding any of it).
//! - `circular`: the first axis must wrap; its angle runs around a ring (0° at the top,
//!   counter-clockwise, i.e. right-handed about y seen from above) and the second axis is the
//!   radius, inner edge = its minimum (Figs. 2.17/2.18).
//! - free/collision in two clear colours, or clearance through viridis with a colour bar;
//!   an optional planned path (projected onto the shown axes), start and target marked.

use crate::cspace::{Axis, CSpaceFile, Grid};
use crate::error::{Error, Result};
use crate::render::colormap::{self, viridis, BACKGROUND, COLLISION_DARK, FREE, INK, OCCUPIED};
use crate::render::{
    angle_ticks, colorbar, font, legend, AxesStyle, Canvas, Frame, HAlign, Rgb, VAlign,
};
use crate::term::esc;

use super::path_csv::PathCsv;
use super::section::Section;

/// Picture options (validated by [`render_section`]).
#[derive(Clone, Debug, Default)]
pub struct PngOptions {
    /// Colour by clearance instead of free/collision.
    pub clearance: bool,
    /// Ring display (first axis wraps).
    pub circular: bool,
    /// Pixels per grid cell (radial pixels per cell in a ring).
    pub cell: Option<u32>,
    /// Montage: how many evenly spaced slices (default: all up to 12, else 12).
    pub slices: Option<usize>,
    /// A planned path to overlay.
    pub path: Option<PathCsv>,
    /// Text size, 1 (5×7-pixel capitals) to 4 [default: 1].
    pub font_scale: Option<u32>,
}

/// A rendered picture, remarks for the user (stderr), and where each panel's cells lie
/// (`--json` prints it; the tests check every cell's colour with it).
pub struct Picture {
    pub canvas: Canvas,
    pub notes: Vec<String>,
    /// Per panel: `{"slice", "kind": "rect", "left", "top", "cell", "cols", "rows"}` (cell
    /// (ih, iv) is the square at x = left + ih·cell, y = top + (rows − 1 − iv)·cell), or
    /// `{"slice", "kind": "ring", "cx", "cy", "r0", "cell"}` (cell (ih, iv) spans radii
    /// r0 + iv·cell … r0 + (iv+1)·cell around angle value(ih), 0° up, counter-clockwise).
    pub panels: Vec<serde_json::Value>,
}

/// Most slices a montage shows by default.
pub const DEFAULT_SLICES: usize = 12;
/// Largest picture side [pixels] (a 16384² RGB picture is 768 MiB in memory).
pub const MAX_SIDE: u32 = 16384;
/// Most panels of one montage.
pub const MAX_SLICES: usize = 256;
const PATH_FAINT: Rgb = [150, 180, 240];

struct Ctx<'a> {
    /// Font scale of all text.
    s: i32,
    file: &'a CSpaceFile,
    grid: Grid,
    sec: &'a Section,
    axes: &'a [Axis],
    opt: &'a PngOptions,
}

/// Render `sec` of `file`.
pub fn render_section(file: &CSpaceFile, sec: &Section, opt: &PngOptions) -> Result<Picture> {
    let axes = &file.header.axes[..];
    if opt.clearance && file.clearance.is_none() {
        return Err(Error::input(
            "--clearance: the file has no clearance section (build it with `confmap build --clearance`)",
        ));
    }
    if opt.circular && !axes[sec.h].wrap {
        return Err(Error::input(format!(
            "--circular: the first --axes axis `{}` does not wrap; the ring's angle must be a full-turn axis",
            axes[sec.h].name
        )));
    }
    if let Some(f) = opt.font_scale {
        if !(1..=4).contains(&f) {
            return Err(Error::input(format!("--font-scale: {f}, expected 1 to 4")));
        }
    }
    if let Some(c) = opt.cell {
        if !(1..=64).contains(&c) {
            return Err(Error::input(format!(
                "--cell: {c} pixels per cell, expected 1 to 64"
            )));
        }
    }
    if let Some(p) = &opt.path {
        for k in [Some(sec.h), Some(sec.v), sec.slice].into_iter().flatten() {
            if !p.has[k] {
                return Err(Error::input(format!(
                    "--path: no column for shown axis `{}`",
                    axes[k].name
                )));
            }
        }
    }
    // Every cell is at least one pixel: refuse before any i32 geometry could overflow.
    let min_cell = opt.cell.unwrap_or(1).max(if opt.circular { 2 } else { 1 }) as u64;
    for k in [sec.h, sec.v] {
        if axes[k].count as u64 * min_cell > MAX_SIDE as u64 {
            return Err(Error::input(format!(
                "axis `{}` has {} grid values: at {min_cell} pixel(s) per cell the picture would be wider than {MAX_SIDE} pixels; export a smaller section or use --format npy",
                esc(&axes[k].name),
                axes[k].count
            )));
        }
    }
    if opt.slices.is_some_and(|n| n > MAX_SLICES) {
        return Err(Error::input(format!(
            "--slices: {}, at most {MAX_SLICES} panels in one montage",
            opt.slices.unwrap_or(0)
        )));
    }
    let slices: Vec<usize> = match (sec.slice, opt.slices) {
        (None, Some(_)) => return Err(Error::input("--slices: only for a montage (3 --axes)")),
        (None, None) => vec![0],
        (Some(s), n) => {
            let count = axes[s].count;
            let n = n.unwrap_or(count.min(DEFAULT_SLICES));
            if n == 0 || n > count {
                return Err(Error::input(format!(
                    "--slices: {n}; axis `{}` has {count} grid values",
                    axes[s].name
                )));
            }
            pick_slices(&axes[s], n)
        }
    };
    let ctx = Ctx {
        s: opt.font_scale.unwrap_or(1) as i32,
        file,
        grid: file.grid(),
        sec,
        axes,
        opt,
    };
    let mut notes = Vec::new();
    if let Some(p) = &opt.path {
        notes.extend(ctx.off_section(p));
    }
    if let Some(s) = sec.slice.filter(|&s| slices.len() < axes[s].count) {
        notes.push(format!(
            "montage shows {} of the {} slices along `{}` (--slices N for more)",
            slices.len(),
            axes[s].count,
            axes[s].name
        ));
    }
    let (canvas, panels) = ctx.draw(&slices)?;
    Ok(Picture {
        canvas,
        notes,
        panels,
    })
}

/// `n` evenly spaced indices of `a` (both ends of a bounded axis included).
pub fn pick_slices(a: &Axis, n: usize) -> Vec<usize> {
    if n >= a.count {
        return (0..a.count).collect();
    }
    if a.wrap {
        (0..n).map(|j| j * a.count / n).collect()
    } else if n == 1 {
        vec![0]
    } else {
        (0..n)
            .map(|j| (j * (a.count - 1) + (n - 1) / 2) / (n - 1))
            .collect()
    }
}

impl Ctx<'_> {
    fn color(&self, ih: usize, iv: usize, is: usize) -> Rgb {
        let i = self.sec.linear(&self.grid, ih, iv, is);
        let hit = self.file.occupancy.get(i);
        if self.opt.clearance {
            if hit {
                COLLISION_DARK
            } else {
                let c = self.file.clearance_at(i).unwrap_or(0.0) as f64;
                viridis(c / self.file.header.clearance_cap)
            }
        } else if hit {
            OCCUPIED
        } else {
            FREE
        }
    }

    fn hit_fraction(&self, is: usize) -> f64 {
        let (h, v) = (&self.axes[self.sec.h], &self.axes[self.sec.v]);
        let mut n = 0;
        for ih in 0..h.count {
            for iv in 0..v.count {
                n += self
                    .file
                    .occupancy
                    .get(self.sec.linear(&self.grid, ih, iv, is)) as usize;
            }
        }
        n as f64 / (h.count * v.count) as f64
    }

    /// Remarks about path points whose held axes differ from the section.
    fn off_section(&self, p: &PathCsv) -> Vec<String> {
        let mut out = Vec::new();
        for &(k, i) in &self.sec.fixed {
            if !p.has[k] {
                continue;
            }
            let off = p
                .rows
                .iter()
                .filter(|r| r[k].and_then(|a| self.axes[k].snap(a)) != Some(i))
                .count();
            if off > 0 {
                out.push(format!(
                    "--path: {off} of {} points have `{}` off the section's {}°; drawn projected",
                    p.rows.len(),
                    self.axes[k].name,
                    self.axes[k].value(i)
                ));
            }
        }
        out
    }

    fn draw(&self, slices: &[usize]) -> Result<(Canvas, Vec<serde_json::Value>)> {
        let (h, v) = (&self.axes[self.sec.h], &self.axes[self.sec.v]);
        let montage = self.sec.slice.is_some();
        let n = slices.len();
        // Panel geometry: cell size, then the panel's outer size.
        let (pw, ph, cell) = if self.opt.circular {
            let ring_px = if montage { 110 } else { 190 };
            let cell = self
                .opt
                .cell
                .map_or((ring_px / v.count as i32).max(2), |c| c as i32);
            let (w, hh) =
                ring_panel_size(v.count as i32 * cell, montage, &ring_caption(h, v), self.s);
            (w, hh, cell)
        } else {
            let target = if montage {
                1100 / montage_cols(n, 720.0 / 160.0) as i32
            } else {
                720
            };
            let cell = self.opt.cell.map_or(
                ((target - 80) / h.count as i32)
                    .clamp(1, 40)
                    .min((400 / v.count as i32).max(1)),
                |c| c as i32,
            );
            let (w, hh) = self.rect_panel_size(cell, montage);
            (w, hh, cell)
        };
        let cols = if montage {
            montage_cols(n, pw as f64 / ph as f64)
        } else {
            1
        };
        let rows = n.div_ceil(cols);
        let title_h = 2 * font::LINE_H * self.s + 14;
        let legend_w = self.legend_width();
        // Title: what is shown, and where the other axes are held.
        let mut what = format!("{}: {} × {}", self.file.header.scene, h.name, v.name);
        if let Some(s) = self.sec.slice {
            what += &format!(" slices along {}", self.axes[s].name);
        }
        let fixed = self.sec.describe_fixed(self.axes);
        if !fixed.is_empty() {
            what += &format!(" at {fixed}");
        }
        let mut sub = format!(
            "{} grid, {}; safe distance {} mm{}",
            self.axes
                .iter()
                .map(|a| a.count.to_string())
                .collect::<Vec<_>>()
                .join("×"),
            if self.opt.clearance {
                "clearance"
            } else {
                "occupancy"
            },
            self.file.header.safe_distance,
            if self.file.header.certified {
                ", certified"
            } else {
                ""
            }
        );
        if !montage {
            sub += &format!(
                "; {:.1} % of the section collides",
                100.0 * self.hit_fraction(0)
            );
        }
        // In i64, then bounded: long names or many panels must not wrap or blow up memory.
        let (cols64, rows64) = (cols as i64, rows as i64);
        let width = (12 + cols64 * pw as i64 + legend_w as i64 + 12)
            .max(24 + font::text_width(&what, self.s).max(font::text_width(&sub, self.s)) as i64);
        let height = (title_h as i64 + rows64 * ph as i64 + 10)
            .max(title_h as i64 + self.legend_height() as i64 + 20);
        if width > MAX_SIDE as i64 || height > MAX_SIDE as i64 {
            return Err(Error::input(format!(
                "the picture would be {width} × {height} pixels, more than {MAX_SIDE} on a side (fewer --slices, a smaller --cell, or --format npy)"
            )));
        }
        crate::resources::check_memory(
            &format!("a {width} × {height} picture"),
            crate::resources::estimate((width * height) as u64, 3.0 * 2.0, 0),
        )?;
        let (width, height) = (width as i32, height as i32);
        let mut c = Canvas::new(width as u32, height as u32, BACKGROUND);
        c.text(12, 8, &what, self.s, INK);
        c.text(
            12,
            8 + font::LINE_H * self.s + 2,
            &sub,
            self.s,
            [90, 90, 90],
        );

        let mut panels = Vec::new();
        for (j, &is) in slices.iter().enumerate() {
            let ox = 12 + (j % cols) as i32 * pw;
            let oy = title_h + (j / cols) as i32 * ph;
            let subtitle = self.sec.slice.map(|s| {
                let a = &self.axes[s];
                format!(
                    "{} = {}° ({:.0} % collides)",
                    a.name,
                    crate::render::fmt_tick(a.value(is), a.step),
                    100.0 * self.hit_fraction(is)
                )
            });
            let mut g = if self.opt.circular {
                self.ring_panel(&mut c, ox, oy, cell, is, subtitle.as_deref())
            } else {
                self.rect_panel(&mut c, ox, oy, cell, is, subtitle.as_deref())
            };
            g["slice"] = serde_json::json!(self.sec.slice.map(|_| is));
            panels.push(g);
        }
        self.draw_legend(
            &mut c,
            12 + cols as i32 * pw + 8,
            title_h + 8,
            (rows as i32 * ph - 40).clamp(120, 300),
        );
        Ok((c, panels))
    }

    fn rect_style(&self) -> AxesStyle {
        let (h, v) = (&self.axes[self.sec.h], &self.axes[self.sec.v]);
        let mut st = AxesStyle::new(
            &format!("{} [deg]", h.name),
            &format!("{} [deg]", v.name),
            "",
        );
        st.scale = self.s;
        st
    }

    fn rect_panel_size(&self, cell: i32, montage: bool) -> (i32, i32) {
        let (h, v) = (&self.axes[self.sec.h], &self.axes[self.sec.v]);
        let st = self.rect_style();
        let left = st.left_margin(&longest_tick(v));
        let w = left + h.count as i32 * cell + 24;
        let hh = if montage {
            font::LINE_H * self.s + 6
        } else {
            4
        } + v.count as i32 * cell
            + st.bottom_margin()
            + 8;
        (w, hh)
    }

    fn rect_panel(
        &self,
        c: &mut Canvas,
        ox: i32,
        oy: i32,
        cell: i32,
        is: usize,
        subtitle: Option<&str>,
    ) -> serde_json::Value {
        let (h, v) = (&self.axes[self.sec.h], &self.axes[self.sec.v]);
        let st = self.rect_style();
        let left = ox + st.left_margin(&longest_tick(v));
        let top = oy
            + if subtitle.is_some() {
                font::LINE_H * self.s + 6
            } else {
                4
            };
        let (fw, fh) = (h.count as i32 * cell, v.count as i32 * cell);
        let f = Frame::new(left, top, fw, fh, cell_range(h), cell_range(v));
        if let Some(s) = subtitle {
            c.text_at(
                left + fw / 2,
                oy + 2,
                s,
                self.s,
                HAlign::Center,
                VAlign::Top,
                INK,
            );
        }
        for ih in 0..h.count {
            for iv in 0..v.count {
                let col = self.color(ih, iv, is);
                let (x0, y0) = (left + ih as i32 * cell, top + fh - (iv as i32 + 1) * cell);
                c.fill_rect(x0, y0, cell, cell, col);
            }
        }
        let xt = angle_ticks(h.min, h.max(), (fw / (48 * self.s)).max(2) as usize);
        let yt = angle_ticks(v.min, v.max(), (fh / (22 * self.s)).max(2) as usize);
        f.draw_axes(c, &st, &xt, &yt);
        if let Some(p) = &self.opt.path {
            c.set_clip(Some([f.left, f.top, f.right(), f.bottom()]));
            self.rect_path(c, &f, p, is);
            c.set_clip(None);
        }
        serde_json::json!({"kind": "rect", "left": left, "top": top, "cell": cell, "cols": h.count, "rows": v.count})
    }

    /// The path on a rectangular frame; segments that cross a wrap seam are drawn on both
    /// sides (clipped to the frame).
    fn rect_path(&self, c: &mut Canvas, f: &Frame, p: &PathCsv, is: usize) {
        let (hk, vk) = (self.sec.h, self.sec.v);
        let (h, v) = (&self.axes[hk], &self.axes[vk]);
        let in_slice = |r: &Vec<Option<f64>>| match self.sec.slice {
            None => true,
            Some(s) => r[s].and_then(|a| self.axes[s].snap(a)) == Some(is),
        };
        let lo = |a: &Axis| a.min - a.step / 2.0;
        let norm = |a: &Axis, x: f64| {
            if a.wrap {
                lo(a) + (x - lo(a)).rem_euclid(360.0)
            } else {
                x
            }
        };
        let shifts = |a: &Axis| {
            if a.wrap {
                vec![-360.0, 0.0, 360.0]
            } else {
                vec![0.0]
            }
        };
        for w in p.rows.windows(2) {
            let (Some(x0), Some(y0), Some(x1), Some(y1)) = (w[0][hk], w[0][vk], w[1][hk], w[1][vk])
            else {
                continue;
            };
            let (ax, ay) = (norm(h, x0), norm(v, y0));
            let bx = ax + if h.wrap { wrap_delta(x0, x1) } else { x1 - x0 };
            let by = ay + if v.wrap { wrap_delta(y0, y1) } else { y1 - y0 };
            let strong = in_slice(&w[0]) && in_slice(&w[1]);
            let (width, col) = if strong {
                (2.5, colormap::PATH)
            } else {
                (1.0, PATH_FAINT)
            };
            for sx in shifts(h) {
                for sy in shifts(v) {
                    let (p0, p1) = (f.map(ax + sx, ay + sy), f.map(bx + sx, by + sy));
                    c.line(p0.0, p0.1, p1.0, p1.1, width, col);
                }
            }
        }
        self.markers(c, p, is, |x, y| f.map(norm(h, x), norm(v, y)));
    }

    fn markers(
        &self,
        c: &mut Canvas,
        p: &PathCsv,
        is: usize,
        map: impl Fn(f64, f64) -> (f64, f64),
    ) {
        let (hk, vk) = (self.sec.h, self.sec.v);
        let in_slice = |r: &Vec<Option<f64>>| match self.sec.slice {
            None => true,
            Some(s) => r[s].and_then(|a| self.axes[s].snap(a)) == Some(is),
        };
        for (r, col) in [
            (p.rows.first(), colormap::START),
            (p.rows.last(), colormap::TARGET),
        ] {
            if let Some(r) = r {
                if let (Some(x), Some(y), true) = (r[hk], r[vk], in_slice(r)) {
                    let (px, py) = map(x, y);
                    c.disc(px, py, 5.0, INK);
                    c.disc(px, py, 4.0, col);
                }
            }
        }
    }

    fn ring_panel(
        &self,
        c: &mut Canvas,
        ox: i32,
        oy: i32,
        cell: i32,
        is: usize,
        subtitle: Option<&str>,
    ) -> serde_json::Value {
        let (h, v) = (&self.axes[self.sec.h], &self.axes[self.sec.v]);
        let ring = v.count as i32 * cell;
        let (pw, _) = ring_panel_size(ring, subtitle.is_some(), &ring_caption(h, v), self.s);
        let r0 = ring_inner(ring) as f64;
        let r1 = r0 + ring as f64;
        let top = oy
            + if subtitle.is_some() {
                font::LINE_H * self.s + 6
            } else {
                4
            };
        let cx = (ox + pw / 2) as f64;
        let cy = top as f64 + r1 + 28.0 * self.s as f64;
        if let Some(s) = subtitle {
            c.text_at(
                cx as i32,
                oy + 2,
                s,
                self.s,
                HAlign::Center,
                VAlign::Top,
                INK,
            );
        }
        // Per pixel: radius → vertical-axis cell, angle → snapped wrap-axis cell.
        let ext = r1.ceil() as i32 + 1;
        for py in (cy as i32 - ext)..=(cy as i32 + ext) {
            for px in (cx as i32 - ext)..=(cx as i32 + ext) {
                let dx = px as f64 + 0.5 - cx;
                let dy = py as f64 + 0.5 - cy;
                let d = (dx * dx + dy * dy).sqrt();
                if d < r0 || d >= r1 {
                    continue;
                }
                let iv = (((d - r0) / cell as f64).floor() as usize).min(v.count - 1);
                let theta = (-dx).atan2(-dy).to_degrees();
                let Some(ih) = h.snap(theta) else { continue };
                c.put(px, py, self.color(ih, iv, is));
            }
        }
        let to_px = |t: f64, e: f64| {
            let r = r0 + (e - (v.min - v.step / 2.0)) / v.step * cell as f64;
            let a = t.to_radians();
            (cx - r * a.sin(), cy - r * a.cos())
        };
        // Elevation rings at the ticks, labelled along the 0° ray.
        let et = angle_ticks(v.min, v.max(), (ring / (18 * self.s)).max(2) as usize);
        for &e in &et {
            let r = r0 + (e - (v.min - v.step / 2.0)) / v.step * cell as f64;
            let n = (r * 0.8).max(60.0) as usize;
            for k in 0..n {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                let (x, y) = (cx + r * a.cos(), cy + r * a.sin());
                if k % 2 == 0 {
                    c.blend(x.floor() as i32, y.floor() as i32, INK, 0.55);
                }
            }
            let lab = crate::render::fmt_tick(e, v.step);
            let w = font::text_width(&lab, self.s);
            c.fill_rect(
                cx as i32 + 3,
                (cy - r) as i32 - 4 * self.s,
                w + 2,
                9 * self.s,
                BACKGROUND,
            );
            c.text_at(
                cx as i32 + 4,
                (cy - r) as i32,
                &lab,
                self.s,
                HAlign::Left,
                VAlign::Middle,
                INK,
            );
        }
        // Ring outlines and the wrap axis's ticks around the outside.
        for r in [r0, r1] {
            let n = (r * 8.0) as usize;
            for k in 0..n {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                c.put(
                    (cx + r * a.cos()).floor() as i32,
                    (cy + r * a.sin()).floor() as i32,
                    INK,
                );
            }
        }
        for t in angle_ticks(0.0, 359.0, 12) {
            let (x0, y0) = to_px(t, v.max() + v.step / 2.0);
            let (x1, y1) = {
                let a = t.to_radians();
                (
                    cx - (r1 + 5.0 * self.s as f64) * a.sin(),
                    cy - (r1 + 5.0 * self.s as f64) * a.cos(),
                )
            };
            c.line(x0, y0, x1, y1, 1.0, INK);
            let a = t.to_radians();
            let lr = r1 + 15.0 * self.s as f64;
            let (lx, ly) = (cx - lr * a.sin(), cy - lr * a.cos());
            c.text_at(
                lx as i32,
                ly as i32,
                &crate::render::fmt_tick(t, 30.0),
                self.s,
                HAlign::Center,
                VAlign::Middle,
                INK,
            );
        }
        let lab = ring_caption(h, v);
        c.text_at(
            cx as i32,
            (cy + r1 + 28.0 * self.s as f64) as i32,
            &lab,
            self.s,
            HAlign::Center,
            VAlign::Top,
            INK,
        );
        if let Some(p) = &self.opt.path {
            let in_slice = |r: &Vec<Option<f64>>| match self.sec.slice {
                None => true,
                Some(s) => r[s].and_then(|a| self.axes[s].snap(a)) == Some(is),
            };
            let (hk, vk) = (self.sec.h, self.sec.v);
            for w in p.rows.windows(2) {
                let (Some(t0), Some(e0), Some(t1), Some(e1)) =
                    (w[0][hk], w[0][vk], w[1][hk], w[1][vk])
                else {
                    continue;
                };
                let dt = wrap_delta(t0, t1);
                let steps = ((dt.abs().max((e1 - e0).abs())) / 0.5).ceil().max(1.0) as usize;
                let pts: Vec<(f64, f64)> = (0..=steps)
                    .map(|k| {
                        let u = k as f64 / steps as f64;
                        to_px(t0 + dt * u, e0 + (e1 - e0) * u)
                    })
                    .collect();
                let strong = in_slice(&w[0]) && in_slice(&w[1]);
                let (width, col) = if strong {
                    (2.5, colormap::PATH)
                } else {
                    (1.0, PATH_FAINT)
                };
                c.polyline(&pts, width, col);
            }
            self.markers(c, p, is, to_px);
        }
        serde_json::json!({"kind": "ring", "cx": cx, "cy": cy, "r0": r0, "cell": cell})
    }

    fn legend_entries(&self) -> Vec<(Rgb, String)> {
        let mut e = Vec::new();
        if self.opt.clearance {
            e.push((
                COLLISION_DARK,
                format!("collision (≤ {} mm)", self.file.header.safe_distance),
            ));
        } else {
            e.push((FREE, "free".to_string()));
            e.push((OCCUPIED, "collision".to_string()));
        }
        if self.opt.path.is_some() {
            e.push((colormap::PATH, "path".to_string()));
            if self.sec.slice.is_some() {
                e.push((PATH_FAINT, "path, other slices".to_string()));
            }
            e.push((colormap::START, "start".to_string()));
            e.push((colormap::TARGET, "target".to_string()));
        }
        e
    }

    fn legend_width(&self) -> i32 {
        let e = self.legend_entries();
        let w = e
            .iter()
            .map(|(_, l)| 9 * self.s + 4 * self.s + font::text_width(l, self.s))
            .max()
            .unwrap_or(0);
        let bar = if self.opt.clearance {
            18 + 24 * self.s + font::text_width("100", self.s) + 10
        } else {
            0
        };
        w.max(bar) + 16
    }

    fn legend_height(&self) -> i32 {
        let e = self.legend_entries().len() as i32;
        e * (font::LINE_H * self.s + 4 * self.s) + if self.opt.clearance { 140 } else { 0 }
    }

    fn draw_legend(&self, c: &mut Canvas, x: i32, y: i32, bar_h: i32) {
        let mut y = y;
        if self.opt.clearance {
            let cap = self.file.header.clearance_cap;
            let h = bar_h.min(200);
            colorbar(c, x, y, 18, h, &viridis, 0.0, cap, "clearance [mm]", self.s);
            y += h + 14;
        }
        let e = self.legend_entries();
        let refs: Vec<(Rgb, &str)> = e.iter().map(|(c, s)| (*c, s.as_str())).collect();
        legend(c, x, y, &refs, self.s);
    }
}

fn ring_inner(ring: i32) -> i32 {
    (ring * 2 / 5).max(24)
}

/// The axis caption under a ring.
fn ring_caption(h: &Axis, v: &Axis) -> String {
    format!(
        "angle: {} [deg], 0 up, counter-clockwise; radius: {} [deg]",
        h.name, v.name
    )
}

fn ring_panel_size(ring: i32, subtitle: bool, caption: &str, s: i32) -> (i32, i32) {
    let r1 = ring_inner(ring) + ring;
    let w = 2 * r1 + 2 * 36 * s;
    let h =
        if subtitle { font::LINE_H * s + 6 } else { 4 } + 2 * r1 + 56 * s + font::LINE_H * s + 10;
    (w.max(font::text_width(caption, s) + 16), h)
}

/// Columns for `n` panels of aspect `a` (w/h), aiming at a 4:3 montage.
fn montage_cols(n: usize, a: f64) -> usize {
    ((n as f64 * 4.0 / 3.0 / a).sqrt().round() as usize).clamp(1, n.max(1))
}

/// Data range of an axis's cells: each grid value is the centre of a cell one step wide.
fn cell_range(a: &Axis) -> (f64, f64) {
    (
        a.min - a.step / 2.0,
        a.min + (a.count as f64 - 0.5) * a.step,
    )
}

fn longest_tick(a: &Axis) -> String {
    let t = angle_ticks(a.min, a.max(), 12);
    t.iter()
        .map(|v| crate::render::fmt_tick(*v, a.step))
        .max_by_key(|s| s.len())
        .unwrap_or_default()
}

/// Shortest signed angle from `a` to `b` [deg], in (−180, 180].
fn wrap_delta(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn slices_are_spread() {
        let e = Axis {
            name: "e".into(),
            min: -10.0,
            step: 2.0,
            count: 36,
            wrap: false,
        };
        let t = Axis {
            name: "t".into(),
            min: 0.0,
            step: 2.0,
            count: 180,
            wrap: true,
        };
        assert_eq!(pick_slices(&e, 8), vec![0, 5, 10, 15, 20, 25, 30, 35]);
        assert_eq!(pick_slices(&t, 4), vec![0, 45, 90, 135]);
        assert_eq!(pick_slices(&e, 1), vec![0]);
        assert_eq!(pick_slices(&e, 99).len(), 36);
        assert_eq!(wrap_delta(358.0, 2.0), 4.0);
        assert_eq!(wrap_delta(2.0, 358.0), -4.0);
    }
}
