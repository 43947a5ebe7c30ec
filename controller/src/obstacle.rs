//! Cartesian rectangles in the turret C-space (thesis §4.1, Fig. 4.3): traverse in [−180, 180],
//! elevation between the limits; every obstacle hangs from the lower or the upper elevation
//! limit, and the limits themselves are obstacles (Alg. 4.1 line 7, "ElvLimits").

use crate::math::rem_euclid;

/// Which elevation limit an obstacle adheres to (thesis §4.1): decides rise or depress in the
/// avoiding and emergency phases (Alg. 4.1 lines 25, 35).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hang {
    /// Adheres to the lower limit: avoided by rising.
    Lower,
    /// Adheres to the upper limit: avoided by depressing.
    Upper,
}

/// An axis-aligned rectangle `[t_lo, t_hi] × [e_lo, e_hi]` [deg], closed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub t: [f64; 2],
    pub e: [f64; 2],
}

impl Rect {
    /// Traverse width w_t^o (Eq. 4.7).
    pub fn width(&self) -> f64 {
        self.t[1] - self.t[0]
    }
}

/// One obstacle of Algorithm 4.1's list `O`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    pub rect: Rect,
    pub hang: Hang,
    /// Active from this time on [s] (a hatch that opens: thesis §4.1.1.4).
    pub active_from: f64,
    /// True for the two elevation-limit obstacles (Alg. 4.1 line 7, "ElvLimits").
    pub elv_limit: bool,
}

/// Extent [deg] of the elevation-limit obstacles beyond the limits (any value ≫ the
/// look-ahead distances works).
pub const LIMIT_DEPTH: f64 = 1.0e4;

impl Obstacle {
    /// An unused slot of a fixed-capacity obstacle set (never active).
    pub const EMPTY: Obstacle = Obstacle {
        rect: Rect {
            t: [0.0, 0.0],
            e: [0.0, 0.0],
        },
        hang: Hang::Lower,
        active_from: f64::INFINITY,
        elv_limit: false,
    };

    /// A user obstacle; `hang` from which limit it touches (lower wins if it touches both).
    pub fn new(rect: Rect, hang: Hang, active_from: f64) -> Self {
        Obstacle {
            rect,
            hang,
            active_from,
            elv_limit: false,
        }
    }

    /// The lower and upper elevation-limit obstacles for `range = [lower, upper]`.
    pub fn limits(range: [f64; 2]) -> [Obstacle; 2] {
        let lower = Obstacle {
            rect: Rect {
                t: [-180.0, 180.0],
                e: [range[0] - LIMIT_DEPTH, range[0]],
            },
            hang: Hang::Lower,
            active_from: f64::NEG_INFINITY,
            elv_limit: true,
        };
        let upper = Obstacle {
            rect: Rect {
                t: [-180.0, 180.0],
                e: [range[1], range[1] + LIMIT_DEPTH],
            },
            hang: Hang::Upper,
            active_from: f64::NEG_INFINITY,
            elv_limit: true,
        };
        [lower, upper]
    }

    /// Is it active at time `t`?
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.active_from
    }
}

/// Wrap a traverse angle into [−180, 180) (the `mod(· + 180, 360) − 180` of Eq. 4.5).
#[inline]
pub fn wrap180(x: f64) -> f64 {
    rem_euclid(x + 180.0, 360.0) - 180.0
}
