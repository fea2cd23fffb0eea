//! One test per detector stage, on synthetic point sets and hand-drawn images: conic fits
//! against exact conics, near-circles and degenerate sets; saliency; threshold; contours
//! against a hand-checked image; six-point voting; snake convergence; sub-pixel edges against
//! an analytic edge; configuration validation; determinism.

mod detect_common;

use detect_common::{centre_error, disc};
use drillvision::detect::conic::{fit_ellipse_direct, ConicError};
use drillvision::detect::geometric::{fit_ellipse_robust, RobustOptions};
use drillvision::detect::saliency::{downsample, frequency_tuned, ByteImage};
use drillvision::detect::{
    self, contours, snake, subpixel, threshold, voting, DetectError, DetectorConfig,
    DetectorParams, Ellipse, Method,
};
use proptest::prelude::*;

fn on_ellipse(e: &Ellipse, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| e.point_at(i as f64 * std::f64::consts::TAU / n as f64))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    //= spec/detector.md#conic-fit
    //= type=test
    //# The direct fit MUST return a real ellipse or an error; it MUST NOT return a hyperbola, a
    //# parabola, an imaginary ellipse or an ellipse more than 20 times larger than the spread of the
    //# points.
    #[test]
    fn direct_fit_recovers_exact_ellipses(
        cu in -2000.0f64..4000.0, cv in -2000.0f64..4000.0,
        a in 5.0f64..800.0, ratio in 0.2f64..1.0, angle in -3.2f64..3.2,
        n in 6usize..200,
    ) {
        let e = Ellipse::new(cu, cv, a, a * ratio, angle).unwrap();
        let f = fit_ellipse_direct(&on_ellipse(&e, n)).unwrap();
        let tol = 1e-6 * a.max(1.0) * (1.0 + cu.abs().max(cv.abs()) / a);
        prop_assert!((f.cu - e.cu).abs() < tol && (f.cv - e.cv).abs() < tol, "{:?} vs {:?}", f, e);
        prop_assert!((f.a - e.a).abs() < tol && (f.b - e.b).abs() < tol, "{:?} vs {:?}", f, e);
        // Conic of the fit is an ellipse: 4AC - B^2 > 0.
        let k = f.to_conic();
        prop_assert!(4.0 * k[0] * k[2] - k[1] * k[1] > 0.0);
    }

    //= spec/detector.md#conic-fit
    //= type=test
    //# The direct fit MUST return a real ellipse or an error; it MUST NOT return a hyperbola, a
    //# parabola, an imaginary ellipse or an ellipse more than 20 times larger than the spread of the
    //# points.
    #[test]
    fn direct_fit_never_returns_a_non_ellipse(
        pts in proptest::collection::vec((-50.0f64..50.0, -50.0f64..50.0), 6..40)
    ) {
        let pts: Vec<[f64; 2]> = pts.into_iter().map(|(u, v)| [u, v]).collect();
        // The spread as the spec defines it: the largest distance of a point from the
        // points' centroid.
        let n = pts.len() as f64;
        let (mu, mv) = (
            pts.iter().map(|p| p[0]).sum::<f64>() / n,
            pts.iter().map(|p| p[1]).sum::<f64>() / n,
        );
        let spread = pts.iter().map(|p| (p[0] - mu).hypot(p[1] - mv)).fold(0.0, f64::max);
        if let Ok(e) = fit_ellipse_direct(&pts) {
            prop_assert!(e.a <= 20.0 * spread * (1.0 + 1e-12), "{e:?}, spread {spread}");
            // Its conic is a real ellipse (not a hyperbola, parabola or imaginary conic):
            // elliptic discriminant, and the curve separates its centre from far points.
            let k = e.to_conic();
            prop_assert!(4.0 * k[0] * k[2] - k[1] * k[1] > 0.0);
            let f = |p: &[f64; 2]| k[0] * p[0] * p[0] + k[1] * p[0] * p[1] + k[2] * p[1] * p[1]
                + k[3] * p[0] + k[4] * p[1] + k[5];
            // A real ellipse has points on both sides of its curve: f < 0 inside.
            prop_assert!(f(&[e.cu, e.cv]) * f(&[e.cu + 2.0 * e.a, e.cv]) < 0.0);
        }
    }
}

//= spec/detector.md#conic-fit
//= type=test
//# The direct fit MUST return a real ellipse or an error; it MUST NOT return a hyperbola, a
//# parabola, an imaginary ellipse or an ellipse more than 20 times larger than the spread of the
//# points.
#[test]
fn exact_arcs_are_refused_just_beyond_twenty_times_their_spread() {
    // Exact points on a short arc of one ellipse: the fit recovers it while its semi-major axis
    // is below 20 times the points' spread and refuses it above; the arc is chosen for each
    // ratio (spread = largest distance from the centroid, computed here).
    let e = Ellipse::new(100.0, 50.0, 1000.0, 600.0, 0.3).unwrap();
    let arc = |half: f64| -> Vec<[f64; 2]> {
        (0..60)
            .map(|i| e.point_at(1.2 + half * (i as f64 / 59.0 * 2.0 - 1.0)))
            .collect()
    };
    let spread = |pts: &[[f64; 2]]| {
        let n = pts.len() as f64;
        let mu = pts.iter().map(|p| p[0]).sum::<f64>() / n;
        let mv = pts.iter().map(|p| p[1]).sum::<f64>() / n;
        pts.iter()
            .map(|p| (p[0] - mu).hypot(p[1] - mv))
            .fold(0.0, f64::max)
    };
    for ratio in [12.0, 18.0, 19.5, 20.5, 22.0, 30.0] {
        // Bisection on the arc's half-angle for a / spread = ratio.
        let (mut lo, mut hi) = (1e-4, 1.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if e.a / spread(&arc(mid)) > ratio {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let pts = arc(0.5 * (lo + hi));
        match fit_ellipse_direct(&pts) {
            Ok(f) => {
                assert!(ratio < 20.0, "ratio {ratio}: accepted {f:?}");
                assert!(
                    (f.cu - e.cu).abs() < 1e-3 && (f.a - e.a).abs() < 1e-3,
                    "{f:?}"
                );
            }
            Err(err) => {
                assert!(ratio > 20.0, "ratio {ratio}: {err}");
                assert!(matches!(err, ConicError::IllConditioned { .. }), "{err}");
            }
        }
    }
}

//= spec/detector.md#conic-fit
//= type=test
//# Points on an exact circle or a near-circle (axis ratio within 1e-12 of 1) MUST be fitted to
//# within 1e-6 px of the true centre and semi-axes.
#[test]
fn near_circular_point_sets_fit_exactly() {
    for (cu, cv) in [(0.0, 0.0), (647.5, 482.5), (12000.25, -9000.75)] {
        for r in [3.0, 40.0, 150.0, 600.0] {
            for eps in [0.0, 1e-15, 1e-12] {
                for n in [6, 7, 24, 1000] {
                    let e = Ellipse::new(cu, cv, r * (1.0 + eps), r, 0.7).unwrap();
                    let f = fit_ellipse_direct(&on_ellipse(&e, n))
                        .unwrap_or_else(|err| panic!("{cu} {cv} {r} {eps} {n}: {err}"));
                    assert!(
                        (f.cu - cu).abs() < 1e-6 && (f.cv - cv).abs() < 1e-6,
                        "centre {f:?} r={r} n={n}"
                    );
                    assert!(
                        (f.a - r).abs() < 1e-6 && (f.b - r).abs() < 1e-6,
                        "axes {f:?}"
                    );
                }
            }
        }
    }
    // A digitised circle (pixel-rounded points, the near-circle case of real contours).
    let pts: Vec<[f64; 2]> =
        on_ellipse(&Ellipse::new(300.0, 200.0, 100.0, 100.0, 0.0).unwrap(), 628)
            .into_iter()
            .map(|p| [p[0].round(), p[1].round()])
            .collect();
    let f = fit_ellipse_direct(&pts).unwrap();
    assert!(
        (f.cu - 300.0).abs() < 0.05 && (f.cv - 200.0).abs() < 0.05 && (f.a - 100.0).abs() < 0.2
    );
}

//= spec/detector.md#conic-fit
//= type=test
//# Fewer than six points, a non-finite coordinate, and collinear or coincident points MUST be
//# errors.
#[test]
fn degenerate_point_sets_are_errors() {
    let e = Ellipse::new(10.0, 10.0, 5.0, 3.0, 0.0).unwrap();
    assert_eq!(
        fit_ellipse_direct(&on_ellipse(&e, 5)),
        Err(ConicError::TooFewPoints { needed: 6, got: 5 })
    );
    let mut pts = on_ellipse(&e, 10);
    pts[4][0] = f64::INFINITY;
    assert_eq!(
        fit_ellipse_direct(&pts),
        Err(ConicError::NonFinite { index: 4 })
    );
    let line: Vec<[f64; 2]> = (0..20).map(|i| [i as f64 * 3.0, 7.0 - i as f64]).collect();
    assert_eq!(fit_ellipse_direct(&line), Err(ConicError::Degenerate));
    assert_eq!(
        fit_ellipse_direct(&[[1.0, 1.0]; 12]),
        Err(ConicError::Degenerate)
    );
    // A short, nearly straight arc: a huge "ellipse" the data do not determine.
    let arc: Vec<[f64; 2]> = (0..20)
        .map(|i| {
            let t = i as f64 * 1e-4;
            [1e5 * t.cos(), 1e5 * t.sin()]
        })
        .collect();
    assert!(fit_ellipse_direct(&arc).is_err());
    assert!(fit_ellipse_robust(&line, None, &RobustOptions::default()).is_err());
}

//= spec/detector.md#saliency
//= type=test
//# The saliency map MUST be normalised to integers 0..=255 and thresholded with the fixed
//# threshold `T_s`.
#[test]
fn saliency_marks_the_hole_and_threshold_cuts_it_out() {
    let truth = Ellipse::new(160.0, 120.0, 40.0, 40.0, 0.0).unwrap();
    let img = disc(320, 240, &truth, 30.0, 200.0, 4.0);
    let map = frequency_tuned(&downsample(&img, 4));
    assert_eq!((map.width, map.height), (80, 60));
    assert_eq!(*map.data.iter().max().unwrap(), 255);
    assert_eq!(*map.data.iter().min().unwrap(), 0);
    let bin = threshold::fixed(&map, 96);
    // Inside the hole (ds pixel (40, 30)) salient, far outside not.
    assert_eq!(bin.data[30 * 80 + 40], 255);
    assert_eq!(bin.data[5 * 80 + 5], 0);
    // The salient area is the disc's: pi * 10^2 ds pixels, within 10 %.
    let area = bin.data.iter().filter(|&&x| x > 0).count() as f64;
    assert!(
        (area / (std::f64::consts::PI * 100.0) - 1.0).abs() < 0.1,
        "{area}"
    );
}

//= spec/detector.md#saliency
//= type=test
//# The saliency of a downsampled pixel MUST be the distance |G * I - I_ref| of its 5x5 binomial
//# blur (weights 1, 4, 6, 4, 1 per axis, edges clamped) from the reference level I_ref, the median
//# of the pixels on every second row and column, mapped linearly so that the smallest value is 0
//# and the largest 255, rounded to the nearest integer (a constant image gives an all-zero map).
#[test]
fn saliency_is_the_blurred_distance_from_the_lattice_median_written_out() {
    use drillvision::detect::saliency::FloatImage;
    // A 23 x 17 image: surface levels 100..=104 in a pattern, a dark 5 x 4 patch at 20.
    let (w, h) = (23usize, 17usize);
    let data: Vec<f32> = (0..w * h)
        .map(|i| {
            let (u, v) = (i % w, i / w);
            if (8..13).contains(&u) && (6..10).contains(&v) {
                20.0
            } else {
                100.0 + ((u * 7 + v * 3) % 5) as f32
            }
        })
        .collect();
    let img = FloatImage {
        width: w,
        height: h,
        data: data.clone(),
    };
    // The median of the pixels of even row and even column (12 x 9 = 108 values, 8 of them
    // in the patch): the mean of the 54th and 55th order statistics, or within that bin.
    let mut lattice: Vec<f32> = (0..h)
        .step_by(2)
        .flat_map(|v| (0..w).step_by(2).map(move |u| (u, v)))
        .map(|(u, v)| data[v * w + u])
        .collect();
    lattice.sort_by(f32::total_cmp);
    let (m_lo, m_hi) = (lattice[lattice.len() / 2 - 1], lattice[lattice.len() / 2]);
    let k = [1.0f64, 4.0, 6.0, 4.0, 1.0];
    let at = |u: isize, v: isize| {
        let (u, v) = (
            u.clamp(0, w as isize - 1) as usize,
            v.clamp(0, h as isize - 1) as usize,
        );
        f64::from(data[v * w + u])
    };
    let map_for = |m: f64| -> Vec<u8> {
        let s: Vec<f64> = (0..w * h)
            .map(|i| {
                let (u, v) = ((i % w) as isize, (i / w) as isize);
                let mut acc = 0.0;
                for (dv, kv) in k.iter().enumerate() {
                    for (du, ku) in k.iter().enumerate() {
                        acc += kv * ku * at(u + du as isize - 2, v + dv as isize - 2);
                    }
                }
                (acc / 256.0 - m).abs()
            })
            .collect();
        let (lo, hi) = s
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
        s.iter()
            .map(|x| ((x - lo) * 255.0 / (hi - lo)).round() as u8)
            .collect()
    };
    let map = frequency_tuned(&img);
    assert_eq!((map.width, map.height), (w, h));
    // The module takes the median from a histogram, interpolated within its bin (half a
    // grey level either side of the middle values): for some level there, the map written
    // out here agrees with the module's within one level (f32 arithmetic and rounding).
    let worst = |m: f64| {
        let mine = map_for(m);
        mine.iter()
            .zip(&map.data)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap()
    };
    let best = (0..=200)
        .map(|i| f64::from(m_lo) - 0.5 + (f64::from(m_hi - m_lo) + 1.0) * i as f64 / 200.0)
        .map(|m| (worst(m), m))
        .min_by_key(|x| x.0)
        .unwrap();
    assert!(
        best.0 <= 1,
        "largest difference {} levels at I_ref = {}",
        best.0,
        best.1
    );
    // A reference level far from the median (the image mean, Achanta's choice) does not.
    let mean = data.iter().map(|&x| f64::from(x)).sum::<f64>() / data.len() as f64;
    assert!(worst(mean) > 1, "the mean {mean} also fits");
    assert_eq!(*map.data.iter().max().unwrap(), 255);
    assert_eq!(*map.data.iter().min().unwrap(), 0);
    // Constant image: all zero.
    let flat = FloatImage {
        width: w,
        height: h,
        data: vec![77.0; w * h],
    };
    assert!(frequency_tuned(&flat).data.iter().all(|&x| x == 0));
}

#[test]
fn otsu_threshold_separates_hole_and_surface() {
    let truth = Ellipse::new(100.0, 80.0, 30.0, 30.0, 0.0).unwrap();
    let img = disc(200, 160, &truth, 40.0, 210.0, 10.0);
    let t = threshold::otsu(&threshold::histogram(&img.to_u8())).unwrap();
    assert!((60..190).contains(&t), "{t}");
}

//= spec/detector.md#contours
//= type=test
//# Contours MUST be found by Suzuki-Abe border following on the binary image surrounded by
//# background, so that regions touching the image edge keep their borders.
#[test]
fn contours_of_a_hand_checked_image() {
    // Two regions: a 3x2 block at the left edge, and a plus sign; hand-traced borders.
    let rows = ["##.....", "##..#..", "##.###.", "....#..", "......."];
    let data = rows
        .iter()
        .flat_map(|r| r.bytes().map(|b| if b == b'#' { 255 } else { 0 }))
        .collect();
    let bin = ByteImage {
        width: 7,
        height: 5,
        data,
    };
    let cs = contours::find_contours(&bin);
    assert_eq!(cs.len(), 2);
    assert!(cs.iter().all(|c| c.outer && c.parent.is_none()));
    let mut block = cs[0].points.clone();
    block.sort();
    block.dedup();
    assert_eq!(block, vec![[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]);
    // The plus: followed from its top pixel (Suzuki & Abe's raster start), counter-clockwise
    // on screen (left neighbour first).
    assert_eq!(cs[1].points, vec![[4, 1], [3, 2], [4, 3], [5, 2]]);
}

//= spec/detector.md#voting
//= type=test
//# The voting MUST draw six contour points at random from a generator seeded by the
//# configuration's `seed`, fit an ellipse to them, count the contour points within `eps_d` of it,
//# and keep the most-voted of `M` candidates.
#[test]
fn six_point_voting_rejects_clutter() {
    let truth = Ellipse::new(120.0, 90.0, 50.0, 35.0, -0.4).unwrap();
    let mut pts: Vec<[f64; 2]> = on_ellipse(&truth, 300)
        .into_iter()
        .map(|p| [p[0].round(), p[1].round()])
        .collect();
    // A dust fibre and a burr: 35 % of the points off the ellipse.
    pts.extend((0..80).map(|i| [60.0 + i as f64, 40.0 + 0.5 * i as f64]));
    pts.extend((0..25).map(|i| [168.0 - 0.2 * i as f64, 80.0 + i as f64 * 0.8]));
    let v = voting::vote(&pts, 1.0, 200, 42).unwrap();
    assert!(v.candidates == 200);
    assert!(v.votes >= 290 && v.votes < 330, "{v:?}");
    assert!(
        (v.ellipse.cu - truth.cu).abs() < 0.2 && (v.ellipse.cv - truth.cv).abs() < 0.2,
        "{v:?}"
    );
    // One candidate is a plain six-point fit: it cannot beat M = 200 here.
    let one = voting::vote(&pts, 1.0, 1, 42).unwrap();
    assert!(one.votes <= v.votes);
    // The direct fit of all points is pulled away by the clutter.
    let direct = fit_ellipse_direct(&pts).unwrap();
    assert!((direct.cu - truth.cu).hypot(direct.cv - truth.cv) > 1.0);
}

//= spec/detector.md#voting
//= type=test
//# The same image, configuration and seed MUST give the same detection bit for bit.
#[test]
fn detection_is_deterministic_for_a_seed() {
    let truth = Ellipse::new(320.4, 240.2, 70.0, 60.0, 0.2).unwrap();
    let img = disc(640, 480, &truth, 30.0, 200.0, 20.0);
    let cfg = DetectorConfig::default();
    for m in Method::ALL {
        let a = detect::detect(&img, m, &cfg).unwrap();
        let b = detect::detect(&img, m, &cfg).unwrap();
        assert_eq!(a, b, "{m}");
    }
    let other = DetectorConfig::new(DetectorParams {
        seed: 99,
        ..DetectorParams::default()
    })
    .unwrap();
    let c = detect::detect(&img, Method::SaliencySnakeSubpixel, &other).unwrap();
    assert!(centre_error(&c, &truth) < 0.05);
}

//= spec/detector.md#snake
//= type=test
//# The snake MUST start from the voted ellipse discretised on the full-resolution image and stop
//# when fewer than `eps_n` points moved in an iteration.
#[test]
fn snake_converges_to_the_edge_and_stops_by_eps_n() {
    let truth = Ellipse::new(150.3, 110.6, 60.0, 50.0, 0.3).unwrap();
    let img = disc(300, 220, &truth, 30.0, 200.0, 4.0);
    let start = Ellipse::new(152.0, 109.0, 63.0, 47.0, 0.4).unwrap();
    let params = snake::SnakeParams {
        spacing_px: 3.0,
        alpha: 1.0,
        beta: 1.0,
        gamma: 1.2,
        radius: 1,
        eps_n: 3,
        max_iterations: 200,
    };
    let s = snake::evolve(&img, &start, &params);
    assert!(s.converged && s.iterations < 200, "{}", s.iterations);
    // Every point within 1.5 px of the true edge.
    let worst = s
        .points
        .iter()
        .map(|p| truth.orthogonal_distance(*p).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1.5, "{worst}");
    let f = fit_ellipse_direct(&s.points).unwrap();
    assert!((f.cu - truth.cu).hypot(f.cv - truth.cv) < 0.3, "{f:?}");
    // With eps_n above the number of points, one iteration runs.
    let once = snake::evolve(
        &img,
        &start,
        &snake::SnakeParams {
            eps_n: 100_000,
            ..params
        },
    );
    assert_eq!(once.iterations, 1);
    assert!(once.converged);
}

//= spec/detector.md#sub-pixel-refinement
//= type=test
//# Edge points MUST be located along the ellipse normals from the grey-level profile, and the
//# final ellipse MUST be a robust geometric fit that gives zero weight to points farther than
//# `tukey_c` robust standard deviations from it.
#[test]
fn subpixel_edges_match_the_analytic_edge_and_outliers_get_no_weight() {
    let truth = Ellipse::new(200.25, 150.75, 80.0, 65.0, 0.5).unwrap();
    let img = disc(400, 300, &truth, 30.0, 220.0, 0.0);
    let start = Ellipse::new(201.0, 150.0, 81.0, 64.0, 0.45).unwrap();
    let pts = subpixel::edge_points(
        &img,
        &start,
        &subpixel::SubpixelParams {
            spacing_px: 1.0,
            search_px: 5.0,
            window_px: 2.5,
        },
    );
    assert!(pts.len() as f64 > 0.95 * truth.perimeter());
    // Area-sampled edge without blur, noise-free: each edge point within 0.2 px of the analytic ellipse
    // (the pixel grid's bilinear bias) and the mean signed distance within 0.02 px.
    let d: Vec<f64> = pts.iter().map(|p| truth.orthogonal_distance(*p)).collect();
    let worst = d.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    assert!(worst < 0.2 && mean.abs() < 0.01, "{worst} {mean}");
    // Add outliers (a burr): the robust fit gives them zero weight.
    let mut with_burr = pts.clone();
    for p in with_burr.iter_mut().take(40) {
        p[0] -= 3.0;
    }
    let fit = fit_ellipse_robust(&with_burr, None, &RobustOptions::default()).unwrap();
    assert!(fit.inliers[..40].iter().all(|&i| !i));
    assert!(
        (fit.ellipse.cu - truth.cu).hypot(fit.ellipse.cv - truth.cv) < 0.01,
        "{:?}",
        fit.ellipse
    );
}

//= spec/detector.md#configuration
//= type=test
//# Every parameter MUST be validated when the configuration is built, and a value out of range
//# MUST be an error that names the field.
#[test]
fn configuration_is_validated_and_names_the_field() {
    assert!(DetectorConfig::new(DetectorParams::default()).is_ok());
    let d = DetectorParams::default;
    let cases: Vec<(&str, DetectorParams)> = vec![
        (
            "downsample",
            DetectorParams {
                downsample: 0,
                ..d()
            },
        ),
        ("t_s", DetectorParams { t_s: 255, ..d() }),
        (
            "min_radius_px",
            DetectorParams {
                min_radius_px: f64::NAN,
                ..d()
            },
        ),
        (
            "eps_d_px",
            DetectorParams {
                eps_d_px: -1.0,
                ..d()
            },
        ),
        (
            "m_candidates",
            DetectorParams {
                m_candidates: 0,
                ..d()
            },
        ),
        (
            "snake_spacing_px",
            DetectorParams {
                snake_spacing_px: 0.5,
                ..d()
            },
        ),
        (
            "snake_alpha",
            DetectorParams {
                snake_alpha: f64::INFINITY,
                ..d()
            },
        ),
        (
            "snake_gamma",
            DetectorParams {
                snake_gamma: 0.0,
                ..d()
            },
        ),
        (
            "snake_radius",
            DetectorParams {
                snake_radius: 9,
                ..d()
            },
        ),
        ("eps_n", DetectorParams { eps_n: 0, ..d() }),
        (
            "snake_max_iterations",
            DetectorParams {
                snake_max_iterations: 0,
                ..d()
            },
        ),
        (
            "subpixel_spacing_px",
            DetectorParams {
                subpixel_spacing_px: 0.0,
                ..d()
            },
        ),
        (
            "subpixel_search_px",
            DetectorParams {
                subpixel_search_px: 2.0,
                ..d()
            },
        ),
        (
            "subpixel_window_px",
            DetectorParams {
                subpixel_window_px: f64::NAN,
                ..d()
            },
        ),
        (
            "tukey_c",
            DetectorParams {
                tukey_c: 0.5,
                ..d()
            },
        ),
        (
            "min_contrast",
            DetectorParams {
                min_contrast: 1.5,
                ..d()
            },
        ),
        (
            "several_ratio",
            DetectorParams {
                several_ratio: -0.1,
                ..d()
            },
        ),
        (
            "hough_max_points",
            DetectorParams {
                hough_max_points: 3,
                ..d()
            },
        ),
    ];
    for (field, p) in cases {
        match DetectorConfig::new(p) {
            Err(e @ DetectError::InvalidConfig { field: f, .. }) => {
                assert_eq!(f, field);
                assert!(e.to_string().contains(field), "{e}");
            }
            other => panic!("{field}: {other:?}"),
        }
    }
}

//= spec/detector.md#coordinates
//= type=test
//# A stage that works on the image downsampled by the factor `f` MUST map downsampled pixel `i`
//# to the full-resolution coordinate `f i + (f - 1) / 2`, the centre of the block it averages.
#[test]
fn every_downsampling_factor_gives_the_same_centre() {
    let truth = Ellipse::new(250.37, 180.81, 60.0, 55.0, 0.1).unwrap();
    let img = disc(500, 360, &truth, 30.0, 200.0, 4.0);
    for f in [1, 2, 3, 4, 5, 8] {
        let cfg = DetectorConfig::new(DetectorParams {
            downsample: f,
            ..DetectorParams::default()
        })
        .unwrap();
        let d = detect::detect(&img, Method::SaliencySnakeSubpixel, &cfg).unwrap();
        assert!(centre_error(&d, &truth) < 0.02, "f={f}: {d:?}");
        let s = detect::detect(&img, Method::SaliencySnake, &cfg).unwrap();
        assert!(centre_error(&s, &truth) < 0.5, "f={f}: {s:?}");
    }
}

//= spec/detector.md#coordinates
//= type=test
//# The detector MUST report the centre of the fitted image ellipse in full-image pixels, without
//# any perspective correction.
#[test]
fn every_method_reports_the_image_ellipse_centre() {
    let truth = Ellipse::new(300.3, 200.7, 80.0, 62.0, 0.3).unwrap();
    let img = disc(640, 480, &truth, 30.0, 200.0, 4.0);
    let cfg = DetectorConfig::default();
    for (m, tol) in [
        (Method::SaliencySnakeSubpixel, 0.01),
        (Method::SaliencySnake, 0.3),
        (Method::LeastSquares, 0.1),
        (Method::Hough, 3.0),
    ] {
        let d = detect::detect(&img, m, &cfg).unwrap();
        assert_eq!(d.method, m);
        assert!(centre_error(&d, &truth) < tol, "{m}: {d:?}");
        assert!(
            (d.semi_major.0 - 80.0).abs() < 4.0 * tol.max(0.5),
            "{m}: {d:?}"
        );
        assert!(
            (d.semi_minor.0 - 62.0).abs() < 4.0 * tol.max(0.5),
            "{m}: {d:?}"
        );
        assert!(
            d.rms_px.0.is_finite() && d.inlier_fraction > 0.3,
            "{m}: {d:?}"
        );
    }
}

/// The two-step pass's test (spec/detector.md, "An edge beside a reflection") on the seeded
/// frames, at the true ellipse: it fires on ring-light frames whose reflection starts within
/// a few pixels of the rim, and on no frame of the paper's categories (which keep the
/// half-level stage and its results).
#[test]
fn the_reflection_test_fires_beside_a_reflection_and_on_no_frame_of_the_paper_categories() {
    use drillvision::detect::reflection;
    use drillvision::sim::{reference_case, Category};
    let at_truth = |cat: Category, seed: u64| {
        let r = reference_case(cat, seed).expect("simulator case");
        let t = r.holes[0].ellipse;
        let e = Ellipse::new(
            t.centre.u,
            t.centre.v,
            t.semi_major.0,
            t.semi_minor.0,
            t.angle.0,
        )
        .unwrap();
        reflection::beside_the_edge(&r.image, &e, 1.0, false)
    };
    for cat in Category::ALL {
        for seed in 100..102 {
            assert!(!at_truth(cat, seed), "{cat:?} seed {seed}");
        }
    }
    // Reflections 0.7, 1.7 and 2.6 px from the rim (seeds 104, 108, 101), partly clipped.
    for seed in [101, 104, 108] {
        assert!(
            at_truth(Category::RingLight, seed),
            "ring light seed {seed}"
        );
    }
}
