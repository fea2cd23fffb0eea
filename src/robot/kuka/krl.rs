//! KRL's text form of a Cartesian pose (`FRAME`, `POS`, `E6POS`: `{X .., Y .., Z .., A .., B ..,
//! C .., ...}`) and its reading as the verified core's [`Pose`].
//!
//! KUKA's convention (KSS system variables, `$POS_ACT`): `X, Y, Z` in mm are the TCP (`$TOOL`)
//! in the base (`$BASE`); `A, B, C` in degrees are Euler angles about Z, then the new Y, then
//! the new X: `R = Rz(A) Ry(B) Rx(C)`. Components other than these six (`S`, `T`, `E1`..`E6`)
//! are read past.

use crate::pose::Pose;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// A pose value that is not a KRL Cartesian structure.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("not a KRL pose ({reason}): {text:?}")]
pub struct KrlPoseError {
    /// The text as received.
    pub text: String,
    /// What is wrong with it.
    pub reason: String,
}

/// Number of decimals written for `X, Y, Z` (mm): 0.1 um, below every robot's resolution.
const MM_DECIMALS: usize = 4;
/// Number of decimals written for `A, B, C` (degrees): 1e-6 degrees = 17 nrad.
const DEG_DECIMALS: usize = 6;

/// The `FRAME` literal of `pose` (`T_B_D`), as a KRL program reads it.
pub fn format_frame(pose: &Pose) -> String {
    let iso = pose.to_isometry();
    let t = iso.translation.vector;
    // nalgebra's euler_angles gives (roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll).
    let (c, b, a) = iso.rotation.euler_angles();
    let f = |v: f64, decimals: usize| {
        let s = format!("{v:.decimals$}");
        // A value that rounds to zero is written without its sign.
        match s.strip_prefix('-') {
            Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
            _ => s,
        }
    };
    format!(
        "{{X {}, Y {}, Z {}, A {}, B {}, C {}}}",
        f(t.x, MM_DECIMALS),
        f(t.y, MM_DECIMALS),
        f(t.z, MM_DECIMALS),
        f(a.to_degrees(), DEG_DECIMALS),
        f(b.to_degrees(), DEG_DECIMALS),
        f(c.to_degrees(), DEG_DECIMALS),
    )
}

/// The pose of `X, Y, Z` (mm) and `A, B, C` (degrees).
pub fn pose_from_xyzabc(xyz: [f64; 3], abc_deg: [f64; 3]) -> Pose {
    let [a, b, c] = abc_deg.map(f64::to_radians);
    Pose::from_isometry(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(c, b, a),
    ))
}

//= spec/robot-link.md#poses
//# A pose read from the controller MUST be parsed from its named components X, Y, Z, A, B
//# and C in any order; a value that is not a structure, lacks one of them or holds a number
//# that is not finite MUST be refused with an error that quotes it.
/// Parses a KRL Cartesian structure (`{E6POS: X 1.5, Y -2, Z 300, A 0, B 90, C 0, S 6, T 27}`
/// or the same without the type name) as `T_B_D`.
pub fn parse_pose(text: &str) -> Result<Pose, KrlPoseError> {
    let fail = |reason: &str| KrlPoseError {
        text: text.to_owned(),
        reason: reason.to_owned(),
    };
    let inner = text
        .trim()
        .strip_prefix('{')
        .and_then(|s| s.strip_suffix('}'))
        .ok_or_else(|| fail("not enclosed in braces"))?;
    // An optional type name: `E6POS:`.
    let inner = match inner.split_once(':') {
        Some((ty, rest))
            if ty
                .trim()
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_') =>
        {
            rest
        }
        _ => inner,
    };
    let mut values: [Option<f64>; 6] = [None; 6];
    for item in inner.split(',') {
        let item = item.trim();
        if item.is_empty() {
            continue;
        }
        let (name, value) = item
            .split_once(char::is_whitespace)
            .ok_or_else(|| fail(&format!("component {item:?} has no value")))?;
        let slot = match name.to_ascii_uppercase().as_str() {
            "X" => 0,
            "Y" => 1,
            "Z" => 2,
            "A" => 3,
            "B" => 4,
            "C" => 5,
            _ => continue,
        };
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| fail(&format!("component {name} = {value:?} is not a number")))?;
        if !v.is_finite() {
            return Err(fail(&format!("component {name} is not finite")));
        }
        if values[slot].replace(v).is_some() {
            return Err(fail(&format!("component {name} given twice")));
        }
    }
    let mut out = [0.0; 6];
    for (i, (v, name)) in values
        .iter()
        .zip(["X", "Y", "Z", "A", "B", "C"])
        .enumerate()
    {
        out[i] = v.ok_or_else(|| fail(&format!("component {name} missing")))?;
    }
    Ok(pose_from_xyzabc(
        [out[0], out[1], out[2]],
        [out[3], out[4], out[5]],
    ))
}

/// Parses a KRL `INT` value.
pub fn parse_int(text: &str) -> Option<i64> {
    text.trim().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Elementary rotations written out (independent of nalgebra's Euler convention).
    fn rz(a: f64) -> [[f64; 3]; 3] {
        let (s, c) = a.sin_cos();
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }
    fn ry(a: f64) -> [[f64; 3]; 3] {
        let (s, c) = a.sin_cos();
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }
    fn rx(a: f64) -> [[f64; 3]; 3] {
        let (s, c) = a.sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }
    fn mul(p: [[f64; 3]; 3], q: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3).map(|k| p[i][k] * q[k][j]).sum();
            }
        }
        r
    }

    #[test]
    fn abc_is_z_then_new_y_then_new_x_in_degrees() {
        let (a, b, c) = (30.0f64, -20.0f64, 75.0f64);
        let want = mul(
            mul(rz(a.to_radians()), ry(b.to_radians())),
            rx(c.to_radians()),
        );
        let got = pose_from_xyzabc([1.0, 2.0, 3.0], [a, b, c]).rotation_matrix();
        for i in 0..3 {
            for j in 0..3 {
                assert!((got[i][j] - want[i][j]).abs() < 1e-12, "{i}{j}");
            }
        }
        // KUKA's A = 90 degrees turns the tool's X axis onto the base's Y axis.
        let r = pose_from_xyzabc([0.0; 3], [90.0, 0.0, 0.0]).rotation_matrix();
        assert!((r[1][0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn parse_reads_e6pos_in_any_order_and_skips_other_components() {
        //= spec/robot-link.md#poses
        //= type=test
        //# A pose read from the controller MUST be parsed from its named components X, Y, Z, A, B
        //# and C in any order; a value that is not a structure, lacks one of them or holds a number
        //# that is not finite MUST be refused with an error that quotes it.
        let p = parse_pose(
            "{E6POS: S 6, T 27, C 0.0, B 0.0, A 90.0, Z 300.5, Y -2.25, X 1000.0, E1 0.0}",
        )
        .unwrap();
        let t = p.translation_part();
        assert_eq!((t.x, t.y, t.z), (1000.0, -2.25, 300.5));
        assert!((p.rotation_matrix()[1][0] - 1.0).abs() < 1e-12);
        let bare = parse_pose("{x 1, y 2, z 3, a 0, b 0, c 0}").unwrap();
        assert_eq!(bare.translation_part().z, 3.0);
        for bad in [
            "X 1, Y 2, Z 3, A 0, B 0, C 0",
            "{X 1, Y 2, Z 3, A 0, B 0}",
            "{X 1, Y 2, Z nan, A 0, B 0, C 0}",
            "{X 1, Y 2, Z inf, A 0, B 0, C 0}",
            "{X 1, Y 2, Z 3, A 0, B 0, C zero}",
            "{X 1, X 2, Y 2, Z 3, A 0, B 0, C 0}",
            "{X1}",
            "",
        ] {
            let e = parse_pose(bad).unwrap_err();
            assert_eq!(e.text, bad);
            assert!(e.to_string().contains(bad), "{e}");
        }
    }

    #[test]
    fn a_formatted_frame_reads_back_within_its_stated_resolution() {
        let p = pose_from_xyzabc([812.34567, -45.6789, 1200.0001], [-170.5, 12.25, 179.9]);
        let back = parse_pose(&format_frame(&p)).unwrap();
        let d = (back.inverse() * p).translation_part().norm().0;
        assert!(d < 1e-4, "{d}");
        assert!((back.inverse() * p).rotation_angle().0 < 1e-7);
        assert_eq!(
            format_frame(&Pose::identity()),
            "{X 0.0000, Y 0.0000, Z 0.0000, A 0.000000, B 0.000000, C 0.000000}"
        );
    }
}
