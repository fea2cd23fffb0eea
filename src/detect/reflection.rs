//! The bore's edge beside a second step: the ring light's reflection or an edge break just
//! outside the rim (issue 14; spec/detector.md, "An edge beside a reflection").
//!
//! Under a coaxial ring light the machined surface next to the bore often shows the light's
//! reflection as a bright annulus, partly saturated, that starts at the rim or a few pixels
//! outside it. Along a normal the grey level then rises twice: from the bore to the surface
//! (or straight to the reflection) at `x1`, and from the surface to the reflection at `x2`. A
//! mid-level crossing between levels taken a few pixels from the edge mixes the two and moves
//! with the reflection's brightness, which varies around the hole, and so moves the centre.
//!
//! The profile is modelled as the sum of two steps under the frame's Gaussian blur `sigma`,
//!
//! ```text
//! p(x) = P + R1 Phi((x - x1) / sigma) + R2 Phi((x - x2) / sigma),   x2 >= x1 + sigma / 2,
//! ```
//!
//! censored at full scale: a clipped sample only says that the value is at least full scale,
//! so it enters the fit, at full scale, where the model would fall below it. For given `x1`,
//! `x2` the model is linear in `(P, R1, R2)`; the two offsets are found by a grid and
//! golden-section refinement. The one-step model (`R2 = 0`)
//! is kept unless the second step lowers the residual significantly (an F test at
//! [`F_SECOND_STEP`]), so an edge with a flat surface beside it is located as a single
//! blurred step. The bore's edge is `x1`.

use super::edge_model::{golden_to, normals, sample, solve, Profile};
use super::ellipse::Ellipse;
use crate::image::GreyImage;
use crate::uncertainty::special::normal_cdf;

/// The F statistic above which the second step is kept (two extra parameters).
pub const F_SECOND_STEP: f64 = 12.0;

/// Grid steps of the search for the bore's edge and the second step (px); each best node is
/// refined by golden section over one step either side.
const H1: f64 = 0.5;
const H2: f64 = 1.0;

/// Most rounds of golden sections alternating between `x1` and `x2` after the grid (they
/// stop when neither moves by 1e-3 px).
const ALTERNATIONS: usize = 8;

/// The least-squares fit of a one- or two-step model at given offsets.
#[derive(Copy, Clone, Debug)]
struct Fit {
    residual: f64,
    /// The coefficients `(P, R1, R2)`; `R1` is the height of the bore's step (positive:
    /// rising outwards).
    c: [f64; 4],
    /// Samples used.
    n: f64,
}

/// The residual of the model with steps at `x1` and (when given) `x2`, censored: a clipped
/// sample (weight 0) says only that the value is at least full scale, so it enters the fit,
/// at full scale, only where the model falls below it (an active set, revised at most
/// [`CENSORED_ROUNDS`] times).
//= spec/detector.md#an-edge-beside-a-reflection
//# A clipped sample MUST enter a normal's fit, at full scale, only where the fitted model falls
//# below full scale, and a normal's second step MUST be kept only when its F statistic exceeds
//# 12.
/// `rounds` is the most revisions of the active set (0: clipped samples ignored).
fn fit_censored(p: &Profile, sigma: f64, x1: f64, x2: Option<f64>, rounds: usize) -> Option<Fit> {
    let k = if x2.is_some() { 3 } else { 2 };
    let basis = |x: f64| {
        [
            1.0,
            cdf((x - x1) / sigma),
            x2.map_or(0.0, |x2| cdf((x - x2) / sigma)),
            0.0,
        ]
    };
    let f: Vec<[f64; 4]> = p.x.iter().map(|&x| basis(x)).collect();
    let mut active: Vec<bool> = p.w.iter().map(|&w| w != 0.0).collect();
    let observed = active.iter().filter(|&&a| a).count() as f64;
    if observed < (k + 3) as f64 {
        return None;
    }
    let mut out = None;
    for _ in 0..=rounds {
        let mut a = [[0.0f64; 4]; 4];
        let mut b = [0.0f64; 4];
        let mut syy = 0.0;
        for ((fi, &y), _) in f.iter().zip(&p.y).zip(&active).filter(|(_, &on)| on) {
            for i in 0..k {
                for j in 0..k {
                    a[i][j] += fi[i] * fi[j];
                }
                b[i] += fi[i] * y;
            }
            syy += y * y;
        }
        let rhs = b;
        let c = solve(&mut a, &mut b, k)?;
        // Residual = y'y - c'X'y for the least-squares solution.
        let explained: f64 = (0..k).map(|i| c[i] * rhs[i]).sum();
        out = Some(Fit {
            residual: (syy - explained).max(0.0),
            c,
            n: observed,
        });
        // A clipped sample is in the fit exactly when the model is below full scale there
        // (in the signed profile: on the observed side of it).
        let mut changed = false;
        for (((fi, &y), on), &w) in f.iter().zip(&p.y).zip(active.iter_mut()).zip(&p.w) {
            if w != 0.0 {
                continue;
            }
            let model: f64 = (0..k).map(|i| c[i] * fi[i]).sum();
            let below = (y - model) * y.signum() > 0.0;
            if below != *on {
                *on = below;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    out
}

/// `Phi(t)` from a table at 1/256 steps over `[-8, 8]` with linear interpolation (error below
/// 5e-7, against the 1.2e-7 of [`normal_cdf`] itself; 0 or 1 beyond): the fits evaluate it
/// some 10^7 times per frame.
fn cdf(t: f64) -> f64 {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..=CDF_STEPS)
            .map(|i| normal_cdf(-CDF_RANGE + i as f64 / CDF_PER_UNIT))
            .collect()
    });
    let u = (t + CDF_RANGE) * CDF_PER_UNIT;
    if !(u > 0.0) {
        return 0.0;
    }
    let i = u as usize;
    if i >= CDF_STEPS {
        return 1.0;
    }
    let f = u - i as f64;
    table[i] + f * (table[i + 1] - table[i])
}

/// Half-range, resolution and size of [`cdf`]'s table.
const CDF_RANGE: f64 = 8.0;
const CDF_PER_UNIT: f64 = 256.0;
const CDF_STEPS: usize = (2.0 * CDF_RANGE * CDF_PER_UNIT) as usize;

/// How many times the censored fit may revise its set of clipped samples.
const CENSORED_ROUNDS: usize = 4;

/// Golden-section minimum of `f` over `[lo, hi]` to 1e-3 px.
fn golden(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    golden_to(f, lo, hi, 1e-3)
}

/// The located bore edge of one normal.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Located {
    /// Offset of the bore's edge along the normal (px).
    pub x1: f64,
    /// Offset of the second step, when the model keeps one (px).
    pub x2: Option<f64>,
    /// Residual of the kept model.
    pub residual: f64,
}

/// The bore's edge within `[lo, hi]` of a profile, beside a possible second step between
/// `x1 + sigma / 2` and the profile's end less `sigma`; `None` when the bore's step does not
/// rise or its best offset is at an end of the interval.
pub fn locate(p: &Profile, sigma: f64, lo: f64, hi: f64) -> Option<Located> {
    let (chosen, r1) = best_fit(p, sigma, lo, hi, 0.5, CENSORED_ROUNDS)?;
    let margin = 0.05 * (hi - lo);
    (r1 > 0.0 && chosen.x1 > lo + margin && chosen.x1 < hi - margin).then_some(chosen)
}

/// The kept model's offsets and residual, and the bore step's height, with no check of
/// either.
fn best_fit(
    p: &Profile,
    sigma: f64,
    lo: f64,
    hi: f64,
    min_gap_sigmas: f64,
    rounds: usize,
) -> Option<(Located, f64)> {
    let fit = |x1: f64, x2: Option<f64>| fit_censored(p, sigma, x1, x2, rounds);
    let res1 = |x1: f64| fit(x1, None).map_or(f64::INFINITY, |f| f.residual);
    let res2 = |x1: f64, x2: f64| fit(x1, Some(x2)).map_or(f64::INFINITY, |f| f.residual);
    let x_end = *p.x.last()? - sigma;
    let gap = min_gap_sigmas * sigma;
    // One step: grid at 0.25 px, then golden section around the best node.
    let grid = |lo: f64, hi: f64, h: f64| {
        let n = ((hi - lo) / h).floor() as usize;
        (0..=n).map(move |i| lo + i as f64 * h)
    };
    let best1 = grid(lo, hi, H1).min_by(|&a, &b| res1(a).total_cmp(&res1(b)))?;
    let x1_single = golden((best1 - H1).max(lo), (best1 + H1).min(hi), res1);
    let single = fit(x1_single, None)?;
    // Two steps: grid over (x1, x2), then alternating golden sections.
    let mut best2: Option<(f64, f64, f64)> = None;
    for x1 in grid(lo, hi, H1) {
        for x2 in grid(x1 + gap, x_end, H2) {
            let r = res2(x1, x2);
            if best2.is_none_or(|b| r < b.2) {
                best2 = Some((x1, x2, r));
            }
        }
    }
    let mut chosen = Located {
        x1: x1_single,
        x2: None,
        residual: single.residual,
    };
    let mut r1 = single.c[1];
    if let Some((mut x1, mut x2, _)) = best2 {
        // Golden sections along one offset at a time, from the grid's node. (When the steps
        // are nearer than the blur the residual's minimum is a narrow, noise-driven valley; a
        // full minimisation over both offsets follows it further and is worse there.)
        for _ in 0..ALTERNATIONS {
            let (x1_was, x2_was) = (x1, x2);
            x1 = golden((x1 - H1).max(lo), (x1 + H1).min(hi).min(x2 - gap), |t| {
                res2(t, x2)
            });
            x2 = golden((x2 - H2).max(x1 + gap), (x2 + H2).min(x_end), |t| {
                res2(x1, t)
            });
            if (x1 - x1_was).abs() < 1e-3 && (x2 - x2_was).abs() < 1e-3 {
                break;
            }
        }
        if let Some(two) = fit(x1, Some(x2)) {
            let dof = two.n - 5.0;
            let f = if two.residual > 0.0 {
                (single.residual - two.residual) / 2.0 / (two.residual / dof)
            } else {
                f64::INFINITY
            };
            if f > F_SECOND_STEP {
                chosen = Located {
                    x1,
                    x2: Some(x2),
                    residual: two.residual,
                };
                r1 = two.c[1];
            }
        }
    }
    Some((chosen, r1))
}

/// The frame's blur for the two-step model: the median over the profiles of the `sigma` in
/// `[0.5, 4]` px whose residual is least (a grid of 0.25 px, then golden section to 0.01 px
/// around the best node), each profile at its best offsets within +-2 px and with its second
/// step at least `2 sigma` from the first (closer, two steps would pass for a wider blur).
pub fn estimate_sigma(profiles: &[Profile]) -> Option<f64> {
    let mut best: Vec<f64> = profiles
        .iter()
        .filter_map(|p| {
            let res = |s: f64| {
                best_fit(p, s, -2.0, 2.0, 2.0, CENSORED_ROUNDS)
                    .map_or(f64::INFINITY, |l| l.0.residual)
            };
            let node = (0..=14)
                .map(|k| 0.5 + 0.25 * k as f64)
                .min_by(|&a, &b| res(a).total_cmp(&res(b)))?;
            let s = golden_to(res, (node - 0.25).max(0.5), (node + 0.25).min(4.0), 0.01);
            res(s).is_finite().then_some(s)
        })
        .collect();
    if best.is_empty() || best.len() * 2 < profiles.len() {
        return None;
    }
    let mid = best.len() / 2;
    let (_, m, _) = best.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Normals sampled by [`beside_the_edge`].
const TEST_NORMALS: usize = 32;

/// Whether the edge of `e` needs the two-step model: on at least 6 of 32 normals the level
/// 5-8 px outside differs from the level 2-4 px outside by more than 15 % of the edge's
/// step (a second step beside the edge), or between 4 and 28 of them hold a clipped sample
/// outside the edge (saturation that varies around the rim, and so would move the centre;
/// clipping all around biases only the radius), or, when `ring` (a concentric edge was found
/// outside the bore: a chamfer), at least 4 do (its saturated band then biases the bore's
/// reported semi-axes). `sign` is the profiles' polarity.
pub fn beside_the_edge(img: &GreyImage, e: &Ellipse, sign: f64, ring: bool) -> bool {
    let (mut second, mut clipped) = (0, 0);
    for (p, q) in normals(e, TEST_NORMALS) {
        let Some(pr) = sample(img, p, q, 8.0, sign) else {
            continue;
        };
        let mean = |a: f64, b: f64| {
            let (s, n) =
                pr.x.iter()
                    .zip(&pr.y)
                    .filter(|(x, _)| (a..=b).contains(*x))
                    .fold((0.0, 0.0), |(s, n), (_, y)| (s + y, n + 1.0));
            s / n
        };
        let (inner, near, far) = (mean(-8.0, -4.0), mean(2.0, 4.0), mean(5.0, 8.0));
        if (far - near).abs() > 0.15 * (near - inner).abs() {
            second += 1;
        }
        if pr.x.iter().zip(&pr.w).any(|(&x, &w)| x >= 0.0 && w == 0.0) {
            clipped += 1;
        }
    }
    second >= 6 || (4..=28).contains(&clipped) || (ring && clipped >= 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sample step of the profiles (px), as `edge_model::sample`.
    const STEP: f64 = 0.5;

    /// A profile over +-8 px of a bore (level `bore`) with a surface (`surface`) from `x1`
    /// and a reflection (`ring`) from `x2`, blurred by a Gaussian of `sigma` by numerical
    /// integration (independent of the model's closed form) and clipped at `full`.
    fn rendered(x1: f64, x2: f64, sigma: f64, levels: [f64; 3], full: f64) -> Profile {
        let [bore, surface, ring] = levels;
        let x: Vec<f64> = (-16..=16).map(|j| j as f64 * STEP).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&xx| {
                // The blur's integral over each piece of constant reflectance, by the midpoint
                // rule (split at the steps, so that no step falls inside an interval).
                let (lo, hi) = (xx - 8.0 * sigma, xx + 8.0 * sigma);
                let pieces = [
                    (lo, x1.clamp(lo, hi), bore),
                    (x1.clamp(lo, hi), x2.max(x1).clamp(lo, hi), surface),
                    (x2.max(x1).clamp(lo, hi), hi, ring),
                ];
                let v: f64 = pieces
                    .iter()
                    .map(|&(a, b, refl)| {
                        let n = 2000;
                        let h = (b - a) / n as f64;
                        (0..n)
                            .map(|i| {
                                let yv = a + (i as f64 + 0.5) * h;
                                let g = (-(xx - yv).powi(2) / (2.0 * sigma * sigma)).exp()
                                    / (sigma * (2.0 * std::f64::consts::PI).sqrt());
                                refl * g * h
                            })
                            .sum::<f64>()
                    })
                    .sum();
                v.min(full)
            })
            .collect();
        let w = y
            .iter()
            .map(|&v| if v >= full { 0.0 } else { 1.0 })
            .collect();
        Profile { x, y, w }
    }

    /// The half-level crossing between the means over 2.5-4.5 px on either side (as the
    /// sub-pixel stage takes its levels).
    fn half_level(p: &Profile) -> f64 {
        let mean = |a: f64, b: f64| {
            let v: Vec<f64> = (p.x.iter().zip(&p.y))
                .filter(|(x, _)| (a..=b).contains(*x))
                .map(|(_, y)| *y)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let mid = 0.5 * (mean(-4.5, -2.5) + mean(2.5, 4.5));
        let k = p.y.iter().position(|&v| v > mid).unwrap();
        p.x[k - 1] + STEP * (mid - p.y[k - 1]) / (p.y[k] - p.y[k - 1])
    }

    //= spec/detector.md#an-edge-beside-a-reflection
    //= type=test
    //# When, on at least 6 of 32 normals, the level 5-8 px outside the edge differs from the level
    //# 2-4 px outside by more than 15 % of the edge's step, or between 4 and 28 of the 32 normals
    //# hold a clipped sample outside the edge (at least 4 when a concentric edge was found outside
    //# the bore), and the blur of the two-step model estimated over 24 normals is at most 1.8 px,
    //# the edge points MUST be located by the censored least-squares fit of two blurred steps, with
    //# one blur for the frame, the bore's edge being the inner step, and refitted by the robust
    //# fit, in two passes: on every second normal, then on every normal of the first pass's fit.
    #[test]
    fn the_bore_edge_is_found_beside_a_reflection_where_the_half_level_is_moved() {
        // Reflections 2.5-6 px outside the rim, bright and clipped or not, at 1 and 1.3 px of
        // blur: the two-step fit finds the bore's edge within 0.02 px; the half-level crossing
        // is off by more than 0.1 px on each.
        for (x1, x2, sigma, ring) in [
            (0.2, 2.7, 1.0, 320.0),
            (-0.3, 3.5, 1.1, 240.0),
            (0.1, 4.6, 1.3, 400.0),
            (0.4, 6.4, 1.1, 300.0),
        ] {
            let p = rendered(x1, x2, sigma, [20.0, 140.0, ring], 255.0);
            let l = locate(&p, sigma, -2.5, 2.5).unwrap();
            assert!((l.x1 - x1).abs() < 0.02, "{x1} {x2}: {l:?}");
            assert!(
                (l.x2.unwrap() - x2).abs() < 0.1,
                "{x1} {x2}: second step {l:?}"
            );
            if x2 - x1 < 5.0 {
                assert!((half_level(&p) - x1).abs() > 0.1, "{x1} {x2}");
            }
        }
        // The frame's blur from such profiles, to 0.05 px.
        for sigma in [1.0, 1.6, 2.6] {
            let profiles: Vec<Profile> = [(0.0, 3.0), (0.3, 4.0), (-0.2, 5.5)]
                .iter()
                .map(|&(x1, x2)| rendered(x1, x2, sigma, [20.0, 140.0, 300.0], 255.0))
                .collect();
            let s = estimate_sigma(&profiles).unwrap();
            assert!((s - sigma).abs() < 0.05, "{s} vs {sigma}");
        }
    }

    //= spec/detector.md#an-edge-beside-a-reflection
    //= type=test
    //# A clipped sample MUST enter a normal's fit, at full scale, only where the fitted model falls
    //# below full scale, and a normal's second step MUST be kept only when its F statistic exceeds
    //# 12.
    #[test]
    fn clipped_samples_bound_the_fit_and_a_flat_surface_keeps_one_step() {
        let sigma = 1.1;
        // A step straight to a level well above full scale: the one-step model is above full
        // scale at every clipped sample, so none enters and the fit is the fit of the
        // unclipped samples alone.
        let p = rendered(0.1, 0.1, sigma, [20.0, 20.0, 600.0], 255.0);
        assert!(p.w.iter().filter(|&&w| w == 0.0).count() > 15);
        let censored = fit_censored(&p, sigma, 0.1, None, CENSORED_ROUNDS).unwrap();
        let ignored = fit_censored(&p, sigma, 0.1, None, 0).unwrap();
        assert_eq!(censored.residual, ignored.residual);
        assert!(censored.residual < 1.0, "{}", censored.residual);
        // A reflection clipped from 3 px on, fitted with one step: from the unclipped samples
        // alone the model stays near the surface's 140 where the profile is clipped; the
        // clipped samples below the model join the fit at full scale and pull it up.
        let p = rendered(0.0, 3.0, sigma, [20.0, 140.0, 400.0], 255.0);
        let clipped: Vec<f64> = (p.x.iter().zip(&p.w))
            .filter(|(_, &w)| w == 0.0)
            .map(|(&x, _)| x)
            .collect();
        assert!(clipped.len() > 8);
        let shortfall = |rounds: usize| {
            let f = fit_censored(&p, sigma, 0.0, None, rounds).unwrap();
            let model = |x: f64| f.c[0] + f.c[1] * cdf(x / sigma);
            (
                f,
                clipped
                    .iter()
                    .map(|&x| 255.0 - model(x))
                    .fold(0.0, f64::max),
            )
        };
        let (ignored, short_ignored) = shortfall(0);
        let (censored, short_censored) = shortfall(CENSORED_ROUNDS);
        assert!(short_ignored > 50.0, "{short_ignored}");
        assert!(short_censored < 0.5 * short_ignored, "{short_censored}");
        assert!(
            censored.c[1] > ignored.c[1] + 30.0,
            "{} {}",
            censored.c[1],
            ignored.c[1]
        );
        // A flat surface beside the edge (with noise of 1 grey level): one step.
        let mut state = 12345u64;
        let mut p = rendered(0.25, 100.0, sigma, [20.0, 200.0, 200.0], 255.0);
        for y in &mut p.y {
            *y += noise(&mut state);
        }
        let l = locate(&p, sigma, -2.5, 2.5).unwrap();
        assert_eq!(l.x2, None, "{l:?}");
        assert!((l.x1 - 0.25).abs() < 0.05, "{l:?}");
        // A second step of a tenth of the first at 4 px is kept.
        let p = rendered(0.25, 4.25, sigma, [20.0, 200.0, 218.0], 255.0);
        assert!(locate(&p, sigma, -2.5, 2.5).unwrap().x2.is_some());
    }

    /// Uniform noise of standard deviation 1 (a linear congruential generator).
    fn noise(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
    }

    /// A grey bore (level 100, radius 60 px) on a surface of 200, with a ring from radius
    /// `from` to 80 px `ring_step` brighter (at most full scale), drawn by area; with
    /// `clip_quarter`, the ring at full scale over a quarter of the rim.
    fn ringed_disc(from: f64, ring_step: f64, clip_quarter: bool) -> (GreyImage, Ellipse) {
        let (w, h) = (200usize, 200usize);
        let e = Ellipse {
            cu: 100.3,
            cv: 99.6,
            a: 60.0,
            b: 60.0,
            angle: 0.0,
        };
        let mut data = vec![0u16; w * h];
        for v in 0..h {
            for u in 0..w {
                let mut acc = 0.0;
                for sv in 0..4 {
                    for su in 0..4 {
                        let x = u as f64 - 0.375 + su as f64 * 0.25 - e.cu;
                        let y = v as f64 - 0.375 + sv as f64 * 0.25 - e.cv;
                        let r = x.hypot(y);
                        acc += if r < 60.0 {
                            100.0
                        } else if !(from..=80.0).contains(&r) {
                            200.0
                        } else {
                            (200.0 + ring_step).min(255.0)
                        };
                    }
                }
                let (x, y) = (u as f64 - e.cu, v as f64 - e.cv);
                let r = x.hypot(y);
                let clipped = clip_quarter && (61.0..80.0).contains(&r) && x > 0.0 && y.abs() < x;
                data[v * w + u] = if clipped {
                    255
                } else {
                    (acc / 16.0).round() as u16
                };
            }
        }
        let img = GreyImage::new(w, h, crate::image::BitDepth::Eight, data).unwrap();
        (img, e)
    }

    //= spec/detector.md#an-edge-beside-a-reflection
    //= type=test
    //# When, on at least 6 of 32 normals, the level 5-8 px outside the edge differs from the level
    //# 2-4 px outside by more than 15 % of the edge's step, or between 4 and 28 of the 32 normals
    //# hold a clipped sample outside the edge (at least 4 when a concentric edge was found outside
    //# the bore), and the blur of the two-step model estimated over 24 normals is at most 1.8 px,
    //# the edge points MUST be located by the censored least-squares fit of two blurred steps, with
    //# one blur for the frame, the bore's edge being the inner step, and refitted by the robust
    //# fit, in two passes: on every second normal, then on every normal of the first pass's fit.
    #[test]
    fn the_test_fires_on_a_second_step_of_a_quarter_of_the_edge_and_not_of_a_tenth() {
        // A second step of a quarter of the edge's fires, of a tenth does not.
        let (img, e) = ringed_disc(64.0, 25.0, false);
        assert!(beside_the_edge(&img, &e, 1.0, false));
        let (img, e) = ringed_disc(64.0, 10.0, false);
        assert!(!beside_the_edge(&img, &e, 1.0, false));
        // The ring at full scale over a quarter of the rim (partial clipping) fires.
        let (img, e) = ringed_disc(64.0, 10.0, true);
        assert!(beside_the_edge(&img, &e, 1.0, false));
        // A band at full scale all around from the rim (a saturated chamfer, flat: no second
        // step within 8 px) fires only beside a concentric edge found outside the bore.
        let (img, e) = ringed_disc(60.0, 100.0, false);
        assert!(!beside_the_edge(&img, &e, 1.0, false));
        assert!(beside_the_edge(&img, &e, 1.0, true));
    }

    #[test]
    fn no_profile_gives_no_blur() {
        assert_eq!(estimate_sigma(&[]), None);
        // A profile of a flat surface has no edge to locate.
        let flat = Profile {
            x: (-16..=16).map(|j| j as f64 * STEP).collect(),
            y: vec![100.0; 33],
            w: vec![1.0; 33],
        };
        assert_eq!(locate(&flat, 1.0, -2.5, 2.5), None);
    }

    #[test]
    fn the_cdf_table_agrees_with_the_normal_cdf() {
        for i in -2000..=2000 {
            let t = i as f64 * 0.004_321;
            assert!((cdf(t) - normal_cdf(t)).abs() < 5e-7, "{t}");
        }
        assert_eq!(cdf(-9.0), 0.0);
        assert_eq!(cdf(9.0), 1.0);
        assert_eq!(cdf(f64::NAN), 0.0);
    }
}
