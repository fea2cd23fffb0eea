//! The optics of the paper's camera in one place (Section 2.2: "a Baumer industrial camera
//! (1296×966 pixels) equipped with a 35 mm Fujinon lens", "visible area is 28 mm×21 mm"),
//! and what follows from them: the scales `k_x`, `k_y` (eq. 12), the magnification `m` of eq.
//! (3) and the object distance `z` (the Abbe lever of eq. 4). The simulated cell
//! (`robot::TrueCamera::paper`) and the shipped budget (`data/budgets/paper.toml`, checked by a
//! test) take them from here.
//!
//! The thin-lens relations: `m = p / k` (pixel pitch over the scale at the object), the object
//! distance from the lens's principal plane (the projection centre of the pinhole model)
//! `z = f (1 + 1/m)`, the principal distance (lens to sensor) `f (1 + m)`. The paper's "18°"
//! does not follow from a 35 mm lens and a 28 mm field (that gives about 6.8° across the width);
//! read as the angle over the 28 mm it would put the object at 88 mm, which a 35 mm lens cannot
//! image onto a 1/3" sensor at this scale. The lens and the field are taken as the sources.

/// A camera's sensor, lens and field at the object.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Optics {
    /// Focal length f, mm.
    pub focal_length_mm: f64,
    /// Pixel pitch of the sensor (square pixels), mm.
    pub pixel_pitch_mm: f64,
    /// Sensor width, px.
    pub width_px: usize,
    /// Sensor height, px.
    pub height_px: usize,
    /// Scale at the object along u, mm/px (the field's width over the sensor's).
    pub kx_mm_per_px: f64,
    /// Scale at the object along v, mm/px.
    pub ky_mm_per_px: f64,
}

impl Optics {
    /// The paper's camera. Sensor: the Baumer TXG13's Sony ICX445 (1/3", 1296 x 966 px of
    /// 3.75 um, Baumer's data sheet). Lens: 35 mm (Fujinon, the paper). Scales: the paper's
    /// 28 mm x 21 mm field over 1296 x 966 px, 0.0216 and 0.02174 mm/px (as the simulated
    /// cell has always used them; 28/1296 = 0.021605). The pixel rows and columns at the
    /// object differ by 0.6 % (21/966 against 28/1296): the paper's rounding of the field, kept
    /// so that the simulated camera exercises non-square scales.
    pub const PAPER: Optics = Optics {
        focal_length_mm: 35.0,
        pixel_pitch_mm: 3.75e-3,
        width_px: 1296,
        height_px: 966,
        kx_mm_per_px: 0.0216,
        ky_mm_per_px: 0.02174,
    };

    /// The magnification `m = p / k_x` (image size over object size).
    pub fn magnification(&self) -> f64 {
        self.pixel_pitch_mm / self.kx_mm_per_px
    }

    /// The object distance `z = f (1 + 1/m)` from the lens's principal plane (the projection
    /// centre) to the object plane, mm.
    pub fn object_distance_mm(&self) -> f64 {
        self.focal_length_mm * (1.0 + 1.0 / self.magnification())
    }

    /// The principal distance `f (1 + m)` (lens to sensor at focus), mm.
    pub fn principal_distance_mm(&self) -> f64 {
        self.focal_length_mm * (1.0 + self.magnification())
    }

    /// The field at the object, width x height, mm.
    pub fn field_mm(&self) -> [f64; 2] {
        [
            self.kx_mm_per_px * self.width_px as f64,
            self.ky_mm_per_px * self.height_px as f64,
        ]
    }

    /// The full angle of view across the width, degrees.
    pub fn horizontal_field_angle_deg(&self) -> f64 {
        2.0 * (0.5 * self.field_mm()[0] / self.object_distance_mm())
            .atan()
            .to_degrees()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_optics_by_hand() {
        // m = 3.75e-3 / 0.0216 = 0.173611; z = 35 (1 + 5.76) = 236.6 mm; f (1 + m) = 41.076 mm;
        // 2 atan(13.997 / 236.6) = 6.77 degrees.
        let o = Optics::PAPER;
        assert!((o.magnification() - 0.173_611_1).abs() < 1e-7);
        assert!((o.object_distance_mm() - 236.6).abs() < 1e-9);
        assert!((o.principal_distance_mm() - 41.076_389).abs() < 1e-6);
        assert!((o.horizontal_field_angle_deg() - 6.77).abs() < 0.005);
        let [w, h] = o.field_mm();
        assert!((w - 27.99).abs() < 0.01 && (h - 21.0).abs() < 0.01);
    }
}
