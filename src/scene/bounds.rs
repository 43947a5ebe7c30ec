//! Numeric bounds of a scene (contract §1): what keeps every derived quantity finite in f32
//! and every allocation inside the memory budget. Checked on load, before anything is sampled.

use crate::math::Vec3;

/// Largest accepted |coordinate| [mm] of a vertex or point (after `translate`), a pivot or a
/// translation, and the largest `safe_distance`/`point_spacing`: 10¹⁵ mm (10⁹ km). Two such
/// points differ by ≤ 2·10¹⁵·√3, whose square (≈1.2·10³¹) and sums of a few squares stay far
/// below f32::MAX (3.4·10³⁸), so no rotation, distance or sphere bound overflows.
pub const MAX_COORD: f64 = 1e15;

/// The engine keeps positions in f32 in the scene's frame: a coordinate of magnitude `m` is
/// resolved only to `m·2⁻²³` (its unit in the last place, at most). A scene is refused when that
/// exceeds this fraction of min(δ, d_m), since rounding would then move points by more than a
/// small part of the distances the bits decide on — and nothing would say so (issue 25: the
/// same arm 10¹⁰ mm from the origin gave 0 of 18 collisions, exit 0).
pub const PRECISION_FRACTION: f64 = 0.01;

/// The spacing of f32 values near magnitude `m` (an upper bound: `m·ε`).
pub fn f32_resolution(m: f64) -> f64 {
    m * f32::EPSILON as f64
}

/// The largest magnitude whose f32 resolution is within [`PRECISION_FRACTION`] of `scale`.
pub fn max_resolved(scale: f64) -> f64 {
    PRECISION_FRACTION * scale / f32::EPSILON as f64
}

/// Largest accepted |angle| [deg] of a grid (`min`, `max`): 100 turns. Beyond it f64 angles lose
/// the precision the grid step needs, and nothing useful lies there.
pub const MAX_ANGLE: f64 = 36_000.0;

/// Largest number of grid values on one axis (the whole grid is bounded by memory anyway).
pub const MAX_AXIS_COUNT: f64 = (1u64 << 32) as f64;

/// Memory per sample point while sampling and building (point 12 B, de-duplication set entry
/// ≈ 55 B at its load factor, sphere tree and pose copies): measured peak ≈ 100 B, rounded up.
pub const BYTES_PER_SAMPLE: f64 = 128.0;

/// Memory per byte of a mesh or point-cloud file while parsing it (parser structures, vertex
/// copies, our triangle soup): at most ≈ 6 B per byte for OBJ `f 1 1 1` lines, rounded up.
pub const BYTES_PER_FILE_BYTE: f64 = 16.0;

/// A position field (pivot, translate): exactly three finite values within ±[`MAX_COORD`].
pub fn vec3(field: &str, v: &[f64]) -> Result<[f64; 3], String> {
    let d = direction3(field, v)?;
    if let Some(x) = d.iter().find(|x| x.abs() > MAX_COORD) {
        return Err(format!(
            "`{field}` value {x:e} is beyond ±{MAX_COORD:e} mm (transforms would overflow f32)"
        ));
    }
    Ok(d)
}

/// A direction field (axis): exactly three finite values, any magnitude (see [`unit_direction`]).
pub fn direction3(field: &str, v: &[f64]) -> Result<[f64; 3], String> {
    if v.len() != 3 {
        return Err(format!(
            "`{field}` has {} values, expected exactly 3 ([x, y, z])",
            v.len()
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("`{field}` has a NaN or infinite value ({x})"));
    }
    Ok([v[0], v[1], v[2]])
}

/// A length [mm] that must be finite, > 0 and ≤ [`MAX_COORD`].
pub fn length(field: &str, v: f64) -> Result<f64, String> {
    if !(v.is_finite() && v > 0.0) {
        return Err(format!(
            "`{field}` = {} must be finite and > 0",
            crate::term::num(v)
        ));
    }
    if v > MAX_COORD {
        return Err(format!("`{field}` = {v:e} is beyond {MAX_COORD:e} mm"));
    }
    Ok(v)
}

/// Index of the first point with a coordinate beyond ±[`MAX_COORD`] or not finite.
pub fn first_out_of_range(pts: impl IntoIterator<Item = Vec3>) -> Option<(usize, Vec3)> {
    pts.into_iter()
        .enumerate()
        .find(|(_, p)| !(p.is_finite() && p.abs().max_element() as f64 <= MAX_COORD))
}

/// A unit direction from `v` without overflow: scale by the largest |component| first, so
/// `[1e200, 1e200, 0]` gives `[√½, √½, 0]`; `None` for the zero vector.
pub fn unit_direction(v: [f64; 3]) -> Option<glam::DVec3> {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(m.is_finite() && m > 0.0) {
        return None;
    }
    let s = glam::DVec3::from_array(v) / m; // largest |component| is now 1: no overflow
    let d = s / s.length();
    d.is_finite().then_some(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_axes_normalise() {
        let d = unit_direction([1e200, 1e200, 0.0]).unwrap();
        assert!((d.x - 0.5f64.sqrt()).abs() < 1e-15 && d.z == 0.0);
        let d = unit_direction([1e-310, 0.0, 0.0]).unwrap();
        assert_eq!(d.x, 1.0);
        assert!(unit_direction([0.0; 3]).is_none());
    }

    #[test]
    fn vectors_have_exactly_three_values() {
        assert!(vec3("axis", &[1.0, 0.0, 0.0, 0.0])
            .unwrap_err()
            .contains("4 values"));
        assert!(vec3("axis", &[1.0, 0.0]).is_err());
        assert!(vec3("pivot", &[0.0, 0.0, 1e300]).is_err());
        assert!(vec3("pivot", &[0.0, 0.0, f64::NAN]).is_err());
        assert_eq!(vec3("pivot", &[1.0, 2.0, 3.0]).unwrap(), [1.0, 2.0, 3.0]);
    }
}
