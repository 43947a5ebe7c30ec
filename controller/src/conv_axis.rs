//! ConvAxis, thesis Algorithm 4.3 with the low-speed rule Eq. 4.9: converge on the elevation
//! axis (2) when an equivalent look-ahead position is near the top/bottom face, else on the
//! traverse axis (1).

use crate::obstacle::Rect;

/// Elevation (Alg. 4.3 line 4).
pub const CONV_ELEVATION: u8 = 2;
/// Traverse (Alg. 4.3 line 5).
pub const CONV_TRAVERSE: u8 = 1;

/// Algorithm 4.3: `d_e ≤ d_t + δ_e + ε` → elevation, else traverse (Eq. 4.9, ε = 10 % of δ_e,
/// thesis §4.1.1.3).
#[inline]
pub fn conv_axis(p: [f64; 2], o: &Rect, delta_e: f64) -> u8 {
    let eps = 0.1 * delta_e;
    // line 2
    let d_t = (o.t[1] - p[0]).abs().min((o.t[0] - p[0]).abs());
    let d_e = (o.e[1] - p[1]).abs().min((o.e[0] - p[1]).abs());
    // lines 3–5
    if d_e <= d_t + delta_e + eps {
        CONV_ELEVATION
    } else {
        CONV_TRAVERSE
    }
}
