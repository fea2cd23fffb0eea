//! Eq. (8): the hand-eye relationship `T_D_T = T_D_I * (T_T_I)^-1` (eq. 6 times the inverse
//! of eq. 7), printed as
//! `[[cos a, sin a, 0, -(x0 cos a + y0 sin a)], [-sin a, cos a, 0, -L - (y0 cos a - x0 sin a)],
//!   [0, 0, 1, 0], [0, 0, 0, 1]]`.
//!
//! Given: `alpha`, `(x0, y0)` of eq. (7) and `L` of eq. (6). Returned: `T_D_T`, the pose of the
//! camera TCP in the drill TCP: it maps a point measured in the camera TCP to drill-TCP
//! coordinates. Exact. See `spec/eq08.md`.

use super::eq06_drill_to_intermediate::drill_tcp_to_intermediate;
use super::eq07_camera_tcp_to_intermediate::camera_tcp_to_intermediate;
use crate::pose::{HomogeneousMatrix, Pose, SpacePoint};
use crate::units::{Millimetres, PlanePoint, Radians};

/// Eq. (8) as printed (closed form), as a matrix.
pub fn hand_eye_matrix(alpha: Radians, origin: PlanePoint, l: Millimetres) -> HomogeneousMatrix {
    let (s, c) = alpha.0.sin_cos();
    let (x0, y0) = (origin.x, origin.y);
    HomogeneousMatrix::from_rows([
        [c, s, 0.0, -(x0 * c + y0 * s)],
        [-s, c, 0.0, -l.0 - (y0 * c - x0 * s)],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

/// Eq. (8) by composition: `T_D_T = T_D_I * T_T_I^-1`.
pub fn hand_eye(alpha: Radians, origin: PlanePoint, l: Millimetres) -> Pose {
    //= spec/eq08.md#the-hand-eye-transform
    //# The hand-eye transform MUST be computed as T_D_T = T_D_I * (T_T_I)^-1, equation (6) times
    //# the inverse of equation (7).
    drill_tcp_to_intermediate(l) * camera_tcp_to_intermediate(alpha, origin).inverse()
}

/// A point measured in the camera TCP's XY plane (mm) -> the drill TCP's XY plane, by `T_D_T`.
/// The Z coordinate is 0 in both (the XY planes of D, I and T lie on the board plane).
pub fn camera_tcp_point_to_drill_tcp(t_d_t: &Pose, p_t: PlanePoint) -> PlanePoint {
    //= spec/eq08.md#mapping-measurements
    //# A point p measured in the camera TCP MUST be mapped to the drill TCP as T_D_T p.
    t_d_t.transform_point(SpacePoint::on_plane(p_t)).xy()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_array_centre_maps_to_minus_l() {
        let (a, o, l) = (Radians(0.02), PlanePoint::new(1.5, -0.7), Millimetres(60.0));
        let p = camera_tcp_point_to_drill_tcp(&hand_eye(a, o, l), o);
        assert!(p.distance(PlanePoint::new(0.0, -60.0)).0 < 1e-12);
    }
}
