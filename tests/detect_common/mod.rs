//! Helpers shared by the `detect_*` tests: hand-drawn images for the stage tests (the
//! accuracy tests use the simulator in `src/sim`).
#![allow(dead_code)]

use drillvision::detect::Ellipse;
use drillvision::image::{BitDepth, GreyImage};

/// A dark ellipse (grey `inside`) on a bright ground (`outside`) with 4x4 supersampled area
/// coverage of the edge pixels and a deterministic pseudo-random noise of peak-to-peak
/// amplitude `noise`.
pub fn disc(w: usize, h: usize, e: &Ellipse, inside: f64, outside: f64, noise: f64) -> GreyImage {
    discs(w, h, &[*e], inside, outside, noise)
}

/// Several dark ellipses on a bright ground (see [`disc`]).
pub fn discs(
    w: usize,
    h: usize,
    es: &[Ellipse],
    inside: f64,
    outside: f64,
    noise: f64,
) -> GreyImage {
    let mut data = vec![0u16; w * h];
    let mut state = 0x2545_F491_4F6C_DD1D_u64;
    for v in 0..h {
        for u in 0..w {
            let mut c = 0;
            let near = es
                .iter()
                .any(|e| e.sampson_distance([u as f64, v as f64]) < 1.5);
            if near {
                for sv in 0..4 {
                    for su in 0..4 {
                        let x = u as f64 - 0.375 + su as f64 * 0.25;
                        let y = v as f64 - 0.375 + sv as f64 * 0.25;
                        if es.iter().any(|e| e.sampson_distance([x, y]) < 0.0) {
                            c += 1;
                        }
                    }
                }
            }
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let r = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let f = c as f64 / 16.0;
            let x = outside + (inside - outside) * f + noise * r;
            data[v * w + u] = x.round().clamp(0.0, 255.0) as u16;
        }
    }
    GreyImage::new(w, h, BitDepth::Eight, data).unwrap()
}

/// Centre distance (px) of a detection from an ellipse.
pub fn centre_error(d: &drillvision::detect::HoleDetection, e: &Ellipse) -> f64 {
    (d.center.u - e.cu).hypot(d.center.v - e.cv)
}
