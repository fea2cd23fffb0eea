//! Eq. (12): `k_x_i = Delta x_i / Delta u_i`, `k_y_i = Delta y_i / Delta v_i`, `i = 1..6`, for the
//! six adjacent pairs along each axis.
//!
//! Given: the hole centres (px from the image centre) and the board pitch. Returned: six `k_x_i`
//! and six `k_y_i` (mm/px). `Delta x_i` is the pitch along X; `Delta u_i` is read as the
//! U-component `u_b - u_a` of the pixel difference of the pair (the paper: "pixel distances
//! between adjacent holes in the U-direction"), which must be > 0 (the pairs of
//! [`X_PAIRS`] run along +u). Under weak perspective with the grid turned by `alpha`,
//! `Delta u_i = p_x cos(alpha) / k_x`, so `k_x_i = k_x / cos(alpha)`: exact at `alpha = 0`, too
//! large by `sec(alpha) - 1 ~ alpha^2 / 2` otherwise (likewise `k_y`). See `spec/eq12.md`.

use super::{BoardHoleCentres, BoardPitch, EquationError};
use crate::units::MmPerPixel;
use serde::{Deserialize, Serialize};

/// The six pairs of X-adjacent holes `(a, b)`, `b` the +X neighbour of `a`, row by row.
pub const X_PAIRS: [(usize, usize); 6] = [(1, 2), (2, 3), (4, 5), (5, 6), (7, 8), (8, 9)];
/// The six pairs of Y-adjacent holes `(a, b)`, `b` the +Y neighbour of `a`, column by column.
pub const Y_PAIRS: [(usize, usize); 6] = [(1, 4), (4, 7), (2, 5), (5, 8), (3, 6), (6, 9)];

/// The per-pair scales of eq. (12).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairScales {
    /// `k_x_i` for the pairs of [`X_PAIRS`].
    pub kx: [MmPerPixel; 6],
    /// `k_y_i` for the pairs of [`Y_PAIRS`].
    pub ky: [MmPerPixel; 6],
}

/// Eq. (12) for all twelve pairs. Errors on a pair whose pixel difference along its axis is not
/// > 0 (misordered or coincident holes), or on a bad pitch.
pub fn pair_scales(
    centres: &BoardHoleCentres,
    pitch: &BoardPitch,
) -> Result<PairScales, EquationError> {
    BoardPitch::new(pitch.x, pitch.y)?;
    let mut kx = [MmPerPixel::ZERO; 6];
    let mut ky = [MmPerPixel::ZERO; 6];
    for (k, &(a, b)) in kx.iter_mut().zip(X_PAIRS.iter()) {
        //= spec/eq12.md#the-pair-scales
        //# Each k_x_i MUST be computed as the X pitch divided by the U-component u_b - u_a of
        //# the pixel difference of the i-th X-adjacent pair, and each k_y_i as the Y pitch
        //# divided by v_b - v_a of the i-th Y-adjacent pair.
        let du = centres.h(b).u - centres.h(a).u;
        //= spec/eq12.md#the-pair-scales
        //# A pair whose pixel difference along its axis is not greater than zero MUST be
        //# reported as an error that names the pair.
        if du <= 0.0 {
            return Err(EquationError::DegeneratePair {
                axis: 'u',
                from: a,
                to: b,
                delta_px: du,
            });
        }
        *k = MmPerPixel(pitch.x.0 / du);
    }
    for (k, &(a, b)) in ky.iter_mut().zip(Y_PAIRS.iter()) {
        let dv = centres.h(b).v - centres.h(a).v;
        if dv <= 0.0 {
            return Err(EquationError::DegeneratePair {
                axis: 'v',
                from: a,
                to: b,
                delta_px: dv,
            });
        }
        *k = MmPerPixel(pitch.y.0 / dv);
    }
    Ok(PairScales { kx, ky })
}
