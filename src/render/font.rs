//! Text metrics and the embedded font: DejaVu Sans (Bitstream Vera licence, see
//! `assets/fonts/DejaVuSans-LICENSE.txt`), compiled into the binary and registered with plotters'
//! `ab_glyph` text backend, so pictures render the same pixels everywhere without system fonts.
//!
//! Sizes are given as the integer `scale` the pictures use for layout (1 for normal pictures, 2
//! for README-sized ones); one scale unit is an 11-pixel font (cap height about 7 pixels).

use std::sync::Once;

use plotters::style::{register_font, FontStyle, IntoFont};

/// The font family name registered with plotters.
pub const FAMILY: &str = "sans-serif";
/// Line height in pixels per unit of scale (ascent + descent + a small gap).
pub const LINE_H: i32 = 12;
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Register the embedded font with plotters (idempotent; every text entry point calls it).
pub fn ensure_registered() {
    REGISTER.call_once(|| {
        if register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            panic!("embedded DejaVuSans.ttf does not parse");
        }
    });
}

/// Font size in pixels for layout `scale` (plotters/ab_glyph: ascent − descent).
pub fn size_px(scale: i32) -> f64 {
    11.0 * scale.max(1) as f64
}

/// Cap height in pixels at `scale` (DejaVu Sans: 0.729 em, em = size / 1.164).
pub fn cap_height(scale: i32) -> i32 {
    (size_px(scale) * 0.626).round() as i32
}

/// Width in pixels of `s` at `scale` (advances and kerning of the embedded font).
pub fn text_width(s: &str, scale: i32) -> i32 {
    if s.is_empty() {
        return 0;
    }
    ensure_registered();
    let font = (FAMILY, size_px(scale)).into_font();
    font.box_size(s).map(|(w, _)| w as i32).unwrap_or(0)
}

/// Height in pixels of one line at `scale` (cap height + descender).
pub fn text_height(scale: i32) -> i32 {
    (size_px(scale) * 0.83).round() as i32
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn widths_grow_with_text_and_scale() {
        let a = text_width("0", 1);
        assert!((4..=8).contains(&a), "digit advance {a}");
        assert!(text_width("000", 1) >= 3 * a - 1);
        assert!(text_width("180°", 2) > text_width("180°", 1));
        assert_eq!(text_width("", 1), 0);
    }
}
