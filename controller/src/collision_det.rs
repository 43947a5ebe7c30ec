//! CollisionDet, thesis Algorithm 4.2: is a point inside a Cartesian rectangle (closed)?

use crate::obstacle::Rect;

/// Algorithm 4.2 lines 1–4. The point's traverse is in [−180, 180) (Eq. 4.5); a rectangle may
/// end at +180, so the point is also tried one turn up (the same configuration, thesis §4.1:
/// "+180° and −180° represent the same position").
#[inline]
pub fn collision_det(p: [f64; 2], o: &Rect) -> bool {
    let in_t =
        (p[0] <= o.t[1] && p[0] >= o.t[0]) || (p[0] + 360.0 <= o.t[1] && p[0] + 360.0 >= o.t[0]);
    in_t && p[1] <= o.e[1] && p[1] >= o.e[0]
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn closed_rectangle_and_wrap() {
        let r = Rect {
            t: [20.0, 25.0],
            e: [-10.0, 30.0],
        };
        assert!(collision_det([20.0, 30.0], &r));
        assert!(!collision_det([19.99, 0.0], &r));
        let edge = Rect {
            t: [170.0, 180.0],
            e: [0.0, 1.0],
        };
        assert!(collision_det([-180.0, 0.5], &edge));
    }
}
