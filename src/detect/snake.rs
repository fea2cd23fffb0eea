//! Stage 3 of the saliency-snake method: the greedy active contour of Williams & Shah
//! (1992), "A fast algorithm for active contours and curvature estimation", CVGIP: Image
//! Understanding 55(1):14-26.
//!
//! The snake is the voted ellipse discretised on the full-resolution image (points at equal
//! steps of eccentric anomaly, about `spacing` px apart, rounded to pixel centres). Each
//! iteration visits the points in order and moves each one to the position in its
//! `(2r+1) x (2r+1)` neighbourhood minimising
//! `alpha E_cont + beta E_curv + gamma E_image`, where
//! - `E_cont = | d_mean - |v_i - v_{i-1}| |` (even spacing; `d_mean` is the mean spacing at
//!   the start of the iteration),
//! - `E_curv = |v_{i-1} - 2 v_i + v_{i+1}|^2`,
//! - `E_image = -|grad I|` (box-difference gradient magnitude of half-width
//!   [`GRADIENT_HALF_WIDTH`], see `BoxGradient`),
//!
//! each term normalised over the neighbourhood as Williams & Shah prescribe (continuity and
//! curvature divided by their largest value; image energy mapped to `(min - mag) /
//! (max - min)` with `max - min` floored at 5 % of full scale so that flat areas do not
//! amplify noise). The corner rule of Williams & Shah (`beta_i = 0` at curvature maxima) is
//! not used: a hole contour has no corners. Iteration stops when fewer than `eps_n` points
//! moved (the paper's termination criterion) or after `max_iterations`.

use super::ellipse::Ellipse;
use crate::image::GreyImage;

/// Snake parameters (see [`super::DetectorConfig`] for the defaults and their reasons).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SnakeParams {
    /// Target spacing of the snake points along the contour (px).
    pub spacing_px: f64,
    /// Weight of the continuity energy.
    pub alpha: f64,
    /// Weight of the curvature energy.
    pub beta: f64,
    /// Weight of the image energy.
    pub gamma: f64,
    /// Neighbourhood radius r (px): candidates are the (2r+1)^2 pixels around a point.
    pub radius: usize,
    /// Stop when fewer than this many points moved in one iteration.
    pub eps_n: usize,
    /// Iteration cap.
    pub max_iterations: usize,
}

/// The final snake.
#[derive(Clone, Debug, PartialEq)]
pub struct Snake {
    /// Snake points `[u, v]` (full-resolution pixel centres).
    pub points: Vec<[f64; 2]>,
    /// Iterations run.
    pub iterations: usize,
    /// True when the `eps_n` criterion stopped the snake (false: iteration cap).
    pub converged: bool,
}

/// Half-width `k` (px) of the box-difference gradient of the image energy.
pub const GRADIENT_HALF_WIDTH: i64 = 3;

/// Gradient magnitude from box differences over a summed-area table of a rectangle of the
/// image: `g_u(u, v)` is the mean of the `k x (2k+1)` block right of the pixel minus that
/// of the block left of it, `g_v` likewise below minus above. Unlike the 3x3 Sobel operator
/// it is non-zero up to `k` px from an edge, which gives the snake a capture range of `k`
/// px beyond its neighbourhood and averages the noise over `k (2k + 1)` pixels.
struct BoxGradient {
    u0: i64,
    v0: i64,
    w: i64,
    h: i64,
    /// Integer sums (exact for any bit depth; an integer add chain is also faster to
    /// build than a floating-point one).
    sat: Vec<i64>,
    k: i64,
    /// Magnitudes computed so far (negative: not yet), row-major over the rectangle: the
    /// snake visits the same pixels in every iteration.
    cache: Vec<f32>,
}

impl BoxGradient {
    fn new(img: &GreyImage, u0: i64, v0: i64, u1: i64, v1: i64, k: i64) -> Self {
        let (iw, ih) = (img.width() as i64, img.height() as i64);
        let (u0, v0) = (u0.max(0), v0.max(0));
        let (u1, v1) = (u1.min(iw - 1), v1.min(ih - 1));
        let (w, h) = ((u1 - u0 + 1).max(0), (v1 - v0 + 1).max(0));
        let w1 = (w + 1) as usize;
        let mut sat = vec![0i64; w1 * (h + 1) as usize];
        for y in 0..h as usize {
            let row = &img.row(v0 as usize + y)[u0 as usize..(u0 + w) as usize];
            let (above, below) = sat.split_at_mut((y + 1) * w1);
            let above = &above[y * w1 + 1..];
            let out = &mut below[1..w1];
            let mut acc = 0i64;
            for ((o, &a), &x) in out.iter_mut().zip(above).zip(row) {
                acc += i64::from(x);
                *o = a + acc;
            }
        }
        Self {
            u0,
            v0,
            w,
            h,
            sat,
            k,
            cache: vec![-1.0; (w * h) as usize],
        }
    }

    /// Sum over columns `x0..=x1`, rows `y0..=y1` (rectangle coordinates, inside).
    #[inline]
    fn sum(&self, x0: i64, y0: i64, x1: i64, y1: i64) -> i64 {
        let w1 = self.w + 1;
        let at = |x: i64, y: i64| self.sat[(y * w1 + x) as usize];
        at(x1 + 1, y1 + 1) - at(x0, y1 + 1) - at(x1 + 1, y0) + at(x0, y0)
    }

    /// Gradient magnitude (grey levels) at a pixel; 0 where the boxes leave the rectangle.
    fn get(&mut self, u: i64, v: i64) -> f32 {
        let (x, y, k) = (u - self.u0, v - self.v0, self.k);
        if x - k < 0 || y - k < 0 || x + k >= self.w || y + k >= self.h {
            return 0.0;
        }
        let i = (y * self.w + x) as usize;
        if self.cache[i] >= 0.0 {
            return self.cache[i];
        }
        let n = (k * (2 * k + 1)) as f64;
        let gu =
            (self.sum(x + 1, y - k, x + k, y + k) - self.sum(x - k, y - k, x - 1, y + k)) as f64;
        let gv =
            (self.sum(x - k, y + 1, x + k, y + k) - self.sum(x - k, y - k, x + k, y - 1)) as f64;
        let g = ((gu * gu + gv * gv).sqrt() / n) as f32;
        self.cache[i] = g;
        g
    }
}

/// The length of an integer vector (exact inputs; no overflow for pixel offsets, so the
/// slower `hypot` is not needed).
#[inline]
fn int_distance(du: i64, dv: i64) -> f64 {
    ((du * du + dv * dv) as f64).sqrt()
}

/// Evolves the greedy snake from the ellipse on the image.
pub fn evolve(img: &GreyImage, init: &Ellipse, p: &SnakeParams) -> Snake {
    let n = ((init.perimeter() / p.spacing_px).round() as usize).max(16);
    let mut pts: Vec<[i64; 2]> = (0..n)
        .map(|k| {
            let q = init.point_at(k as f64 * std::f64::consts::TAU / n as f64);
            [q[0].round() as i64, q[1].round() as i64]
        })
        .collect();
    let [hu, hv] = init.half_extent();
    let margin = 12 + GRADIENT_HALF_WIDTH + 2 * p.radius as i64;
    let mut grad = BoxGradient::new(
        img,
        (init.cu - hu).floor() as i64 - margin,
        (init.cv - hv).floor() as i64 - margin,
        (init.cu + hu).ceil() as i64 + margin,
        (init.cv + hv).ceil() as i64 + margin,
        GRADIENT_HALF_WIDTH,
    );
    let floor = 0.05 * f32::from(img.max_value());
    let r = p.radius as i64;
    let side = (2 * r + 1) as usize;
    let mut e_cont = vec![0f64; side * side];
    let mut e_curv = vec![0f64; side * side];
    let mut e_img = vec![0f32; side * side];
    let mut iterations = 0;
    let mut converged = false;
    while iterations < p.max_iterations {
        iterations += 1;
        let d_mean = (0..n)
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + n - 1) % n]);
                int_distance(a[0] - b[0], a[1] - b[1])
            })
            .sum::<f64>()
            / n as f64;
        let mut moved = 0;
        for i in 0..n {
            let prev = pts[(i + n - 1) % n];
            let next = pts[(i + 1) % n];
            let cur = pts[i];
            let mut k = 0;
            for dv in -r..=r {
                for du in -r..=r {
                    let c = [cur[0] + du, cur[1] + dv];
                    let d = int_distance(c[0] - prev[0], c[1] - prev[1]);
                    e_cont[k] = (d_mean - d).abs();
                    let cx = (prev[0] - 2 * c[0] + next[0]) as f64;
                    let cy = (prev[1] - 2 * c[1] + next[1]) as f64;
                    e_curv[k] = cx * cx + cy * cy;
                    e_img[k] = grad.get(c[0], c[1]);
                    k += 1;
                }
            }
            let max_cont = e_cont.iter().cloned().fold(0.0, f64::max).max(1e-12);
            let max_curv = e_curv.iter().cloned().fold(0.0, f64::max).max(1e-12);
            let (gmin, gmax) = e_img
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let grange = f64::from((gmax - gmin).max(floor));
            // The normalised weights (multiplications instead of divisions in the loop).
            let (wc, wk, wi) = (p.alpha / max_cont, p.beta / max_curv, p.gamma / grange);
            let energy =
                |j: usize| wc * e_cont[j] + wk * e_curv[j] + wi * f64::from(gmin - e_img[j]);
            // Start from the current point; only a strict improvement moves it.
            let centre = (side * side) / 2;
            let mut best = (energy(centre), centre);
            for j in 0..side * side {
                let e = energy(j);
                if e < best.0 - 1e-12 {
                    best = (e, j);
                }
            }
            let j = best.1 as i64;
            let (du, dv) = (j % (2 * r + 1) - r, j / (2 * r + 1) - r);
            if du != 0 || dv != 0 {
                pts[i] = [cur[0] + du, cur[1] + dv];
                moved += 1;
            }
        }
        if moved < p.eps_n {
            converged = true;
            break;
        }
    }
    Snake {
        points: pts.iter().map(|q| [q[0] as f64, q[1] as f64]).collect(),
        iterations,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::conic::fit_ellipse_direct;
    use crate::image::BitDepth;

    fn disc(w: usize, h: usize, cu: f64, cv: f64, r: f64) -> GreyImage {
        let mut data = vec![0u16; w * h];
        for v in 0..h {
            for u in 0..w {
                // 4x4 supersampled coverage.
                let mut c = 0;
                for sv in 0..4 {
                    for su in 0..4 {
                        let x = u as f64 - 0.375 + su as f64 * 0.25;
                        let y = v as f64 - 0.375 + sv as f64 * 0.25;
                        if (x - cu).hypot(y - cv) < r {
                            c += 1;
                        }
                    }
                }
                data[v * w + u] = (200 - 180 * c / 16) as u16;
            }
        }
        GreyImage::new(w, h, BitDepth::Eight, data).unwrap()
    }

    #[test]
    fn snake_converges_onto_the_edge() {
        let img = disc(160, 120, 80.3, 60.6, 30.0);
        let init = Ellipse::new(81.5, 59.5, 33.0, 28.0, 0.2).unwrap();
        let params = SnakeParams {
            spacing_px: 3.0,
            alpha: 1.0,
            beta: 1.0,
            gamma: 1.2,
            radius: 1,
            eps_n: 3,
            max_iterations: 100,
        };
        let s = evolve(&img, &init, &params);
        assert!(s.converged, "{} iterations", s.iterations);
        let f = fit_ellipse_direct(&s.points).unwrap();
        assert!(
            (f.cu - 80.3).abs() < 0.5 && (f.cv - 60.6).abs() < 0.5,
            "{f:?}"
        );
        assert!(
            (f.a - 30.0).abs() < 1.5 && (f.b - 30.0).abs() < 1.5,
            "{f:?}"
        );
    }
}
