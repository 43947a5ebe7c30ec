//! Colour maps and the fixed colours of C-space pictures.

use super::Rgb;

/// Free configuration (clear, light).
pub const FREE: Rgb = [247, 247, 242];
/// Colliding configuration.
pub const OCCUPIED: Rgb = [196, 52, 44];
/// Colliding configuration in a clearance picture (the colour map shows only free ones).
pub const COLLISION_DARK: Rgb = [40, 40, 40];
/// A planned path.
pub const PATH: Rgb = [22, 96, 230];
/// Path start marker.
pub const START: Rgb = [0, 160, 70];
/// Path target marker.
pub const TARGET: Rgb = [240, 140, 0];
/// Text, ticks and frames.
pub const INK: Rgb = [20, 20, 20];
/// Light grid lines.
pub const GRID: Rgb = [205, 205, 205];
/// Picture background.
pub const BACKGROUND: Rgb = [255, 255, 255];

/// Matplotlib's viridis, sampled at nine evenly spaced points (perceptually uniform,
/// colour-blind safe, prints well in grey).
const VIRIDIS: [Rgb; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Viridis at `t` ∈ [0, 1] (clamped; NaN maps to 0), linear between the samples.
pub fn viridis(t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let f = t * (VIRIDIS.len() - 1) as f64;
    let i = (f.floor() as usize).min(VIRIDIS.len() - 2);
    lerp(VIRIDIS[i], VIRIDIS[i + 1], f - i as f64)
}

/// Linear mix of two colours, `t` = 0 gives `a`.
pub fn lerp(a: Rgb, b: Rgb, t: f64) -> Rgb {
    let t = t.clamp(0.0, 1.0);
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
    [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2])]
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn viridis_ends_and_monotone_luminance() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
        let lum = |c: Rgb| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut prev = -1.0;
        for k in 0..=100 {
            let l = lum(viridis(k as f64 / 100.0));
            assert!(l >= prev - 0.5, "luminance drops at {k}");
            prev = l;
        }
    }
}
