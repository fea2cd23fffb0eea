//! Stage 1 of the saliency-snake method (paper Section 3, Fig. 8): the saliency map.
//!
//! Method: frequency-tuned saliency (Achanta, Hemami, Estrada & Susstrunk, CVPR 2009) on a
//! grey image: `S(x) = |I_mu - (G * I)(x)|`, the distance of the slightly blurred image from
//! a reference level `I_mu`. Achanta take the image mean; this module takes the *median*
//! (of a quarter of the pixels, see [`reference_level`]),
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

/// The grey-level range of a whole image: smallest and largest value and the number of
/// pixels at full scale (saturated), gathered in the same pass as the downsampling.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct GreyRange {
    /// Smallest grey level.
    pub min: u16,
    /// Largest grey level.
    pub max: u16,
    /// Pixels at the image's full-scale value.
    pub at_full_scale: usize,
}

impl GreyRange {
    fn empty() -> Self {
        Self {
            min: u16::MAX,
            max: 0,
            at_full_scale: 0,
        }
    }

    /// Adds a row of pixels. Chunked with narrow counters so that the compiler vectorises
    /// the min, max and count.
    #[inline(always)]
    fn add(&mut self, row: &[u16], full_scale: u16) {
        for chunk in row.chunks(4096) {
            let (mut lo, mut hi, mut sat) = (u16::MAX, 0u16, 0u16);
            for &x in chunk {
                lo = lo.min(x);
                hi = hi.max(x);
                sat += u16::from(x == full_scale);
            }
            self.min = self.min.min(lo);
            self.max = self.max.max(hi);
            self.at_full_scale += usize::from(sat);
        }
    }

    /// Widens the range by a smallest and largest value whose pixels were not counted at
    /// full scale (see [`block_rows`]).
    fn widen(&mut self, lo: u16, hi: u16) {
        self.min = self.min.min(lo);
        self.max = self.max.max(hi);
    }

    /// The range of every pixel of the image.
    pub fn of(img: &GreyImage) -> Self {
        let mut r = Self::empty();
        r.add(img.pixels(), img.max_value());
        r
    }
}

/// The image box-averaged over `f x f` blocks (incomplete blocks at the right and bottom
/// edges are dropped). `f = 1` copies the image. Values are in the image's own grey scale.
pub fn downsample(img: &GreyImage, f: usize) -> FloatImage {
    downsample_with_range(img, f).0
}

/// [`downsample`], and the [`GreyRange`] of the whole image (dropped edge pixels included)
/// from the same pass over the pixels.
///
/// Each output row first sums its `f` input rows column by column (a vectorised add; for
/// `f = 4` the four rows at once), then sums the `f` columns of each block; the image is
/// read once, and a second time only to count full-scale pixels when there are any. On x86-64 CPUs with AVX2
/// the same code is compiled a second time for AVX2 (twice the vector width of the SSE2
/// baseline) and chosen at run time.
//= spec/detector.md#saliency
//# The downsampled image MUST hold at pixel (i, j) the mean of the full-resolution pixels of
//# columns `f i .. f i + f - 1` and rows `f j .. f j + f - 1`; the columns and rows of an
//# incomplete block at the right and bottom edges are dropped.
pub fn downsample_with_range(img: &GreyImage, f: usize) -> (FloatImage, GreyRange) {
    super::avx2::with_avx2(
        #[inline(always)]
        || downsample_with_range_portable(img, f),
    )
}

#[inline(always)]
fn downsample_with_range_portable(img: &GreyImage, f: usize) -> (FloatImage, GreyRange) {
    let f = f.max(1);
    let (w, h) = (img.width() / f, img.height() / f);
    let (w, h) = (w.max(1), h.max(1));
    let f_u = f.min(img.width());
    let f_v = f.min(img.height());
    let full_scale = img.max_value();
    let mut range = GreyRange::empty();
    let mut data = Vec::with_capacity(w * h);
    let norm = 1.0 / (f_u * f_v) as f32;
    // 16-bit column sums (twice the vector lanes) when a block's sum cannot overflow them.
    if u32::from(full_scale) * (f_u * f_v) as u32 <= u32::from(u16::MAX) {
        block_rows::<u16>(img, [w, h, f_u, f_v], norm, &mut range, &mut data);
    } else {
        block_rows::<u32>(img, [w, h, f_u, f_v], norm, &mut range, &mut data);
    }
    for v in h * f_v..img.height() {
        range.add(img.row(v), full_scale);
    }
    let image = FloatImage {
        width: w,
        height: h,
        data,
    };
    (image, range)
}

/// The block rows of [`downsample_with_range_portable`] with column sums in `A` (`[w, h]`
/// blocks of `f_u x f_v` pixels), adding each pixel row to the grey range as it goes.
///
/// One loop per pixel row does the column sums and the row's smallest and largest value;
/// the pixels at full scale are counted only when some pixel reached it (a second pass over
/// the image that a correctly exposed frame never pays).
#[inline(always)]
fn block_rows<A>(
    img: &GreyImage,
    [w, h, f_u, f_v]: [usize; 4],
    norm: f32,
    range: &mut GreyRange,
    data: &mut Vec<f32>,
) where
    A: Copy + Default + From<u16> + Into<u32> + std::ops::AddAssign,
{
    let full_scale = img.max_value();
    let mut column_sums = vec![A::default(); w * f_u];
    let (mut lo, mut hi) = (u16::MAX, 0u16);
    for j in 0..h {
        if f_v == 4 {
            // The default factor: the four rows summed in registers, one store per column.
            let rows: [&[u16]; 4] = std::array::from_fn(|k| img.row(4 * j + k));
            let body = w * f_u;
            let (r0, r1, r2, r3) = (
                &rows[0][..body],
                &rows[1][..body],
                &rows[2][..body],
                &rows[3][..body],
            );
            let sums = &mut column_sums[..body];
            for u in 0..body {
                let (x0, x1, x2, x3) = (r0[u], r1[u], r2[u], r3[u]);
                let mut s = A::from(x0);
                s += A::from(x1);
                s += A::from(x2);
                s += A::from(x3);
                sums[u] = s;
                lo = lo.min(x0.min(x1)).min(x2.min(x3));
                hi = hi.max(x0.max(x1)).max(x2.max(x3));
            }
            for row in rows {
                for &x in &row[body..] {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
            block_sums(&column_sums, f_u, norm, data);
            continue;
        }
        column_sums.fill(A::default());
        for v in j * f_v..(j + 1) * f_v {
            let (body, tail) = img.row(v).split_at(w * f_u);
            for (a, &x) in column_sums.iter_mut().zip(body) {
                *a += A::from(x);
                lo = lo.min(x);
                hi = hi.max(x);
            }
            for &x in tail {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        block_sums(&column_sums, f_u, norm, data);
    }
    range.widen(lo, hi);
    if hi == full_scale {
        range.at_full_scale += img.pixels()[..h * f_v * img.width()]
            .iter()
            .filter(|&&x| x == full_scale)
            .count();
    }
}

/// Appends the sums of consecutive blocks of `f` column sums, times `norm` (the block
/// sizes of the defaults unrolled).
#[inline(always)]
fn block_sums<T: Copy + Into<u32>>(sums: &[T], f: usize, norm: f32, out: &mut Vec<f32>) {
    fn blocks<T: Copy + Into<u32>, const F: usize>(sums: &[T], norm: f32, out: &mut Vec<f32>) {
        out.extend(
            sums.chunks_exact(F)
                .map(|s| s.iter().map(|&x| x.into()).sum::<u32>() as f32 * norm),
        );
    }
    match f {
        4 => blocks::<T, 4>(sums, norm, out),
        2 => blocks::<T, 2>(sums, norm, out),
        _ => out.extend(
            sums.chunks_exact(f)
                .map(|s| s.iter().map(|&x| x.into()).sum::<u32>() as f32 * norm),
        ),
    }
}

/// Separable 5-tap binomial blur (1 4 6 4 1)/16, σ = 1 px, with clamped borders.
pub fn binomial_blur(img: &FloatImage) -> FloatImage {
    blur_impl(img, |x| x)
}

/// The blur with `map` applied to each output value as it is stored (the saliency's
/// distance from the reference level is taken in the same pass).
#[inline(always)]
fn blur_impl(img: &FloatImage, map: impl Fn(f32) -> f32) -> FloatImage {
    if img.width == 0 || img.height == 0 {
        return img.clone();
    }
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
    for (v, o) in out.chunks_exact_mut(w).enumerate() {
        let row = |k: isize| {
            let src = clamp(v as isize + k - 2, h);
            &tmp[src * w..(src + 1) * w]
        };
        let (r0, r1, r2, r3, r4) = (row(0), row(1), row(2), row(3), row(4));
        for (u, a) in o.iter_mut().enumerate() {
            // Same order of additions as the horizontal pass.
            *a = map(K[0] * r0[u] + K[1] * r1[u] + K[2] * r2[u] + K[3] * r3[u] + K[4] * r4[u]);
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
#[inline(always)]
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
    // Bin `i` holds the values with `(x - lo) k` nearest to `i` (bins centred on the
    // integers), rounded by [`round_small`] in a loop that vectorises.
    let bins: Vec<u32> = values
        .iter()
        .map(|&x| round_small(((x - lo) * k).clamp(0.0, BINS as f32 - 1.0)))
        .collect();
    // Four interleaved histograms, so that runs of equal values (a flat surface) do not
    // serialise on one counter; summed afterwards.
    let mut hists = vec![[0u32; 4]; BINS];
    let mut quads = bins.chunks_exact(4);
    for q in &mut quads {
        hists[q[0] as usize][0] += 1;
        hists[q[1] as usize][1] += 1;
        hists[q[2] as usize][2] += 1;
        hists[q[3] as usize][3] += 1;
    }
    for &b in quads.remainder() {
        hists[b as usize][0] += 1;
    }
    let half = values.len() as u64 / 2;
    let mut acc = 0u64;
    for (i, h) in hists.iter().enumerate() {
        let c: u32 = h.iter().sum();
        if acc + u64::from(c) > half {
            // Linear within the bin, which spans `i - 1/2 .. i + 1/2`.
            let frac = (half - acc) as f32 / c as f32;
            return (lo + (i as f32 - 0.5 + frac) / k).clamp(lo, hi);
        }
        acc += u64::from(c);
    }
    hi
}

/// Lattice step of the pixels whose median is the reference level.
pub const REFERENCE_LATTICE: usize = 2;

/// The reference level `I_ref` of the saliency: the median of the pixels on every
/// [`REFERENCE_LATTICE`]-th row and column (a quarter of the (downsampled) image, still tens
/// of thousands of pixels on a frame: the surface level is as well determined, and the
/// histogram costs a quarter).
pub fn reference_level(img: &FloatImage) -> f32 {
    super::avx2::with_avx2(
        #[inline(always)]
        || reference_level_impl(img),
    )
}

#[inline(always)]
fn reference_level_impl(img: &FloatImage) -> f32 {
    const STEP: usize = REFERENCE_LATTICE;
    let mut lattice = Vec::with_capacity(img.data.len() / (STEP * STEP) + img.width + 1);
    for row in img.data.chunks_exact(img.width.max(1)).step_by(STEP) {
        // Every STEP-th value by whole groups (a loop that vectorises), then the rest.
        let groups = row.chunks_exact(STEP);
        let rest = groups.remainder().first().copied();
        lattice.extend(groups.map(|g| g[0]));
        lattice.extend(rest);
    }
    median(&lattice)
}

/// `y` in `0 .. 2^22` rounded to the nearest integer, ties to even, by the float-addition
/// trick: adding `1.5 * 2^23` leaves the integer part in the low 22 mantissa bits. Plain
/// arithmetic, so loops over it vectorise; Rust's saturating float-to-integer casts are
/// compiled element by element (they were more than half of the map's time, and most of
/// the reference level's).
#[inline(always)]
fn round_small(y: f32) -> u32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23
    (y + MAGIC).to_bits() & 0x3F_FFFF
}

/// `y` rounded to a level `0 ..= 255` (clamped first), ties to even ([`round_small`]).
#[inline(always)]
fn round_to_level(y: f32) -> u8 {
    round_small(y.clamp(0.0, 255.0)) as u8
}

/// The frequency-tuned saliency map of a (downsampled) image, normalised to 0..=255
/// (min -> 0, max -> 255), with the median as reference level. A constant image gives an
/// all-zero map.
//= spec/detector.md#saliency
//# The saliency of a downsampled pixel MUST be the distance |G * I - I_ref| of its 5x5 binomial
//# blur (weights 1, 4, 6, 4, 1 per axis, edges clamped) from the reference level I_ref, the median
//# of the pixels on every second row and column, mapped linearly so that the smallest value is 0
//# and the largest 255, rounded to the nearest integer (a constant image gives an all-zero map).
pub fn frequency_tuned(img: &FloatImage) -> ByteImage {
    frequency_tuned_with_reference(img).0
}

/// [`frequency_tuned`] and the reference level `I_ref` it used ([`reference_level`]).
pub fn frequency_tuned_with_reference(img: &FloatImage) -> (ByteImage, f32) {
    super::avx2::with_avx2(
        #[inline(always)]
        || frequency_tuned_impl(img),
    )
}

/// [`frequency_tuned`] with a given reference level instead of the median (the detector's
/// fallback when an occluder, not the surface, fills most of the frame).
pub fn frequency_tuned_at(img: &FloatImage, level: f32) -> ByteImage {
    super::avx2::with_avx2(
        #[inline(always)]
        || frequency_tuned_level(img, level),
    )
}

#[inline(always)]
fn frequency_tuned_impl(img: &FloatImage) -> (ByteImage, f32) {
    let mean = reference_level_impl(img);
    (frequency_tuned_level(img, mean), mean)
}

#[inline(always)]
fn frequency_tuned_level(img: &FloatImage, mean: f32) -> ByteImage {
    let s = blur_impl(img, |x| (x - mean).abs()).data;
    let (lo, hi) = s
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let data = if hi > lo {
        let k = 255.0 / (hi - lo);
        s.iter().map(|&x| round_to_level((x - lo) * k)).collect()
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

    /// The block average and grey range by their definitions, pixel by pixel.
    fn naive(img: &GreyImage, f: usize) -> (Vec<f32>, GreyRange) {
        let (fu, fv) = (f.min(img.width()), f.min(img.height()));
        let (w, h) = ((img.width() / f).max(1), (img.height() / f).max(1));
        let mut out = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let mut s = 0u32;
                for v in j * fv..(j + 1) * fv {
                    for u in i * fu..(i + 1) * fu {
                        s += u32::from(img.get(u, v).unwrap());
                    }
                }
                out.push(s as f32 * (1.0 / (fu * fv) as f32));
            }
        }
        let p = img.pixels();
        let range = GreyRange {
            min: *p.iter().min().unwrap(),
            max: *p.iter().max().unwrap(),
            at_full_scale: p.iter().filter(|&&x| x == img.max_value()).count(),
        };
        (out, range)
    }

    //= spec/detector.md#run-time-dispatch
    //= type=test
    //# The AVX2 copies of the downsampling, the reference level, the saliency map, the sub-pixel edge
    //# points and the robust fit MUST give the results of the baseline copies: the same block means,
    //# level and map, and edge points and ellipses within 1e-9 px.
    #[test]
    fn downsample_and_range_match_their_definitions() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // Every tenth pixel at full scale, none, or only the last pixel (in the columns and
        // rows the blocks drop): the full-scale count is taken only when one is present.
        for (w, h, depth, saturation) in [
            (37, 23, BitDepth::Eight, Some(10)),
            (64, 48, BitDepth::Sixteen, Some(10)),
            (5, 3, BitDepth::Eight, Some(10)),
            (37, 23, BitDepth::Eight, None),
            (64, 48, BitDepth::Sixteen, None),
            (37, 23, BitDepth::Eight, Some(0)),
        ] {
            let max = match depth {
                BitDepth::Eight => 255u16,
                _ => u16::MAX,
            };
            let mut data: Vec<u16> = (0..w * h)
                .map(|_| {
                    if saturation.is_some_and(|k| k > 0 && rng.random_range(0..k) == 0) {
                        max
                    } else {
                        rng.random_range(1..max)
                    }
                })
                .collect();
            if saturation == Some(0) {
                data[w * h - 1] = max;
            }
            let img = GreyImage::new(w, h, depth, data).unwrap();
            for f in 1..=6 {
                let (d, r) = downsample_with_range(&img, f);
                let (want, want_r) = naive(&img, f);
                assert_eq!((d.width * d.height), want.len(), "{w}x{h} f={f}");
                assert_eq!(d.data, want, "{w}x{h} f={f}");
                assert_eq!(r, want_r, "{w}x{h} f={f}");
                // The baseline build as well as the AVX2 one chosen at run time.
                assert_eq!(downsample_with_range_portable(&img, f), (d, r));
                assert_eq!(GreyRange::of(&img), want_r);
            }
        }
    }

    //= spec/detector.md#run-time-dispatch
    //= type=test
    //# The AVX2 copies of the downsampling, the reference level, the saliency map, the sub-pixel edge
    //# points and the robust fit MUST give the results of the baseline copies: the same block means,
    //# level and map, and edge points and ellipses within 1e-9 px.
    #[test]
    fn saliency_map_and_level_are_those_of_the_baseline_build() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for (w, h) in [(81, 61), (324, 241), (7, 5)] {
            let data: Vec<f32> = (0..w * h)
                .map(|i| {
                    let (u, v) = ((i % w) as f32, (i / w) as f32);
                    let hole = (u - w as f32 / 2.0).hypot(v - h as f32 / 2.0) < h as f32 / 4.0;
                    (if hole { 40.0 } else { 180.0 }) + rng.random_range(-9.0..9.0)
                })
                .collect();
            let img = FloatImage {
                width: w,
                height: h,
                data,
            };
            // The public functions run the AVX2 copy where the CPU has it; the `_impl`
            // functions called directly are the baseline build.
            assert_eq!(reference_level(&img), reference_level_impl(&img), "{w}x{h}");
            assert_eq!(
                frequency_tuned(&img),
                frequency_tuned_impl(&img).0,
                "{w}x{h}"
            );
        }
    }

    #[test]
    fn reference_level_is_the_median_of_the_lattice() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (w, h) = (41, 29);
        let data: Vec<f32> = (0..w * h).map(|_| rng.random_range(10.0..200.0)).collect();
        let img = FloatImage {
            width: w,
            height: h,
            data: data.clone(),
        };
        let mut lattice: Vec<f32> = (0..h)
            .step_by(REFERENCE_LATTICE)
            .flat_map(|v| (0..w).step_by(REFERENCE_LATTICE).map(move |u| (v, u)))
            .map(|(v, u)| data[v * w + u])
            .collect();
        assert_eq!(lattice.len(), 21 * 15);
        lattice.sort_by(f32::total_cmp);
        let exact = lattice[lattice.len() / 2];
        let got = reference_level(&img);
        assert!(
            (got - exact).abs() <= 190.0 / 4096.0 * 2.0,
            "{got} vs {exact}"
        );
    }

    #[test]
    fn median_at_the_ends_of_the_range_stays_in_it() {
        // A flat surface (most values equal to the smallest or the largest) puts the median
        // in an end bin, which is half as wide as the others.
        for flat in [100.0f32, 200.0] {
            let mut values: Vec<f32> = (0..1001).map(|i| 100.0 + i as f32 / 10.0).collect();
            values.extend(std::iter::repeat_n(flat, 3000));
            let m = median(&values);
            assert!((m - flat).abs() <= 100.0 / 4095.0, "{m} vs {flat}");
            assert!((100.0..=200.0).contains(&m));
        }
        assert_eq!(median(&[]), 0.0);
        assert_eq!(median(&[7.0; 5]), 7.0);
    }

    #[test]
    fn levels_round_to_nearest_with_ties_to_even() {
        for i in 0..=2550 {
            let y = i as f32 * 0.1;
            let want = y.round_ties_even() as u8;
            assert_eq!(round_to_level(y), want, "{y}");
        }
        assert_eq!(round_to_level(0.5), 0);
        assert_eq!(round_to_level(1.5), 2);
        assert_eq!(round_to_level(254.5), 254);
        assert_eq!(round_to_level(255.0001), 255);
        assert_eq!(round_to_level(-0.0), 0);
        assert_eq!(round_to_level(f32::NAN), 0);
        // The median's bins: the whole range 0 ..= 4095.
        for i in 0..=40950 {
            let y = i as f32 * 0.1;
            assert_eq!(round_small(y), y.round_ties_even() as u32, "{y}");
        }
    }

    #[test]
    fn empty_maps_are_empty_not_a_panic() {
        for (width, height) in [(0, 0), (0, 5), (7, 0)] {
            let img = FloatImage {
                width,
                height,
                data: Vec::new(),
            };
            assert_eq!(binomial_blur(&img), img);
            let s = frequency_tuned(&img);
            assert!(s.data.is_empty());
            assert_eq!((s.width, s.height), (width, height));
        }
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
