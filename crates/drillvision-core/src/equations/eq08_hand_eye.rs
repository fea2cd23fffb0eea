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

/// The planar part of eq. (8), `p_D = A p_T + t` with `A = [[cos a, sin a], [-sin a, cos a]]`
/// and `t` the printed translation column: the specialised form for loops that map many points
/// (the Monte Carlo error model, the servo loop). Tested equal to [`hand_eye_matrix`] and to the
/// composition [`hand_eye`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PlanarHandEye {
    /// The 2x2 rotation block of `T_D_T`, row-major.
    pub rotation: [[f64; 2]; 2],
    /// The translation of `T_D_T` in the drill TCP's XY plane, mm.
    pub translation: [f64; 2],
}

impl PlanarHandEye {
    /// Eq. (8) for `alpha`, `(x0, y0)` and `L`, as printed.
    pub fn new(alpha: Radians, origin: PlanePoint, l: Millimetres) -> Self {
        Self::of_matrix(&hand_eye_matrix(alpha, origin, l))
    }

    /// The XY block of a hand-eye matrix `T_D_T` whose Z axis is the drill axis (rows 0-1,
    /// columns 0, 1 and 3).
    pub fn of_matrix(m: &HomogeneousMatrix) -> Self {
        let r = &m.rows;
        Self {
            rotation: [[r[0][0], r[0][1]], [r[1][0], r[1][1]]],
            translation: [r[0][3], r[1][3]],
        }
    }

    /// A point of the camera TCP's XY plane (mm) -> the drill TCP's XY plane: `A p + t`.
    #[inline]
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let (a, t) = (&self.rotation, &self.translation);
        [
            a[0][0] * p[0] + a[0][1] * p[1] + t[0],
            a[1][0] * p[0] + a[1][1] * p[1] + t[1],
        ]
    }
}

/// The first-order sensitivities of eq. (8)'s planar map `p_D = A(alpha) p + t(alpha, x0, y0,
/// L)` at one point `p`: each field is the partial derivative of `p_D` (mm) with respect to one
/// parameter. The uncertainty model's analytic sensitivities take them from here, so that the
/// derivative of eq. (8) is written once, beside the equation, and tested against its
/// printed form by finite differences.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PlanarHandEyeSensitivities {
    /// `dA/dalpha p` (mm/rad): the rotation block's derivative applied to `p`.
    pub rotation_alpha: [f64; 2],
    /// `dt/dalpha` (mm/rad).
    pub translation_alpha: [f64; 2],
    /// `dt/dx0` (mm/mm).
    pub x0: [f64; 2],
    /// `dt/dy0` (mm/mm).
    pub y0: [f64; 2],
    /// `dt/dL` (mm/mm).
    pub l: [f64; 2],
}

impl PlanarHandEyeSensitivities {
    /// The derivative of `p_D` with respect to alpha: `dA/dalpha p + dt/dalpha`.
    pub fn alpha(&self) -> [f64; 2] {
        [
            self.rotation_alpha[0] + self.translation_alpha[0],
            self.rotation_alpha[1] + self.translation_alpha[1],
        ]
    }
}

/// The sensitivities of eq. (8) at `alpha`, `(x0, y0)` and the camera-TCP point `p` (mm):
/// the derivatives of the printed matrix's entries `[[c, s], [-s, c]]` and
/// `t = (-(x0 c + y0 s), -L - (y0 c - x0 s))`.
pub fn planar_sensitivities(
    alpha: Radians,
    origin: PlanePoint,
    p: [f64; 2],
) -> PlanarHandEyeSensitivities {
    let (s, c) = alpha.0.sin_cos();
    let (x0, y0) = (origin.x, origin.y);
    PlanarHandEyeSensitivities {
        rotation_alpha: [-s * p[0] + c * p[1], -c * p[0] - s * p[1]],
        translation_alpha: [x0 * s - y0 * c, y0 * s + x0 * c],
        x0: [-c, s],
        y0: [-s, -c],
        l: [0.0, -1.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensitivities_equal_central_differences_of_the_printed_matrix() {
        // Central differences of `hand_eye_matrix` applied to p (step 1e-6, error ~1e-12).
        let map = |a: f64, x0: f64, y0: f64, l: f64, p: [f64; 2]| {
            let m = hand_eye_matrix(Radians(a), PlanePoint::new(x0, y0), Millimetres(l));
            let q = m.transform_point(SpacePoint::new(p[0], p[1], 0.0));
            [q.x, q.y]
        };
        let h = 1e-6;
        for &(a, x0, y0, l, p) in &[
            (0.0, 0.0, 0.0, 60.0, [0.0, 0.0]),
            (0.02, 1.5, -0.7, 60.0, [0.3, -0.2]),
            (-0.4, -3.0, 2.5, 45.0, [2.0, 5.0]),
            (1.3, 0.2, 9.0, 120.0, [-7.0, 1.0]),
        ] {
            let sens = planar_sensitivities(Radians(a), PlanePoint::new(x0, y0), p);
            let diff = |f: &dyn Fn(f64) -> [f64; 2]| {
                let (up, down) = (f(h), f(-h));
                [(up[0] - down[0]) / (2.0 * h), (up[1] - down[1]) / (2.0 * h)]
            };
            let close = |got: [f64; 2], want: [f64; 2], what: &str| {
                for i in 0..2 {
                    assert!(
                        (got[i] - want[i]).abs() < 1e-7,
                        "{what}: {got:?} vs {want:?}"
                    );
                }
            };
            close(sens.alpha(), diff(&|e| map(a + e, x0, y0, l, p)), "alpha");
            close(sens.x0, diff(&|e| map(a, x0 + e, y0, l, p)), "x0");
            close(sens.y0, diff(&|e| map(a, x0, y0 + e, l, p)), "y0");
            close(sens.l, diff(&|e| map(a, x0, y0, l + e, p)), "L");
            // The rotation part alone: the derivative at the origin's translation held fixed.
            let rot = diff(&|e| {
                let q = map(a + e, x0, y0, l, p);
                let t = map(a + e, x0, y0, l, [0.0, 0.0]);
                [q[0] - t[0], q[1] - t[1]]
            });
            close(sens.rotation_alpha, rot, "dA/dalpha p");
        }
    }

    #[test]
    fn planar_form_equals_the_printed_matrix_and_the_composition() {
        for &(a, x0, y0, l) in &[
            (0.0, 0.0, 0.0, 60.0),
            (0.02, 1.5, -0.7, 60.0),
            (-0.4, -3.0, 2.5, 45.0),
            (1.3, 0.2, 9.0, 120.0),
        ] {
            let (a, o, l) = (Radians(a), PlanePoint::new(x0, y0), Millimetres(l));
            let planar = PlanarHandEye::new(a, o, l);
            let pose = hand_eye(a, o, l);
            for &(px, py) in &[(0.0, 0.0), (3.0, -4.0), (-11.0, 7.5)] {
                let q = planar.apply([px, py]);
                let r = camera_tcp_point_to_drill_tcp(&pose, PlanePoint::new(px, py));
                assert!((q[0] - r.x).abs() < 1e-12 && (q[1] - r.y).abs() < 1e-12);
            }
            // The rotation block is a rotation by -alpha (eq. 8's transpose of eq. 7's).
            assert!((planar.rotation[0][1] - a.0.sin()).abs() < 1e-15);
            assert!((planar.rotation[1][0] + a.0.sin()).abs() < 1e-15);
        }
    }

    #[test]
    fn the_array_centre_maps_to_minus_l() {
        let (a, o, l) = (Radians(0.02), PlanePoint::new(1.5, -0.7), Millimetres(60.0));
        let p = camera_tcp_point_to_drill_tcp(&hand_eye(a, o, l), o);
        assert!(p.distance(PlanePoint::new(0.0, -60.0)).0 < 1e-12);
    }
}
