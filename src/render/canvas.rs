//! The RGB canvas: filled/stroked rectangles, lines and polylines, discs, text, single pixels,
//! drawn with `plotters` (bitmap backend) and recorded, so the same picture also comes out as
//! SVG (plotters' SVG backend) when the output name ends in `.svg`. PNG and SVG output go through
//! [`crate::error::write_atomic_with`].
//!
//! Coordinates are pixels, x to the right, y down, (0, 0) the top-left pixel's top-left corner;
//! everything is clipped to the canvas, so callers may draw partly outside it.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;
use plotters_backend::{BackendColor, DrawingBackend, DrawingErrorKind};

use super::font;
use crate::error::{write_atomic_with, Error, Result};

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

/// One recorded drawing operation (pixel coordinates; colours sRGB).
#[derive(Clone, Debug, PartialEq)]
enum Op {
    /// Filled rectangle `[x0, x1) × [y0, y1)`.
    Rect([i32; 4], Rgb),
    /// Polyline of `width` pixels.
    Path(Vec<(i32, i32)>, u32, Rgb),
    /// Filled disc.
    Disc((i32, i32), u32, Rgb),
    /// Text with its cap-height box's top-left corner at `at` (or, vertical, reading upwards,
    /// its start at `at` = bottom-left).
    Text {
        at: (i32, i32),
        s: String,
        scale: i32,
        vertical: bool,
        c: Rgb,
    },
    /// Single pixels `(x, y, colour, alpha)` (per-pixel pictures such as the circular display);
    /// SVG gets them as an embedded PNG layer.
    Pixels(Vec<(i32, i32, Rgb, u8)>),
    /// Clip rectangle `[x0, y0, x1, y1)` for what follows, or none.
    Clip(Option<[i32; 4]>),
}

/// An RGB8 raster image that remembers how it was drawn (for SVG output).
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    width: u32,
    height: u32,
    px: Vec<u8>,
    ops: Vec<Op>,
    /// Drawing is limited to this pixel rectangle `[x0, y0, x1, y1)` (see [`Canvas::set_clip`]).
    clip: [i32; 4],
    /// Pixels as they were when the clip was set: restored outside the clip when it is lifted.
    before_clip: Option<Vec<u8>>,
}

fn style(c: Rgb, alpha: f64, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: RGBAColor(c[0], c[1], c[2], alpha),
        filled: true,
        stroke_width: width,
    }
}

/// Draw one op on any plotters backend. `svg` selects where the backend puts a text baseline
/// relative to its anchor (the bitmap font path puts it at half the size below, SVG at 0.76 em).
fn replay<DB: DrawingBackend>(b: &mut DB, op: &Op, svg: bool) -> std::result::Result<(), String> {
    let e = |e: DrawingErrorKind<DB::ErrorType>| e.to_string();
    match op {
        Op::Rect([x0, y0, x1, y1], c) => b
            .draw_rect((*x0, *y0), (*x1, *y1), &style(*c, 1.0, 1), true)
            .map_err(e),
        Op::Path(pts, w, c) => {
            if pts.len() == 2 && *w == 1 {
                b.draw_line(pts[0], pts[1], &style(*c, 1.0, 1)).map_err(e)
            } else {
                b.draw_path(pts.iter().copied(), &style(*c, 1.0, *w))
                    .map_err(e)
            }
        }
        Op::Disc(at, r, c) => b.draw_circle(*at, *r, &style(*c, 1.0, 1), true).map_err(e),
        Op::Text {
            at,
            s,
            scale,
            vertical,
            c,
        } => {
            font::ensure_registered();
            let size = font::size_px(*scale);
            let cap = font::cap_height(*scale) as f64;
            // Anchor-to-baseline distance of this backend.
            let base = if svg { 0.76 * size / 1.24 } else { 0.5 * size };
            let shift = (cap - base).floor() as i32;
            let f = (font::FAMILY, size).into_font();
            let (pos, f) = if *vertical {
                ((at.0 + shift, at.1), f.transform(FontTransform::Rotate270))
            } else {
                ((at.0, at.1 + shift), f)
            };
            let col = RGBColor(c[0], c[1], c[2]);
            let ts = TextStyle::from(f)
                .color(&col)
                .pos(Pos::new(HPos::Left, VPos::Top));
            b.draw_text(s, &ts, pos).map_err(e)
        }
        Op::Pixels(p) => {
            for &(x, y, c, a) in p {
                let col = BackendColor {
                    alpha: a as f64 / 255.0,
                    rgb: (c[0], c[1], c[2]),
                };
                b.draw_pixel((x, y), col).map_err(e)?;
            }
            Ok(())
        }
        Op::Clip(_) => Ok(()),
    }
}

impl Canvas {
    /// A `width`×`height` canvas filled with `bg`.
    pub fn new(width: u32, height: u32, bg: Rgb) -> Self {
        let mut c = Canvas {
            width,
            height,
            px: vec![0; width as usize * height as usize * 3],
            ops: Vec::new(),
            clip: [0, 0, width as i32, height as i32],
            before_clip: None,
        };
        c.fill_rect(0, 0, width as i32, height as i32, bg);
        c
    }

    fn draw(&mut self, op: Op) {
        if self.width > 0 && self.height > 0 {
            let mut b = BitMapBackend::with_buffer(&mut self.px, (self.width, self.height));
            // Drawing into memory with a registered font cannot fail.
            replay(&mut b, &op, false).expect("bitmap drawing");
        }
        self.ops.push(op);
    }

    /// Limit all drawing to the pixel rectangle `[x0, y0, x1, y1)` (intersected with the
    /// canvas); `None` lifts the limit. Used to keep lines inside a plot frame.
    pub fn set_clip(&mut self, r: Option<[i32; 4]>) {
        let full = [0, 0, self.width as i32, self.height as i32];
        if let Some(saved) = self.before_clip.take() {
            // Undo whatever the clipped drawing put outside the clip rectangle.
            let [x0, y0, x1, y1] = self.clip;
            let w = self.width as usize;
            for y in 0..self.height as i32 {
                for x in 0..self.width as i32 {
                    if x < x0 || x >= x1 || y < y0 || y >= y1 {
                        let o = (y as usize * w + x as usize) * 3;
                        self.px[o..o + 3].copy_from_slice(&saved[o..o + 3]);
                    }
                }
            }
        }
        self.clip = match r {
            None => full,
            Some([x0, y0, x1, y1]) => [x0.max(0), y0.max(0), x1.min(full[2]), y1.min(full[3])],
        };
        if r.is_some() {
            self.before_clip = Some(self.px.clone());
        }
        self.ops.push(Op::Clip(r.map(|_| self.clip)));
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
        self.blend(x, y, c, 1.0);
    }

    /// Mix `c` into pixel (x, y) with opacity `alpha` ∈ [0, 1].
    pub fn blend(&mut self, x: i32, y: i32, c: Rgb, alpha: f64) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        if x < cx0 || y < cy0 || x >= cx1 || y >= cy1 {
            return;
        }
        let Some(o) = self.offset(x, y) else { return };
        let a8 = (alpha.clamp(0.0, 1.0) * 255.0).round() as u8;
        let a = a8 as f64 / 255.0;
        for (p, &ck) in self.px[o..o + 3].iter_mut().zip(&c) {
            *p = (*p as f64 * (1.0 - a) + ck as f64 * a).round() as u8;
        }
        // Pixels are recorded in runs (one SVG image layer per run), not drawn via plotters:
        // a pixel is already the primitive.
        match self.ops.last_mut() {
            Some(Op::Pixels(v)) => v.push((x, y, c, a8)),
            _ => self.ops.push(Op::Pixels(vec![(x, y, c, a8)])),
        }
    }

    /// Fill the `w`×`h` rectangle whose top-left pixel is (x, y).
    pub fn fill_rect(&mut self, x: i32, y: i32, w: i32, h: i32, c: Rgb) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        let x0 = x.max(cx0);
        let y0 = y.max(cy0);
        let x1 = x.saturating_add(w).min(cx1);
        let y1 = y.saturating_add(h).min(cy1);
        if x0 < x1 && y0 < y1 {
            self.draw(Op::Rect([x0, y0, x1, y1], c));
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

    /// Filled disc of radius `r` around (cx, cy).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        if cx.is_finite() && cy.is_finite() && r > 0.0 {
            self.draw(Op::Disc(
                (cx.floor() as i32, cy.floor() as i32),
                r.round().max(1.0) as u32,
                c,
            ));
        }
    }

    /// Line from (x0, y0) to (x1, y1), `width` pixels wide (≥ 1).
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, c: Rgb) {
        self.polyline(&[(x0, y0), (x1, y1)], width, c);
    }

    /// Connected line segments through `pts` (non-finite points are skipped).
    pub fn polyline(&mut self, pts: &[(f64, f64)], width: f64, c: Rgb) {
        // Pixel (x, y) covers [x, x+1): a point at x.5 is that pixel's centre.
        let p: Vec<(i32, i32)> = pts
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| {
                (
                    x.floor().clamp(-1e6, 1e6) as i32,
                    y.floor().clamp(-1e6, 1e6) as i32,
                )
            })
            .collect();
        if p.len() < 2 {
            return;
        }
        let w = width.round().max(1.0) as u32;
        // plotters does not clip; set_clip restores the pixels outside when the clip lifts.
        self.draw(Op::Path(p.clone(), w, c));
        if w > 2 {
            // Round caps and joins (plotters' thick lines are mitred polygons).
            for &(x, y) in &p {
                self.draw(Op::Disc((x, y), w / 2, c));
            }
        }
    }

    /// Draw `s` with its top-left at (x, y) at integer `scale`; returns the width drawn.
    pub fn text(&mut self, x: i32, y: i32, s: &str, scale: i32, c: Rgb) -> i32 {
        let scale = scale.max(1);
        if !s.is_empty() {
            self.draw(Op::Text {
                at: (x, y),
                s: s.to_string(),
                scale,
                vertical: false,
                c,
            });
        }
        font::text_width(s, scale)
    }

    /// Draw `s` anchored at (x, y) as `h`/`v` say.
    #[allow(clippy::too_many_arguments)]
    pub fn text_at(&mut self, x: i32, y: i32, s: &str, scale: i32, h: HAlign, v: VAlign, c: Rgb) {
        let w = font::text_width(s, scale);
        let cap = font::cap_height(scale);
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
        let cap = font::cap_height(scale);
        if !s.is_empty() {
            self.draw(Op::Text {
                at: (x - cap / 2, y + w / 2),
                s: s.to_string(),
                scale,
                vertical: true,
                c,
            });
        }
    }

    /// PNG-encode (RGB8) into `w`.
    pub fn encode_png<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        encode_png_raw(w, self.width, self.height, png::ColorType::Rgb, &self.px)
    }

    /// The picture as an SVG document (plotters' SVG backend; per-pixel layers as embedded PNG).
    pub fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let mut out = format!(
            "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
             xmlns=\"http://www.w3.org/2000/svg\">\n"
        );
        let mut clip_open = false;
        let mut k = 0;
        let mut n_clip = 0;
        while k < self.ops.len() {
            match &self.ops[k] {
                Op::Clip(r) => {
                    if clip_open {
                        out.push_str("</g>\n");
                        clip_open = false;
                    }
                    if let Some([x0, y0, x1, y1]) = r {
                        n_clip += 1;
                        out.push_str(&format!(
                            "<defs><clipPath id=\"clip{n_clip}\"><rect x=\"{x0}\" y=\"{y0}\" \
                             width=\"{}\" height=\"{}\"/></clipPath></defs>\
                             <g clip-path=\"url(#clip{n_clip})\">\n",
                            x1 - x0,
                            y1 - y0
                        ));
                        clip_open = true;
                    }
                    k += 1;
                }
                Op::Pixels(p) => {
                    out.push_str(&pixel_layer(p, w, h));
                    k += 1;
                }
                _ => {
                    // A run of vector ops: one plotters SVG document, its <svg> wrapper stripped.
                    let end = (k..self.ops.len())
                        .find(|&j| matches!(self.ops[j], Op::Clip(_) | Op::Pixels(_)))
                        .unwrap_or(self.ops.len());
                    let mut s = String::new();
                    {
                        let mut b = SVGBackend::with_string(&mut s, (w, h));
                        for op in &self.ops[k..end] {
                            replay(&mut b, op, true).expect("svg drawing");
                        }
                        b.present().expect("svg");
                    }
                    let body_start = s.find('>').map(|i| i + 1).unwrap_or(0);
                    let body_end = s.rfind("</svg>").unwrap_or(s.len());
                    out.push_str(s[body_start..body_end].trim_start_matches('\n'));
                    k = end;
                }
            }
        }
        if clip_open {
            out.push_str("</g>\n");
        }
        out.push_str("</svg>\n");
        out
    }

    /// The file bytes for `path`: SVG when its name ends in `.svg` (any case), PNG otherwise.
    pub fn encode_for(&self, path: &Path) -> Result<Vec<u8>> {
        if is_svg(path) {
            Ok(self.to_svg().into_bytes())
        } else {
            let mut bytes = Vec::new();
            self.encode_png(&mut bytes).map_err(|e| {
                Error::runtime(format!("{}: PNG encoding: {e}", crate::term::shown(&path)))
            })?;
            Ok(bytes)
        }
    }

    /// Write the canvas as a PNG file, atomically (temporary file + rename).
    pub fn save_png(&self, path: &Path) -> Result<()> {
        write_atomic_with(path, |w| self.encode_png(w))
    }

    /// Write PNG or SVG (by the name, see [`Canvas::encode_for`]), atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = self.encode_for(path)?;
        write_atomic_with(path, |mut w| std::io::Write::write_all(&mut w, &bytes))
    }
}

/// True when `path`'s name ends in `.svg` (any case).
pub fn is_svg(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

fn encode_png_raw<W: std::io::Write>(
    w: W,
    width: u32,
    height: u32,
    color: png::ColorType,
    data: &[u8],
) -> std::io::Result<()> {
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(color);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(data)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

/// A run of single pixels as an `<image>` holding an RGBA PNG of their bounding box.
fn pixel_layer(p: &[(i32, i32, Rgb, u8)], w: u32, h: u32) -> String {
    let inside =
        |&&(x, y, _, _): &&(i32, i32, Rgb, u8)| x >= 0 && y >= 0 && x < w as i32 && y < h as i32;
    let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for &(x, y, _, _) in p.iter().filter(inside) {
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
    }
    if x0 >= x1 {
        return String::new();
    }
    let (lw, lh) = ((x1 - x0) as usize, (y1 - y0) as usize);
    let mut rgba = vec![0u8; lw * lh * 4];
    for &(x, y, c, a) in p.iter().filter(inside) {
        let o = ((y - y0) as usize * lw + (x - x0) as usize) * 4;
        // Later pixels cover earlier ones, as on the raster.
        let (ao, an) = (rgba[o + 3] as f64 / 255.0, a as f64 / 255.0);
        let out_a = an + ao * (1.0 - an);
        for k in 0..3 {
            let v = (c[k] as f64 * an + rgba[o + k] as f64 * ao * (1.0 - an)) / out_a.max(1e-9);
            rgba[o + k] = v.round() as u8;
        }
        rgba[o + 3] = (out_a * 255.0).round() as u8;
    }
    let mut bytes = Vec::new();
    encode_png_raw(
        &mut bytes,
        lw as u32,
        lh as u32,
        png::ColorType::Rgba,
        &rgba,
    )
    .expect("png");
    format!(
        "<image x=\"{x0}\" y=\"{y0}\" width=\"{lw}\" height=\"{lh}\" \
         style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{}\"/>\n",
        super::base64::encode(&bytes)
    )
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
        let mut c = Canvas::new(50, 12, W);
        c.fill_rect(-5, -5, 10, 10, K);
        c.line(-10.0, 11.0, 60.0, 11.0, 1.0, [0, 0, 255]);
        c.text(23, 1, "Ag°", 1, [0, 128, 0]);
        assert!((23..43).any(|x| c.get(x, 5).is_some_and(|p| p[1] as i32 > p[0] as i32 + 60)));
        c.text_vertical(47, 6, "x", 1, K);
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
        assert_eq!((info.width, info.height), (50, 12));
        assert_eq!(&buf[..info.buffer_size()], c.pixels());
    }

    #[test]
    fn svg_has_every_kind_of_op_in_order() {
        let mut c = Canvas::new(40, 30, W);
        c.fill_rect(2, 2, 5, 5, [255, 0, 0]);
        c.put(20, 20, K);
        c.blend(21, 20, K, 0.5);
        c.set_clip(Some([0, 0, 20, 30]));
        c.line(0.0, 10.0, 40.0, 10.0, 2.0, [0, 0, 255]);
        c.set_clip(None);
        c.text(1, 15, "x=1°", 1, K);
        c.text_vertical(35, 15, "up", 1, K);
        let s = c.to_svg();
        assert!(s.starts_with("<svg width=\"40\" height=\"30\""), "{s}");
        assert!(s.trim_end().ends_with("</svg>"));
        assert_eq!(
            s.matches("<svg").count(),
            1,
            "inner documents are unwrapped"
        );
        let at = |pat: &str| s.find(pat).unwrap_or_else(|| panic!("no {pat} in {s}"));
        assert!(at("#FF0000") < at("data:image/png;base64,"));
        assert!(at("data:image/png;base64,") < at("clip-path=\"url(#clip1)\""));
        assert!(at("clip-path") < at("#0000FF"));
        assert!(at("x=1°") > at("#0000FF"));
        assert!(s.contains("rotate(270"));
        // The clipped line stops at the clip edge on the raster.
        assert_eq!(c.get(25, 10), Some(W));
        assert_eq!(c.get(10, 10), Some([0, 0, 255]));
    }
}
