//! An edge location that blur and a sloping background do not bias (issue 14;
//! spec/detector.md, "Blurred edges on a sloping background").
//!
//! The grey level across the edge is modelled as the image of a step in reflectance under
//! an illumination that varies linearly along the normal, blurred by a Gaussian of standard
//! deviation `sigma`: with reflectance `a` inside and `a + c` outside and illumination
//! `alpha + beta x`, the blurred profile is exactly
//!
//! ```text
//! p(x) = P + Q x + R Phi(t) + S sigma psi(t),   t = (x - x0) / sigma,
//! psi(t) = t Phi(t) + phi(t)  (the integral of Phi),
//! ```
//!
//! with `P = a alpha`, `Q = a beta`, `R = c (alpha + beta x0)`, `S = c beta` (derivation in the
//! spec). Given `x0` and `sigma` the model is linear in `(P, Q, R, S)`, which least squares
//! gives; `x0` is the minimiser of the residual (golden-section search), `sigma` one value per
//! frame (a grid over a sample of normals). The half-level crossing of the same profile is
//! off by `sigma^2 beta / alpha` (the kink term), which this location does not have.
//!
//! The edge points are located by [`locate_curved`], whose model adds `T sigma^2 chi(t)`,
//! `chi(t) = ((t^2 + 1) Phi(t) + t phi(t)) / 2` (the integral of `psi`): a curvature of the
//! surface's reflectance beyond the edge (its texture's long waves). With it the profile can
//! reach past the blur on both sides (the pass takes `+-(4 sigma + 1.5)` px), where the
//! slopes are measured free of the step; the kink alone is hard to tell from a shift of the
//! edge on a short profile (noisy) and biased by the surface's curvature on a long one.

use super::ellipse::Ellipse;
use crate::image::GreyImage;
use crate::uncertainty::special::normal_cdf;
use nalgebra::{Matrix5, Vector5};

/// Sample step along a normal (px).
const STEP: f64 = 0.5;

/// `phi(t)`, the standard normal density.
fn phi(t: f64) -> f64 {
    (-0.5 * t * t).exp() * 0.398_942_280_401_432_7
}

/// The samples of one normal: offsets, values, weights (0 for saturated samples).
pub struct Profile {
    /// Offsets along the outward normal, px.
    pub x: Vec<f64>,
    /// Signed grey levels (rising from inside to outside).
    pub y: Vec<f64>,
    /// 1, or 0 for a sample at full scale (clipped: not a value of the model).
    pub w: Vec<f64>,
}

/// The weighted least-squares residual of the model at `(x0, sigma)` (with the kink term
/// when `kink`), and the step's height `R`.
pub fn residual(p: &Profile, x0: f64, sigma: f64, kink: bool) -> Option<(f64, f64)> {
    let k = if kink { 4 } else { 3 };
    let mut a = [[0.0f64; 4]; 4];
    let mut b = [0.0f64; 4];
    let mut n = 0.0;
    for ((&x, &y), &w) in p.x.iter().zip(&p.y).zip(&p.w) {
        if w == 0.0 {
            continue;
        }
        let t = (x - x0) / sigma;
        let cdf = normal_cdf(t);
        let f = [1.0, x - x0, cdf, sigma * (t * cdf + phi(t))];
        for i in 0..k {
            for j in 0..k {
                a[i][j] += w * f[i] * f[j];
            }
            b[i] += w * f[i] * y;
        }
        n += w;
    }
    if n < (k + 3) as f64 {
        return None;
    }
    let c = solve(&mut a, &mut b, k)?;
    let mut fit = 0.0;
    for ((&x, &y), &w) in p.x.iter().zip(&p.y).zip(&p.w) {
        if w == 0.0 {
            continue;
        }
        let t = (x - x0) / sigma;
        let cdf = normal_cdf(t);
        let f = [1.0, x - x0, cdf, sigma * (t * cdf + phi(t))];
        let m: f64 = (0..k).map(|i| c[i] * f[i]).sum();
        fit += w * (y - m) * (y - m);
    }
    Some((fit, c[2]))
}

/// Gaussian elimination with partial pivoting on the leading `k x k` block; the solution
/// overwrites nothing the caller keeps.
pub(crate) fn solve(a: &mut [[f64; 4]; 4], b: &mut [f64; 4], k: usize) -> Option<[f64; 4]> {
    for col in 0..k {
        let piv = (col..k).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot_row = a[col];
        for r in col + 1..k {
            let f = a[r][col] / pivot_row[col];
            for (x, &p) in a[r][col..k].iter_mut().zip(&pivot_row[col..k]) {
                *x -= f * p;
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..k).rev() {
        let s: f64 = (r + 1..k).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// The edge offset `x0` within `[lo, hi]` minimising the residual (golden section, to
/// 1e-4 px), with its residual; `None` when the step does not rise or the minimum is at an
/// end of the interval.
pub fn locate(p: &Profile, sigma: f64, lo: f64, hi: f64, kink: bool) -> Option<(f64, f64)> {
    let x0 = golden(
        |x| residual(p, x, sigma, kink).map_or(f64::INFINITY, |r| r.0),
        lo,
        hi,
    );
    let (res, height) = residual(p, x0, sigma, kink)?;
    let margin = 0.05 * (hi - lo);
    (height > 0.0 && x0 > lo + margin && x0 < hi - margin).then_some((x0, res))
}

/// The minimiser of `f` within `[lo, hi]` by golden section, to 1e-4 px.
fn golden(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    golden_to(f, lo, hi, 1e-4)
}

/// The minimiser of `f` within `[lo, hi]` by golden section, to `tol` (also the two-step
/// model's searches, `super::reflection`).
pub(crate) fn golden_to(f: impl Fn(f64) -> f64, lo: f64, hi: f64, tol: f64) -> f64 {
    let g = 0.618_033_988_749_894_9;
    let (mut a, mut b) = (lo, hi);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// `chi(t) = ((t^2 + 1) Phi(t) + t phi(t)) / 2`, the integral of `psi`: `sigma^2 chi(t)` is the
/// blurred image of `(x - x0)^2 / 2` beyond the edge (0 inside).
fn chi(t: f64) -> f64 {
    0.5 * ((t * t + 1.0) * normal_cdf(t) + t * phi(t))
}

/// The five terms of the model with a curved outside background at `x`.
fn curved_terms(x: f64, x0: f64, sigma: f64) -> Vector5<f64> {
    let t = (x - x0) / sigma;
    let cdf = normal_cdf(t);
    Vector5::new(
        1.0,
        x - x0,
        cdf,
        sigma * (t * cdf + phi(t)),
        sigma * sigma * chi(t),
    )
}

/// The weighted least-squares residual at `(x0, sigma)` of the model whose outside
/// background is quadratic: `P + Q (x - x0) + R Phi(t) + S sigma psi(t) + T sigma^2 chi(t)`
/// (a linear background inside, a change of slope and a curvature beyond the edge), and the
/// step's height `R`.
pub fn residual_curved(p: &Profile, x0: f64, sigma: f64) -> Option<(f64, f64)> {
    let mut a = Matrix5::<f64>::zeros();
    let mut b = Vector5::<f64>::zeros();
    let (mut n, mut yy) = (0.0, 0.0);
    for ((&x, &y), &w) in p.x.iter().zip(&p.y).zip(&p.w) {
        if w == 0.0 {
            continue;
        }
        let f = curved_terms(x, x0, sigma);
        a += w * f * f.transpose();
        b += w * y * f;
        n += w;
        yy += w * y * y;
    }
    if n < 8.0 {
        return None;
    }
    let c = a.lu().solve(&b)?;
    // At the least-squares solution the residual is sum w y^2 - c . b.
    Some(((yy - c.dot(&b)).max(0.0), c[2]))
}

/// [`locate`] with the curved outside background of [`residual_curved`].
pub fn locate_curved(p: &Profile, sigma: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let x0 = golden(
        |x| residual_curved(p, x, sigma).map_or(f64::INFINITY, |r| r.0),
        lo,
        hi,
    );
    let (res, height) = residual_curved(p, x0, sigma)?;
    let margin = 0.05 * (hi - lo);
    (height > 0.0 && x0 > lo + margin && x0 < hi - margin).then_some((x0, res))
}

/// Samples the signed profile of the normal at `pt` (outward unit normal `q`) over
/// `+-half` px; `None` when it leaves the image.
pub fn sample(img: &GreyImage, pt: [f64; 2], q: [f64; 2], half: f64, sign: f64) -> Option<Profile> {
    let m = (half / STEP).round() as isize;
    let full = f64::from(img.max_value());
    let (w, h) = (img.width(), img.height());
    let px = img.pixels();
    let mut out = Profile {
        x: Vec::with_capacity(2 * m as usize + 1),
        y: Vec::with_capacity(2 * m as usize + 1),
        w: Vec::with_capacity(2 * m as usize + 1),
    };
    for j in -m..=m {
        let s = j as f64 * STEP;
        let (u, v) = (pt[0] + s * q[0], pt[1] + s * q[1]);
        if !(u >= 0.0 && v >= 0.0 && u <= (w - 1) as f64 && v <= (h - 1) as f64) {
            return None;
        }
        let (u0, v0) = (u.floor() as usize, v.floor() as usize);
        let (u1, v1) = ((u0 + 1).min(w - 1), (v0 + 1).min(h - 1));
        let (fu, fv) = (u - u0 as f64, v - v0 as f64);
        let at = |x: usize, y: usize| f64::from(px[y * w + x]);
        let cells = [at(u0, v0), at(u1, v0), at(u0, v1), at(u1, v1)];
        let val = (1.0 - fv) * ((1.0 - fu) * cells[0] + fu * cells[1])
            + fv * ((1.0 - fu) * cells[2] + fu * cells[3]);
        out.x.push(s);
        out.y.push(sign * val);
        // A sample touching a clipped pixel is no value of the model.
        out.w.push(if cells.iter().any(|&c| c >= full) {
            0.0
        } else {
            1.0
        });
    }
    Some(out)
}

/// Points and outward normals of `n` normals of `e` at equal steps of eccentric anomaly.
pub fn normals(e: &Ellipse, n: usize) -> Vec<([f64; 2], [f64; 2])> {
    let (s, c) = e.angle.sin_cos();
    (0..n)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / n as f64;
            let (ct, st) = (t.cos(), t.sin());
            let (x, y) = (e.a * ct, e.b * st);
            let p = [e.cu + c * x - s * y, e.cv + s * x + c * y];
            let (nx, ny) = (ct / e.a, st / e.b);
            let r = 1.0 / (nx * nx + ny * ny).sqrt();
            let (nx, ny) = (nx * r, ny * r);
            (p, [c * nx - s * ny, s * nx + c * ny])
        })
        .collect()
}

/// The width of the edge: the median over `n` normals of the second moment about its
/// centroid of the positive derivative of the signed profile within +-`half` px (a step
/// under a Gaussian blur of `sigma` gives about `sigma` when `half` is well above it).
pub fn edge_width(img: &GreyImage, e: &Ellipse, n: usize, half: f64, sign: f64) -> Option<f64> {
    let mut widths: Vec<f64> = normals(e, n)
        .into_iter()
        .filter_map(|(p, q)| {
            let prof = sample(img, p, q, half, sign)?;
            let d: Vec<f64> = prof
                .y
                .windows(3)
                .map(|w| ((w[2] - w[0]) / (2.0 * STEP)).max(0.0))
                .collect();
            let s0: f64 = d.iter().sum();
            if !(s0 > 0.0) {
                return None;
            }
            let xs = &prof.x[1..prof.x.len() - 1];
            let m1: f64 = d.iter().zip(xs).map(|(d, x)| d * x).sum::<f64>() / s0;
            let m2: f64 = d
                .iter()
                .zip(xs)
                .map(|(d, x)| d * (x - m1).powi(2))
                .sum::<f64>()
                / s0;
            Some(m2.sqrt())
        })
        .collect();
    if widths.len() < n / 2 {
        return None;
    }
    widths.sort_by(f64::total_cmp);
    Some(widths[widths.len() / 2])
}

/// The blur of the frame: the `sigma` of the grid `0.6, 0.7, ..., 6` px whose summed
/// residual over the normals is least (each normal at its best `x0` within +-2 px).
pub fn estimate_sigma(profiles: &[Profile]) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=54 {
        let sigma = 0.6 + 0.1 * k as f64;
        let total: f64 = profiles
            .iter()
            .map(|p| locate(p, sigma, -2.0, 2.0, true).map_or(0.0, |r| r.1))
            .sum();
        if best.is_none_or(|(_, t)| total < t) {
            best = Some((sigma, total));
        }
    }
    best.map(|b| b.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The profile over +-`half` px (steps of `STEP`) of the scene `scene(y)` (illumination
    /// times reflectance along the normal) under a Gaussian blur of `sigma`, by numerical
    /// integration (independent of the model's closed form).
    fn blurred(scene: impl Fn(f64) -> f64, sigma: f64, half: f64) -> Profile {
        let m = (half / STEP).round() as i32;
        let x: Vec<f64> = (-m..=m).map(|j| j as f64 * STEP).collect();
        let y = x
            .iter()
            .map(|&xx| {
                let n = 4000;
                let (lo, hi) = (xx - 8.0 * sigma, xx + 8.0 * sigma);
                let h = (hi - lo) / n as f64;
                (0..n)
                    .map(|i| {
                        let yv = lo + (i as f64 + 0.5) * h;
                        let g = (-(xx - yv).powi(2) / (2.0 * sigma * sigma)).exp()
                            / (sigma * (2.0 * std::f64::consts::PI).sqrt());
                        scene(yv) * g * h
                    })
                    .sum()
            })
            .collect();
        let w = vec![1.0; x.len()];
        Profile { x, y, w }
    }

    /// A profile over +-12 px of the blurred product of a linear illumination
    /// `alpha + beta y` and a step in reflectance from `a` to `a + c` at `x0`.
    fn rendered(x0: f64, sigma: f64, a: f64, c: f64, alpha: f64, beta: f64) -> Profile {
        let step = move |y: f64| (alpha + beta * y) * if y > x0 { a + c } else { a };
        blurred(step, sigma, 12.0)
    }

    //= spec/detector.md#blurred-edges-on-a-sloping-background
    //= type=test
    //# When the median edge width over 16 normals exceeds 1.8 px and the two-step pass ("An edge
    //# beside a reflection") does not apply, the edge points MUST be located by the least-squares
    //# fit of the blurred-step model with a linear background, a change of slope and a curvature
    //# beyond the edge over `+-(4 sigma + 1.5 px)`, with one blur for the frame, and refitted by the
    //# robust fit.
    #[test]
    fn the_model_locates_a_blurred_step_on_a_slope_where_the_half_level_does_not() {
        for (x0, sigma, beta) in [(0.31, 1.0, 0.0), (0.31, 3.0, 0.004), (-0.42, 4.0, -0.004)] {
            let p = rendered(x0, sigma, 20.0, 180.0, 1.0, beta);
            let (x, _) = locate(&p, sigma, -2.0, 2.0, true).unwrap();
            assert!((x - x0).abs() < 2e-3, "{sigma} {beta}: {x} vs {x0}");
            // The blur is found from the profile.
            let s = estimate_sigma(&[p]).unwrap();
            assert!((s - sigma).abs() < 0.11, "{s} vs {sigma}");
        }
        // The half-level crossing (levels at +-12 px) on the sloping one is off by about
        // sigma^2 beta / alpha: 0.064 px here.
        let p = rendered(0.0, 4.0, 20.0, 180.0, 1.0, 0.004);
        let mid = 0.5 * (p.y[0] + p.y[p.y.len() - 1]);
        let k = p.y.iter().position(|&v| v > mid).unwrap();
        let xc = p.x[k - 1] + STEP * (mid - p.y[k - 1]) / (p.y[k] - p.y[k - 1]);
        assert!(xc.abs() > 0.03, "{xc}");
    }

    /// A surface whose reflectance beyond the edge slopes and curves (the milling texture's
    /// long waves, the weave) under a sloping light: the model with the curvature term,
    /// over +-(4 sigma + 1.5 px), finds the step; the model without it does not.
    //= spec/detector.md#blurred-edges-on-a-sloping-background
    //= type=test
    //# When the median edge width over 16 normals exceeds 1.8 px and the two-step pass ("An edge
    //# beside a reflection") does not apply, the edge points MUST be located by the least-squares
    //# fit of the blurred-step model with a linear background, a change of slope and a curvature
    //# beyond the edge over `+-(4 sigma + 1.5 px)`, with one blur for the frame, and refitted by the
    //# robust fit.
    #[test]
    fn a_curving_surface_beyond_the_edge_is_modelled() {
        for (x0, sigma, m, q) in [(0.23, 2.5, 0.004, 3e-4), (-0.37, 4.0, -0.003, -2e-4)] {
            let scene = move |y: f64| {
                let u = y - x0;
                let refl = if u > 0.0 {
                    200.0 * (1.0 + m * u + q * u * u)
                } else {
                    20.0
                };
                (1.0 + 6e-4 * y) * refl
            };
            let p = blurred(scene, sigma, 4.0 * sigma + 1.5);
            let (x, _) = locate_curved(&p, sigma, -2.0, 2.0).unwrap();
            let (xk, _) = locate(&p, sigma, -2.0, 2.0, true).unwrap();
            let near = blurred(scene, sigma, 2.0 * sigma + 1.5);
            let (xn, _) = locate(&near, sigma, -2.0, 2.0, true).unwrap();
            assert!((x - x0).abs() < 2e-3, "{sigma}: {x} vs {x0}");
            assert!(
                (xn - x0).abs() > 0.01,
                "{sigma}: short profile {xn} vs {x0}"
            );
            assert!((xk - x0).abs() > 0.03, "{sigma}: long profile {xk} vs {x0}");
        }
    }
}
