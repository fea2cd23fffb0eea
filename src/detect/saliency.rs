//! Stage 1 of the saliency-snake method (paper Section 3, Fig. 8): the saliency map.
//!
//! Method: frequency-tuned saliency (Achanta, Hemami, Estrada & Susstrunk, CVPR 2009) on a
//! grey image: `S(x) = |I_mu - (G * I)(x)|`, the distance of the slightly blurred image from
//! a reference level `I_mu`. Achanta take the image mean; this module takes the *median*,
//! the level of the surface as long as the hole covers less than half of the image. With
//! the mean, the surface's own saliency grows with the hole's area fraction (a region of
//! interest around one hole is about one third hole) and crosses `T_s`; with the median it
//! stays near zero whatever the fraction. It is chosen over spectral residual (Hou & Zhang 2007) because (a) it keeps
//! the full extent of the salient region with sharp borders at the working resolution,
//! where spectral residual highlights only the region's edges and needs a coarse (64 px)
//! image whose contours are too rough to vote ellipses on; (b) it is polarity-free (a dark
//! hole on a bright surface and a bright hole on a dark one are both salient); (c) it costs
//! O(N) with no FFT. See spec/detector.md, section "Saliency".
//!
//! The map is computed on the image box-downsampled by an integer factor `f` (the voting
//! only needs the coarse shape; the snake and sub-pixel stages go back to full resolution).
//! Downsampled pixel `i` averages full pixels `f i .. f i + f - 1`, so its centre is at full
//! coordinate `(i + 0.5) f - 0.5`.

use crate::image::GreyImage;

/// A single-channel f32 image, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Values, row-major.
    pub data: Vec<f32>,
}

/// An 8-bit map (saliency or binary), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct ByteImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Values, row-major.
    pub data: Vec<u8>,
}

/// The image box-averaged over `f x f` blocks (incomplete blocks at the right and bottom
/// edges are dropped). `f = 1` copies the image. Values are in the image's own grey scale.
pub fn downsample(img: &GreyImage, f: usize) -> FloatImage {
    let f = f.max(1);
    let (w, h) = (img.width() / f, img.height() / f);
    let (w, h) = (w.max(1), h.max(1));
    let f_u = f.min(img.width());
    let f_v = f.min(img.height());
    let mut acc = vec![0u32; w];
    let mut data = Vec::with_capacity(w * h);
    let norm = 1.0 / (f_u * f_v) as f32;
    for j in 0..h {
        acc.iter_mut().for_each(|a| *a = 0);
        for v in j * f_v..(j + 1) * f_v {
            let row = &img.row(v)[..w * f_u];
            for (a, s) in acc.iter_mut().zip(row.chunks_exact(f_u)) {
                *a += s.iter().map(|&x| u32::from(x)).sum::<u32>();
            }
        }
        data.extend(acc.iter().map(|&a| a as f32 * norm));
    }
    FloatImage {
        width: w,
        height: h,
        data,
    }
}

/// Separable 5-tap binomial blur (1 4 6 4 1)/16, σ = 1 px, with clamped borders.
pub fn binomial_blur(img: &FloatImage) -> FloatImage {
    const K: [f32; 5] = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];
    let (w, h) = (img.width, img.height);
    let clamp = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let mut tmp = vec![0f32; w * h];
    for v in 0..h {
        let row = &img.data[v * w..(v + 1) * w];
        let out = &mut tmp[v * w..(v + 1) * w];
        let tap = |u: usize| {
            let mut s = 0.0;
            for (k, kv) in K.iter().enumerate() {
                s += kv * row[clamp(u as isize + k as isize - 2, w)];
            }
            s
        };
        if w < 5 {
            for (u, o) in out.iter_mut().enumerate() {
                *o = tap(u);
            }
            continue;
        }
        // Interior without clamping; the two columns at each end with it.
        for (o, win) in out[2..w - 2].iter_mut().zip(row.windows(5)) {
            *o = K[0] * win[0] + K[1] * win[1] + K[2] * win[2] + K[3] * win[3] + K[4] * win[4];
        }
        for u in [0, 1, w - 2, w - 1] {
            out[u] = tap(u);
        }
    }
    let mut out = vec![0f32; w * h];
    for v in 0..h {
        for (k, kv) in K.iter().enumerate() {
            let src = clamp(v as isize + k as isize - 2, h);
            let (o, t) = (&mut out[v * w..(v + 1) * w], &tmp[src * w..(src + 1) * w]);
            for (a, b) in o.iter_mut().zip(t) {
                *a += kv * b;
            }
        }
    }
    FloatImage {
        width: w,
        height: h,
        data: out,
    }
}

/// The median of the values (0 for none), to 1/4096 of their range: a histogram of 4096
/// bins between the smallest and largest value, then linear interpolation in the bin.
fn median(values: &[f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let (lo, hi) = values
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !(hi > lo) {
        return lo;
    }
    const BINS: usize = 4096;
    let k = (BINS as f32 - 1.0) / (hi - lo);
    let mut hist = vec![0u32; BINS];
    for &x in values {
        hist[((x - lo) * k) as usize] += 1;
    }
    let half = values.len() as u64 / 2;
    let mut acc = 0u64;
    for (i, &c) in hist.iter().enumerate() {
        if acc + u64::from(c) > half {
            let frac = (half - acc) as f32 / c as f32;
            return lo + (i as f32 + frac) / k;
        }
        acc += u64::from(c);
    }
    hi
}

/// The frequency-tuned saliency map of a (downsampled) image, normalised to 0..=255
/// (min -> 0, max -> 255), with the median as reference level. A constant image gives an
/// all-zero map.
pub fn frequency_tuned(img: &FloatImage) -> ByteImage {
    let blurred = binomial_blur(img);
    let mean = median(&img.data);
    let s: Vec<f32> = blurred.data.iter().map(|&x| (x - mean).abs()).collect();
    let (lo, hi) = s
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let data = if hi > lo {
        let k = 255.0 / (hi - lo);
        s.iter()
            .map(|&x| ((x - lo) * k).round().clamp(0.0, 255.0) as u8)
            .collect()
    } else {
        vec![0; s.len()]
    };
    ByteImage {
        width: img.width,
        height: img.height,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::BitDepth;

    #[test]
    fn downsample_averages_blocks() {
        let data: Vec<u16> = (0..16).collect();
        let img = GreyImage::new(4, 4, BitDepth::Eight, data).unwrap();
        let d = downsample(&img, 2);
        assert_eq!((d.width, d.height), (2, 2));
        assert_eq!(d.data, vec![2.5, 4.5, 10.5, 12.5]);
    }

    #[test]
    fn dark_disc_on_bright_ground_is_salient() {
        let (w, h) = (64, 48);
        let mut data = vec![200u16; w * h];
        for v in 0..h {
            for u in 0..w {
                if (u as f64 - 30.0).hypot(v as f64 - 20.0) < 8.0 {
                    data[v * w + u] = 20;
                }
            }
        }
        let img = GreyImage::new(w, h, BitDepth::Eight, data).unwrap();
        let s = frequency_tuned(&downsample(&img, 1));
        assert_eq!(s.data[20 * w + 30], 255);
        assert!(s.data[5 * w + 5] < 10, "{}", s.data[5 * w + 5]);
    }
}
