//! The RGB canvas: pixels, filled/stroked rectangles, thick lines and polylines, discs, text,
//! and PNG output through [`crate::error::write_atomic_with`].
//!
//! Coordinates are pixels, x to the right, y down, (0, 0) the top-left pixel's top-left corner;
//! everything is clipped to the canvas, so callers may draw partly outside it.

use std::path::Path;

use super::font;
use crate::error::{write_atomic_with, Result};

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// Horizontal text anchor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical text anchor (relative to the cap height; descenders hang below `Bottom`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VAlign {
    Top,
    Middle,
    Bottom,
}

/// An RGB8 raster image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Canvas {
    width: u32,
    height: u32,
    px: Vec<u8>,
    /// Drawing is limited to this pixel rectangle `[x0, y0, x1, y1)` (see [`Canvas::set_clip`]).
    clip: [i32; 4],
}

impl Canvas {
    /// A `width`×`height` canvas filled with `bg`.
    pub fn new(width: u32, height: u32, bg: Rgb) -> Self {
        let mut px = Vec::with_capacity(width as usize * height as usize * 3);
        for _ in 0..width as usize * height as usize {
            px.extend_from_slice(&bg);
        }
        Canvas {
            width,
            height,
            px,
            clip: [0, 0, width as i32, height as i32],
        }
    }

    /// Limit all drawing to the pixel rectangle `[x0, y0, x1, y1)` (intersected with the
    /// canvas); `None` lifts the limit. Used to keep lines inside a plot frame.
    pub fn set_clip(&mut self, r: Option<[i32; 4]>) {
        let full = [0, 0, self.width as i32, self.height as i32];
        self.clip = match r {
            None => full,
            Some([x0, y0, x1, y1]) => [x0.max(0), y0.max(0), x1.min(full[2]), y1.min(full[3])],
        };
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Row-major RGB8 bytes.
    pub fn pixels(&self) -> &[u8] {
        &self.px
    }

    /// Colour of pixel (x, y), `None` outside.
    pub fn get(&self, x: i32, y: i32) -> Option<Rgb> {
        self.offset(x, y)
            .map(|o| [self.px[o], self.px[o + 1], self.px[o + 2]])
    }

    fn offset(&self, x: i32, y: i32) -> Option<usize> {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            None
        } else {
            Some((y as usize * self.width as usize + x as usize) * 3)
        }
    }

    /// Set pixel (x, y); ignored outside the canvas or the clip rectangle.
    #[inline]
    pub fn put(&mut self, x: i32, y: i32, c: Rgb) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        if x < cx0 || y < cy0 || x >= cx1 || y >= cy1 {
            return;
        }
        if let Some(o) = self.offset(x, y) {
            self.px[o..o + 3].copy_from_slice(&c);
        }
    }

    /// Mix `c` into pixel (x, y) with opacity `alpha` ∈ [0, 1].
    pub fn blend(&mut self, x: i32, y: i32, c: Rgb, alpha: f64) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        if x < cx0 || y < cy0 || x >= cx1 || y >= cy1 {
            return;
        }
        if let Some(o) = self.offset(x, y) {
            let a = alpha.clamp(0.0, 1.0);
            for (p, &ck) in self.px[o..o + 3].iter_mut().zip(&c) {
                *p = (*p as f64 * (1.0 - a) + ck as f64 * a).round() as u8;
            }
        }
    }

    /// Fill the `w`×`h` rectangle whose top-left pixel is (x, y).
    pub fn fill_rect(&mut self, x: i32, y: i32, w: i32, h: i32, c: Rgb) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        let x0 = x.max(cx0);
        let y0 = y.max(cy0);
        let x1 = x.saturating_add(w).min(cx1);
        let y1 = y.saturating_add(h).min(cy1);
        for yy in y0..y1 {
            for xx in x0..x1 {
                let o = (yy as usize * self.width as usize + xx as usize) * 3;
                self.px[o..o + 3].copy_from_slice(&c);
            }
        }
    }

    /// Fill the real-valued box [x0, x1) × [y0, y1): the pixels whose centres lie inside.
    /// Adjacent boxes sharing an edge tile without gaps or overlap.
    pub fn fill_box(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb) {
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        let px0 = (xa - 0.5).ceil() as i32;
        let px1 = (xb - 0.5).ceil() as i32;
        let py0 = (ya - 0.5).ceil() as i32;
        let py1 = (yb - 0.5).ceil() as i32;
        self.fill_rect(px0, py0, px1 - px0, py1 - py0, c);
    }

    /// Outline of the `w`×`h` rectangle at (x, y), `t` pixels thick, drawn inside it.
    pub fn stroke_rect(&mut self, x: i32, y: i32, w: i32, h: i32, t: i32, c: Rgb) {
        self.fill_rect(x, y, w, t, c);
        self.fill_rect(x, y + h - t, w, t, c);
        self.fill_rect(x, y, t, h, c);
        self.fill_rect(x + w - t, y, t, h, c);
    }

    /// Filled disc of radius `r` around (cx, cy) (pixel centres within `r`).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let x0 = (cx - r - 1.0).floor() as i32;
        let x1 = (cx + r + 1.0).ceil() as i32;
        let y0 = (cy - r - 1.0).floor() as i32;
        let y1 = (cy + r + 1.0).ceil() as i32;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let dx = x as f64 + 0.5 - cx;
                let dy = y as f64 + 0.5 - cy;
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Line from (x0, y0) to (x1, y1), `width` pixels wide (≥ 1), round caps.
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, c: Rgb) {
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
            return;
        }
        let r = (width.max(1.0)) / 2.0;
        let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
        // Stamp discs every quarter pixel: simple, gap-free, good enough for plots.
        let n = (len * 4.0).ceil().max(1.0) as usize;
        if r <= 0.75 {
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let x = x0 + (x1 - x0) * t;
                let y = y0 + (y1 - y0) * t;
                self.put(x.floor() as i32, y.floor() as i32, c);
            }
        } else {
            for k in 0..=n {
                let t = k as f64 / n as f64;
                self.disc(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, r, c);
            }
        }
    }

    /// Connected line segments through `pts`.
    pub fn polyline(&mut self, pts: &[(f64, f64)], width: f64, c: Rgb) {
        for w in pts.windows(2) {
            self.line(w[0].0, w[0].1, w[1].0, w[1].1, width, c);
        }
    }

    /// Draw `s` with its top-left at (x, y) at integer `scale`; returns the width drawn.
    pub fn text(&mut self, x: i32, y: i32, s: &str, scale: i32, c: Rgb) -> i32 {
        let scale = scale.max(1);
        for (k, ch) in s.chars().enumerate() {
            let gx = x + k as i32 * font::ADVANCE * scale;
            for row in 0..font::GLYPH_H {
                for col in 0..font::GLYPH_W {
                    if font::ink(ch, col, row) {
                        self.fill_rect(gx + col * scale, y + row * scale, scale, scale, c);
                    }
                }
            }
        }
        font::text_width(s, scale)
    }

    /// Draw `s` anchored at (x, y) as `h`/`v` say.
    #[allow(clippy::too_many_arguments)]
    pub fn text_at(&mut self, x: i32, y: i32, s: &str, scale: i32, h: HAlign, v: VAlign, c: Rgb) {
        let w = font::text_width(s, scale);
        let cap = 7 * scale.max(1);
        let x0 = match h {
            HAlign::Left => x,
            HAlign::Center => x - w / 2,
            HAlign::Right => x - w,
        };
        let y0 = match v {
            VAlign::Top => y,
            VAlign::Middle => y - cap / 2,
            VAlign::Bottom => y - cap,
        };
        self.text(x0, y0, s, scale, c);
    }

    /// Draw `s` rotated 90° counter-clockwise (reading bottom to top), centred on (x, y).
    pub fn text_vertical(&mut self, x: i32, y: i32, s: &str, scale: i32, c: Rgb) {
        let scale = scale.max(1);
        let w = font::text_width(s, scale);
        let cap = 7 * scale;
        // Glyph pixel (col,row) of the horizontal string maps to (row, -col).
        let left = x - cap / 2;
        let bottom = y + w / 2;
        for (k, ch) in s.chars().enumerate() {
            for row in 0..font::GLYPH_H {
                for col in 0..font::GLYPH_W {
                    if font::ink(ch, col, row) {
                        let u = k as i32 * font::ADVANCE + col;
                        self.fill_rect(
                            left + row * scale,
                            bottom - (u + 1) * scale,
                            scale,
                            scale,
                            c,
                        );
                    }
                }
            }
        }
    }

    /// PNG-encode (RGB8) into `w`.
    pub fn encode_png<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&self.px)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }

    /// Write the canvas as a PNG file, atomically (temporary file + rename).
    pub fn save_png(&self, path: &Path) -> Result<()> {
        write_atomic_with(path, |w| self.encode_png(w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    const W: Rgb = [255, 255, 255];
    const K: Rgb = [0, 0, 0];

    #[test]
    fn boxes_tile_without_gaps() {
        let mut c = Canvas::new(20, 10, W);
        let step = 20.0 / 7.0;
        for k in 0..7 {
            let col = if k % 2 == 0 { K } else { [255, 0, 0] };
            c.fill_box(k as f64 * step, 0.0, (k + 1) as f64 * step, 10.0, col);
        }
        for x in 0..20 {
            assert_ne!(c.get(x, 5), Some(W), "gap at x={x}");
        }
    }

    #[test]
    fn clipping_and_png_roundtrip() {
        let mut c = Canvas::new(30, 12, W);
        c.fill_rect(-5, -5, 10, 10, K);
        c.line(-10.0, 11.0, 40.0, 11.0, 1.0, [0, 0, 255]);
        c.text(6, 1, "Ag°", 1, [0, 128, 0]);
        c.text_vertical(28, 6, "x", 1, K);
        assert_eq!(c.get(0, 0), Some(K));
        assert_eq!(c.get(5, 5), Some(W));
        assert_eq!(c.get(15, 11), Some([0, 0, 255]));
        c.set_clip(Some([10, 0, 20, 12]));
        c.line(0.0, 6.5, 30.0, 6.5, 1.0, K);
        c.set_clip(None);
        assert_eq!(c.get(9, 6), Some(W));
        assert_eq!(c.get(10, 6), Some(K));
        assert_eq!(c.get(20, 6), Some(W));
        let mut bytes = Vec::new();
        c.encode_png(&mut bytes).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (30, 12));
        assert_eq!(&buf[..info.buffer_size()], c.pixels());
    }
}
