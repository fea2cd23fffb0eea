//! Stage 2b of the saliency-snake method: seeded random six-point ellipse voting.
//!
//! Paper Section 3: "randomly select six points from the retrieved contours and fit an
//! ellipse E_cand to them. Finally, vote for the candidate ellipse E_cand according to the
//! distance threshold eps_d between contour points and the ellipse. If the number of
//! candidate ellipses reaches M, retrieve the votes ... The ellipse with the largest number
//! of votes is chosen as the initial contour of the snake model."
//!
//! Each candidate is the direct least-squares fit ([`super::conic`]) of six distinct points
//! drawn by a ChaCha8 generator seeded from the configuration, so the result is reproducible
//! bit for bit. A draw whose six points do not determine an ellipse is not a candidate (it
//! is redrawn, at most `4 M` draws in all). A vote is a contour point within `eps_d`
//! (Sampson distance) of the candidate. Ties go to the earlier candidate. The winner is then
//! refit (direct least squares) to its own voters, which removes the six-point noise before
//! the snake starts.
//!
//! The candidates are scored on their conics
//! ([`fit_ellipse_conic6`](super::conic::fit_ellipse_conic6): the same fit and the same
//! validity checks, without the conversion to centre form): the Sampson distance
//! `f / |grad f|` does not depend on the conic's scale, so the test needs neither the axes
//! nor the angle. Only the winner is converted to an [`Ellipse`].

use super::conic::{fit_ellipse_conic6_inline, fit_ellipse_direct, CentredConic};
use super::ellipse::Ellipse;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The outcome of the vote.
#[derive(Clone, Debug, PartialEq)]
pub struct Vote {
    /// The winning ellipse, refit to its voters.
    pub ellipse: Ellipse,
    /// Votes of the winning candidate.
    pub votes: usize,
    /// Votes over the number of contour points.
    pub vote_fraction: f64,
    /// Candidates that were scored (at most M).
    pub candidates: usize,
}

/// The vote test: is the Sampson distance `|f / |grad f||` of the point at most `eps_d`?
/// Evaluated as `f^2 <= eps_d^2 |grad f|^2`, without the square root and the division (the
/// same test up to rounding; a point at the centre, where the gradient vanishes, never
/// votes).
fn voter_test(e: &Ellipse, eps_d: f64) -> impl Fn([f64; 2]) -> bool {
    let (s, c) = e.angle.sin_cos();
    let (cu, cv) = (e.cu, e.cv);
    let (ia2, ib2) = (1.0 / (e.a * e.a), 1.0 / (e.b * e.b));
    // |grad f|^2 = 4 (x^2/a^4 + y^2/b^4).
    let k = 4.0 * eps_d * eps_d;
    move |p: [f64; 2]| {
        let (du, dv) = (p[0] - cu, p[1] - cv);
        let x = c * du + s * dv;
        let y = -s * du + c * dv;
        let (xx, yy) = (x * x * ia2, y * y * ib2);
        let f = xx + yy - 1.0;
        f * f <= k * (xx * ia2 + yy * ib2)
    }
}

/// [`voter_test`] on a candidate's conic `f = A x^2 + B x y + C y^2 + f0` (`(x, y)` the point
/// minus the centre): with `g = grad f = (2A x + B y, B x + 2C y)`, `2 f = x g_x + y g_y + 2 f0`
/// (Euler), and the test is `(2 f)^2 <= 4 eps_d^2 |g|^2`. The same test as [`voter_test`] on
/// the conic's ellipse up to rounding (a point within rounding of the `eps_d` boundary may
/// vote differently); at the centre `g = 0` and the point never votes.
#[inline(always)]
fn conic_voter_test(k: &CentredConic, eps_d: f64) -> impl Fn([f64; 2]) -> bool {
    let [a, b, c, ..] = k.conic;
    let (a2, c2, f2) = (2.0 * a, 2.0 * c, 2.0 * k.f0);
    let (cu, cv) = (k.cu, k.cv);
    let k4 = 4.0 * eps_d * eps_d;
    move |p: [f64; 2]| {
        let (x, y) = (p[0] - cu, p[1] - cv);
        let gx = a2 * x + b * y;
        let gy = b * x + c2 * y;
        let h = x * gx + y * gy + f2;
        h * h <= k4 * (gx * gx + gy * gy)
    }
}

/// Counts the points within `eps_d` of the ellipse.
pub fn count_votes(e: &Ellipse, points: &[[f64; 2]], eps_d: f64) -> usize {
    let votes = voter_test(e, eps_d);
    points.iter().filter(|p| votes(**p)).count()
}

/// The votes for the candidate `k` when there is no best yet (`to_beat = None`) or when
/// they are more than the best's `to_beat`, else `None`; the count stops as soon as the
/// remaining points cannot lift it above `to_beat`.
#[inline(always)]
fn count_votes_beating(
    k: &CentredConic,
    points: &[[f64; 2]],
    eps_d: f64,
    to_beat: Option<usize>,
) -> Option<usize> {
    count_beating(conic_voter_test(k, eps_d), points, to_beat)
}

/// [`count_votes_beating`] with any vote test.
#[inline(always)]
fn count_beating(
    votes: impl Fn([f64; 2]) -> bool,
    points: &[[f64; 2]],
    to_beat: Option<usize>,
) -> Option<usize> {
    let n = points.len();
    // With `votes > to_beat`, at most `n - to_beat - 1` points may miss.
    let miss_limit = match to_beat {
        None => n + 1,
        Some(b) if b >= n => return None,
        Some(b) => n - b,
    };
    // Counted in blocks (a branch-free inner loop the compiler vectorises), the limit
    // checked after each block.
    let mut misses = 0;
    for block in points.chunks(16) {
        misses += block.iter().filter(|p| !votes(**p)).count();
        if misses >= miss_limit {
            return None;
        }
    }
    Some(n - misses)
}

/// The candidate loop of [`vote`]: the best candidate, its votes and the number of
/// candidates scored.
#[inline(always)]
fn candidates_loop(
    points: &[[f64; 2]],
    eps_d: f64,
    m: usize,
    seed: u64,
) -> Option<(CentredConic, usize, usize)> {
    let n = points.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best: Option<(CentredConic, usize)> = None;
    let mut candidates = 0;
    let mut draws = 0;
    while candidates < m && draws < 4 * m {
        draws += 1;
        let mut idx = [0usize; 6];
        let mut k = 0;
        while k < 6 {
            let i = rng.random_range(0..n);
            if !idx[..k].contains(&i) {
                idx[k] = i;
                k += 1;
            }
        }
        let six = [
            points[idx[0]],
            points[idx[1]],
            points[idx[2]],
            points[idx[3]],
            points[idx[4]],
            points[idx[5]],
        ];
        // Exactly the draws for which `fit_ellipse_direct` gives an ellipse.
        let Some(conic) = fit_ellipse_conic6_inline(&six) else {
            continue;
        };
        candidates += 1;
        // Only a candidate with more votes than the best so far can replace it, so the
        // count stops once that is out of reach (same winner, fewer distance evaluations).
        let to_beat = best.as_ref().map(|(_, v)| *v);
        if let Some(votes) = count_votes_beating(&conic, points, eps_d, to_beat) {
            best = Some((conic, votes));
        }
    }
    best.map(|(c, v)| (c, v, candidates))
}

/// Runs the vote over `m` candidates; `None` when no six-point draw gave an ellipse
/// (fewer than six points, or all draws degenerate).
pub fn vote(points: &[[f64; 2]], eps_d: f64, m: usize, seed: u64) -> Option<Vote> {
    let n = points.len();
    if n < 6 || m == 0 {
        return None;
    }
    // The candidate loop (fits and scores) compiled for AVX2 as well: the same operations,
    // so the same result bit for bit.
    let best = super::avx2::with_avx2(
        #[inline(always)]
        || candidates_loop(points, eps_d, m, seed),
    );
    let (conic, _, candidates) = best?;
    // The winner's ellipse is the one `fit_ellipse_direct` gives for its six points; its
    // votes are recounted by the ellipse's own test, as for the refit below.
    let e = Ellipse::from_conic(&conic.conic)?;
    let votes = count_votes(&e, points, eps_d);
    let is_voter = voter_test(&e, eps_d);
    let voters: Vec<[f64; 2]> = points.iter().filter(|p| is_voter(**p)).copied().collect();
    let refined = fit_ellipse_direct(&voters).unwrap_or(e);
    let refined_votes = count_votes(&refined, points, eps_d);
    let (ellipse, votes) = if refined_votes >= votes {
        (refined, refined_votes)
    } else {
        (e, votes)
    };
    Some(Vote {
        ellipse,
        votes,
        vote_fraction: votes as f64 / n as f64,
        candidates,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vote_finds_the_ellipse_among_clutter_and_is_deterministic() {
        let truth = Ellipse::new(80.0, 60.0, 30.0, 22.0, 0.5).unwrap();
        let mut pts: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let p = truth.point_at(i as f64 * std::f64::consts::TAU / 200.0);
                [p[0].round(), p[1].round()]
            })
            .collect();
        // 30 % clutter: a straight "dust fibre" of points.
        pts.extend((0..86).map(|i| [20.0 + i as f64, 10.0 + 0.3 * i as f64]));
        let a = vote(&pts, 1.0, 200, 7).unwrap();
        let b = vote(&pts, 1.0, 200, 7).unwrap();
        assert_eq!(a, b);
        assert!(
            (a.ellipse.cu - 80.0).abs() < 0.3 && (a.ellipse.cv - 60.0).abs() < 0.3,
            "{a:?}"
        );
        assert!(a.votes >= 195, "{a:?}");
    }

    /// The candidate test's view of an ellipse: its conic, centre and value -1 there.
    fn centred(e: &Ellipse) -> CentredConic {
        CentredConic {
            conic: e.to_conic(),
            cu: e.cu,
            cv: e.cv,
            f0: -1.0,
        }
    }

    #[test]
    fn early_stopped_count_agrees_with_the_full_count() {
        let e = Ellipse::new(50.0, 40.0, 20.0, 12.0, 0.3).unwrap();
        let pts: Vec<[f64; 2]> = (0..90)
            .map(|i| {
                let p = e.point_at(i as f64 * 0.07);
                // Every third point off the ellipse.
                let off = if i % 3 == 0 { 3.0 } else { 0.2 };
                [p[0] + off, p[1]]
            })
            .collect();
        let full = count_votes(&e, &pts, 1.0);
        assert!(full > 0 && full < pts.len());
        let k = centred(&e);
        assert_eq!(count_votes_beating(&k, &pts, 1.0, None), Some(full));
        for b in 0..=pts.len() + 1 {
            let want = (full > b).then_some(full);
            assert_eq!(count_votes_beating(&k, &pts, 1.0, Some(b)), want, "b = {b}");
        }
    }

    //= spec/detector.md#voting
    //= type=test
    //# The voting MUST draw six contour points at random from a generator seeded by the
    //# configuration's `seed`, fit an ellipse to them, count the contour points within `eps_d` of it,
    //# and keep the most-voted of `M` candidates.
    #[test]
    fn conic_test_is_the_ellipse_test_away_from_the_boundary() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..2000 {
            let e = Ellipse::new(
                rng.random_range(0.0..300.0),
                rng.random_range(0.0..300.0),
                rng.random_range(3.0..90.0),
                rng.random_range(2.0..90.0),
                rng.random_range(-2.0..2.0),
            )
            .unwrap();
            let eps = rng.random_range(0.3..3.0);
            // The conic as the fit scales it: any non-zero factor.
            let scale: f64 =
                rng.random_range(-3.0..3.0f64).exp() * if rng.random() { 1.0 } else { -1.0 };
            let mut k = centred(&e);
            k.conic = k.conic.map(|x| x * scale);
            k.f0 = -scale;
            let conic_votes = conic_voter_test(&k, eps);
            let sampson = e.sampson_fn();
            for _ in 0..50 {
                let p = [
                    rng.random_range(-50.0..350.0),
                    rng.random_range(-50.0..350.0),
                ];
                let d = sampson(p).abs();
                if (d - eps).abs() > 1e-9 * eps {
                    assert_eq!(conic_votes(p), d <= eps, "{e:?} {eps} {p:?}");
                }
            }
            assert!(!conic_votes([e.cu, e.cv]));
        }
    }

    /// The vote as it was before the candidates were scored on their conics (fit converted
    /// to an ellipse, scored in the ellipse's frame): the reference for the tests.
    mod reference {
        use super::super::*;

        /// The early-stopped count (shared: it is tested against the full count) with the
        /// ellipse's own vote test.
        fn count_votes_beating(
            e: &Ellipse,
            points: &[[f64; 2]],
            eps_d: f64,
            to_beat: Option<usize>,
        ) -> Option<usize> {
            count_beating(voter_test(e, eps_d), points, to_beat)
        }

        pub fn vote(points: &[[f64; 2]], eps_d: f64, m: usize, seed: u64) -> Option<Vote> {
            let n = points.len();
            if n < 6 || m == 0 {
                return None;
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut best: Option<(Ellipse, usize)> = None;
            let mut candidates = 0;
            let mut draws = 0;
            while candidates < m && draws < 4 * m {
                draws += 1;
                let mut idx = [0usize; 6];
                let mut k = 0;
                while k < 6 {
                    let i = rng.random_range(0..n);
                    if !idx[..k].contains(&i) {
                        idx[k] = i;
                        k += 1;
                    }
                }
                let six: [[f64; 2]; 6] = idx.map(|i| points[i]);
                let Ok(e) = fit_ellipse_direct(&six) else {
                    continue;
                };
                candidates += 1;
                let to_beat = best.as_ref().map(|(_, v)| *v);
                if let Some(votes) = count_votes_beating(&e, points, eps_d, to_beat) {
                    best = Some((e, votes));
                }
            }
            let (e, votes) = best?;
            let is_voter = voter_test(&e, eps_d);
            let voters: Vec<[f64; 2]> = points.iter().filter(|p| is_voter(**p)).copied().collect();
            let refined = fit_ellipse_direct(&voters).unwrap_or(e);
            let refined_votes = count_votes(&refined, points, eps_d);
            let (ellipse, votes) = if refined_votes >= votes {
                (refined, refined_votes)
            } else {
                (e, votes)
            };
            Some(Vote {
                ellipse,
                votes,
                vote_fraction: votes as f64 / n as f64,
                candidates,
            })
        }
    }

    /// Contour-like point sets: a pixel-rounded (or noisy) ellipse, part of it missing, with
    /// straight or scattered clutter.
    fn random_contour(rng: &mut ChaCha8Rng) -> Vec<[f64; 2]> {
        let e = Ellipse::new(
            rng.random_range(40.0..280.0),
            rng.random_range(40.0..200.0),
            rng.random_range(4.0..40.0),
            rng.random_range(3.0..40.0),
            rng.random_range(-2.0..2.0),
        )
        .unwrap();
        let n = rng.random_range(6..250);
        let arc = rng.random_range(1.0..std::f64::consts::TAU);
        let noise = [0.0, 0.3, 1.0][rng.random_range(0..3)];
        let mut pts: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let p = e.point_at(arc * i as f64 / n as f64);
                let p = [
                    p[0] + noise * rng.random_range(-1.0..1.0),
                    p[1] + noise * rng.random_range(-1.0..1.0),
                ];
                if rng.random_range(0..4) == 0 {
                    p
                } else {
                    [p[0].round(), p[1].round()]
                }
            })
            .collect();
        let clutter = rng.random_range(0..n / 2 + 1);
        let (u0, v0, du, dv) = (
            rng.random_range(0.0..300.0),
            rng.random_range(0.0..200.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        for i in 0..clutter {
            pts.push(if rng.random() {
                [(u0 + du * i as f64).round(), (v0 + dv * i as f64).round()]
            } else {
                [
                    rng.random_range(0.0..300.0f64).round(),
                    rng.random_range(0.0..200.0f64).round(),
                ]
            });
        }
        pts
    }

    //= spec/detector.md#voting
    //= type=test
    //# The same image, configuration and seed MUST give the same detection bit for bit.
    #[test]
    fn vote_gives_the_reference_vote() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut some = 0;
        for case in 0..3000 {
            let pts = random_contour(&mut rng);
            let eps = [0.5, 1.0, 2.0][case % 3];
            let m = [1, 20, 200][case % 5 % 3];
            let seed = rng.random();
            let want = reference::vote(&pts, eps, m, seed);
            let got = vote(&pts, eps, m, seed);
            assert_eq!(
                got,
                want,
                "case {case}: {} points, eps {eps}, M {m}",
                pts.len()
            );
            // The copy compiled for the x86-64 baseline agrees with the AVX2 copy `vote` ran.
            let plain = candidates_loop(&pts, eps, m, seed);
            let avx2 = super::super::avx2::with_avx2(|| candidates_loop(&pts, eps, m, seed));
            assert_eq!(plain, avx2, "case {case}");
            some += usize::from(got.is_some());
        }
        assert!(some > 2500, "{some}");
    }

    #[test]
    fn too_few_points_is_none() {
        assert!(vote(&[[0.0, 0.0]; 5], 1.0, 10, 1).is_none());
    }
}

/// Constraints on the candidates of [`vote_constrained`] (downsampled px).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Constraints {
    /// Smallest semi-minor axis.
    pub min_b: f64,
    /// Smallest axis ratio b/a.
    pub min_ratio: f64,
    /// The ellipse's bounding box must lie within `[0, w] x [0, h]`.
    pub bounds: [f64; 2],
}

impl Constraints {
    /// True when `e` satisfies them.
    pub fn admit(&self, e: &Ellipse) -> bool {
        let [hu, hv] = e.half_extent();
        e.b >= self.min_b
            && e.b >= self.min_ratio * e.a
            && e.cu - hu >= 0.0
            && e.cv - hv >= 0.0
            && e.cu + hu <= self.bounds[0]
            && e.cv + hv <= self.bounds[1]
    }
}

/// Six-point voting for a rim seen only in part (issue 14, spec/detector.md, "Partial
/// rims"): the six points of each of `m` candidates are drawn from a window of a quarter of
/// the (ordered) contour starting at a random point, so that they lie on one arc more often
/// than six points drawn over the whole contour, and candidates that break `limits` (the
/// thin ellipses that fit an occluder's straight edges) do not vote. The winner is refit to
/// its voters, as in [`vote`].
pub fn vote_constrained(
    points: &[[f64; 2]],
    eps_d: f64,
    m: usize,
    seed: u64,
    limits: &Constraints,
) -> Option<Vote> {
    let n = points.len();
    if n < 12 || m == 0 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9A27_1A1E);
    let win = (n / 4).max(6);
    let mut best: Option<(Ellipse, usize)> = None;
    let mut six = [[0.0; 2]; 6];
    for _ in 0..m {
        let start = rng.random_range(0..n);
        for p in &mut six {
            *p = points[(start + rng.random_range(0..win)) % n];
        }
        let Ok(e) = fit_ellipse_direct(&six) else {
            continue;
        };
        if !limits.admit(&e) {
            continue;
        }
        let votes = count_votes(&e, points, eps_d);
        if best.as_ref().is_none_or(|(_, b)| votes > *b) {
            best = Some((e, votes));
        }
    }
    let (e, votes) = best?;
    let is_voter = voter_test(&e, eps_d);
    let voters: Vec<[f64; 2]> = points.iter().filter(|p| is_voter(**p)).copied().collect();
    let (ellipse, votes) = match fit_ellipse_direct(&voters) {
        Ok(r) if limits.admit(&r) && count_votes(&r, points, eps_d) >= votes => {
            let v = count_votes(&r, points, eps_d);
            (r, v)
        }
        _ => (e, votes),
    };
    Some(Vote {
        ellipse,
        votes,
        vote_fraction: votes as f64 / n as f64,
        candidates: m,
    })
}
