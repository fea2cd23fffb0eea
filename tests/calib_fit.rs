//! Calibration from hole centres: grid ordering, the paper's eqs. (9)-(13), the least-squares
//! estimate and its covariance, residual checks, the hand-eye matrix and the saved file.
//! (Calibration from rendered board images is in `calib_image.rs`.)

use drillvision::calib::{
    least_squares, order_grid, Board, CalibError, Calibration, CameraParameters, ImageIdentity,
    Method,
};
use drillvision::units::{Millimetres, MmPerPixel, PixelPoint, Radians};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const W: usize = 1296;
const H: usize = 966;

fn truth(alpha: f64) -> CameraParameters {
    CameraParameters {
        kx: MmPerPixel(0.0216),
        ky: MmPerPixel(0.0217),
        alpha: Radians(alpha),
        x0: Millimetres(0.35),
        y0: Millimetres(-0.25),
    }
}

/// Full-image centres of the nine holes under `p`, shuffled.
fn centres(p: &CameraParameters, board: &Board) -> Vec<PixelPoint> {
    let c = PixelPoint::image_centre(W, H);
    let mut v: Vec<PixelPoint> = board.holes.iter().map(|q| p.project(*q) + c).collect();
    v.rotate_left(4);
    v.swap(1, 7);
    v
}

fn id() -> ImageIdentity {
    ImageIdentity::of_bytes("synthetic", b"synthetic centres")
}

//= spec/calibration.md#parameters
//= type=test
//# Hole centres MUST be taken relative to the image centre ((W-1)/2, (H-1)/2) before
//# the parameters are computed.
#[test]
fn least_squares_recovers_the_parameters_exactly() {
    let b = Board::paper();
    for alpha in [-0.05, 0.0, 0.03] {
        let t = truth(alpha);
        let cal =
            Calibration::from_centres(&centres(&t, &b), W, H, &b, Method::LeastSquares, 2.0, id())
                .unwrap();
        assert!((cal.kx_mm_per_px / t.kx.value() - 1.0).abs() < 1e-12);
        assert!((cal.ky_mm_per_px / t.ky.value() - 1.0).abs() < 1e-12);
        assert!((cal.alpha_rad - alpha).abs() < 1e-12);
        assert!((cal.x0_mm - 0.35).abs() < 1e-12);
        assert!((cal.y0_mm + 0.25).abs() < 1e-12);
        assert!(cal.residual_rms_px < 1e-9);
    }
}

//= spec/calibration.md#parameters
//= type=test
//# The paper method MUST compute x0, y0 by eq. (9), alpha by eqs. (10)-(11) from holes 5 and 6,
//# and k_x, k_y as the means of the six adjacent-pair ratios of eqs. (12)-(13).
#[test]
fn paper_method_is_exact_at_zero_rotation_and_biased_as_one_over_cos_alpha() {
    let b = Board::paper();
    let t = truth(0.0);
    let cal =
        Calibration::from_centres(&centres(&t, &b), W, H, &b, Method::Paper, 2.0, id()).unwrap();
    assert!((cal.kx_mm_per_px / 0.0216 - 1.0).abs() < 1e-12);
    assert!((cal.ky_mm_per_px / 0.0217 - 1.0).abs() < 1e-12);
    assert!((cal.x0_mm - 0.35).abs() < 1e-12);
    // At alpha = 3 degrees, eq. (12) gives k / cos(alpha); alpha from eqs. (10)-(11) is still
    // exact when k_x/k_y are both scaled by the same factor (here they are not quite, so
    // compare against the closed form computed from the pixel positions).
    let a = 3f64.to_radians();
    let t = truth(a);
    let cal =
        Calibration::from_centres(&centres(&t, &b), W, H, &b, Method::Paper, 50.0, id()).unwrap();
    let rel = cal.kx_mm_per_px / 0.0216 - 1.0;
    assert!((rel - (1.0 / a.cos() - 1.0)).abs() < 1e-9, "k_x bias {rel}");
    let ls = Calibration::from_centres(&centres(&t, &b), W, H, &b, Method::LeastSquares, 2.0, id())
        .unwrap();
    assert!((ls.kx_mm_per_px / 0.0216 - 1.0).abs() < 1e-12);
}

//= spec/calibration.md#least-squares-estimate
//= type=test
//# The covariance of the estimate MUST be the unbiased residual variance RSS/(18-5) times
//# the inverse of the Gauss-Newton information matrix JᵀJ at the solution.
#[test]
fn covariance_matches_the_scatter_of_repeated_noisy_fits() {
    let b = Board::paper();
    let t = truth(0.02);
    let c = PixelPoint::image_centre(W, H);
    let exact = b.holes.map(|q| t.project(q));
    let noise = Normal::new(0.0, 0.05).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 400;
    let mut est = Vec::new();
    let mut predicted_var_kx = 0.0;
    let mut s2 = 0.0;
    for _ in 0..n {
        let uv = exact
            .map(|p| PixelPoint::new(p.u + noise.sample(&mut rng), p.v + noise.sample(&mut rng)));
        let f = least_squares(&uv, &b.holes).unwrap();
        predicted_var_kx += f.covariance[0][0] / n as f64;
        s2 += f.sigma_px * f.sigma_px / n as f64;
        est.push(f.params);
        let _ = c;
    }
    // unbiased residual variance: mean of s^2 equals sigma^2 (within 5 % for 400 fits)
    assert!((s2 / 0.0025 - 1.0).abs() < 0.05, "mean s^2 = {s2}");
    let mean_kx = est.iter().map(|p| p.kx.value()).sum::<f64>() / n as f64;
    let var_kx = est
        .iter()
        .map(|p| (p.kx.value() - mean_kx).powi(2))
        .sum::<f64>()
        / (n - 1) as f64;
    assert!(
        (mean_kx / 0.0216 - 1.0).abs() < 1e-5,
        "bias in k_x: {mean_kx}"
    );
    let ratio = var_kx / predicted_var_kx;
    assert!(
        (0.8..1.25).contains(&ratio),
        "empirical/predicted var(k_x) = {ratio}"
    );
}

//= spec/calibration.md#least-squares-estimate
//= type=test
//# The least-squares estimate MUST minimise the sum of squared pixel residuals of all nine
//# hole centres over k_x, k_y, alpha, x0 and y0 together.
#[test]
fn least_squares_is_a_minimum_of_the_pixel_residuals() {
    let b = Board::paper();
    let t = truth(0.04);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let noise = Normal::new(0.0, 0.3).unwrap();
    let uv = b.holes.map(|q| {
        let p = t.project(q);
        PixelPoint::new(p.u + noise.sample(&mut rng), p.v + noise.sample(&mut rng))
    });
    let f = least_squares(&uv, &b.holes).unwrap();
    let rss = |p: &CameraParameters| -> f64 {
        b.holes
            .iter()
            .zip(&uv)
            .map(|(q, m)| {
                let e = p.project(*q);
                (e.u - m.u).powi(2) + (e.v - m.v).powi(2)
            })
            .sum()
    };
    let best = rss(&f.params);
    let steps = [1e-7, 1e-7, 1e-5, 1e-3, 1e-3];
    for k in 0..5 {
        for sgn in [-1.0, 1.0] {
            let mut p = f.params;
            match k {
                0 => p.kx.0 += sgn * steps[0],
                1 => p.ky.0 += sgn * steps[1],
                2 => p.alpha.0 += sgn * steps[2],
                3 => p.x0.0 += sgn * steps[3],
                _ => p.y0.0 += sgn * steps[4],
            }
            assert!(
                rss(&p) >= best,
                "parameter {k} step {sgn}: {} < {best}",
                rss(&p)
            );
        }
    }
}

//= spec/calibration.md#grid-ordering
//= type=test
//# Fewer than nine centres MUST be reported as missing holes, naming the empty grid
//# positions (hole numbers 1..9) when the grid can be placed unambiguously.
#[test]
fn missing_hole_error_names_the_hole() {
    let b = Board::paper();
    let c = PixelPoint::image_centre(W, H);
    let mut v: Vec<PixelPoint> = b
        .holes
        .iter()
        .map(|q| truth(0.03).project(*q) + c)
        .collect();
    v.remove(2);
    let err = Calibration::from_centres(&v, W, H, &b, Method::LeastSquares, 2.0, id()).unwrap_err();
    assert!(
        matches!(err, CalibError::MissingHoles { ref missing, .. } if missing == &vec![3]),
        "{err}"
    );
    assert!(err.to_string().contains("[3]"));
}

//= spec/calibration.md#grid-ordering
//= type=test
//# More than one centre on a grid node, or a centre outside the 3x3 window, MUST be
//# reported as an extra hole with its pixel position.
#[test]
fn extra_hole_error_gives_its_position() {
    let b = Board::paper();
    let c = PixelPoint::image_centre(W, H);
    let mut v: Vec<PixelPoint> = b
        .holes
        .iter()
        .map(|q| truth(-0.03).project(*q) + c)
        .collect();
    let stray = PixelPoint::new(v[5].u + (v[5].u - v[4].u), v[5].v + (v[5].v - v[4].v));
    v.push(stray);
    let err = order_grid(&v).unwrap_err();
    match err {
        CalibError::ExtraHoles { found, extra_px } => {
            assert_eq!(found, 10);
            assert_eq!(extra_px.len(), 1);
        }
        other => panic!("{other}"),
    }
}

//= spec/calibration.md#grid-ordering
//= type=test
//# A detected centre farther than 0.3 of a grid step from every grid node MUST be
//# reported as off the grid, with its pixel position.
#[test]
fn off_grid_hole_is_reported() {
    let b = Board::paper();
    let c = PixelPoint::image_centre(W, H);
    let mut v: Vec<PixelPoint> = b.holes.iter().map(|q| truth(0.0).project(*q) + c).collect();
    v[7].u += 0.45 * 324.0;
    let err = order_grid(&v).unwrap_err();
    assert!(matches!(err, CalibError::OffGrid { .. }), "{err}");
}

//= spec/calibration.md#residuals
//= type=test
//# A hole whose residual exceeds the residual limit MUST make the calibration fail with
//# an error naming the hole and its residual.
#[test]
fn misplaced_hole_is_named() {
    let b = Board::paper();
    let c = PixelPoint::image_centre(W, H);
    let mut v: Vec<PixelPoint> = b
        .holes
        .iter()
        .map(|q| truth(0.01).project(*q) + c)
        .collect();
    v[8].v += 15.0; // 0.3 mm: a damaged hole or a wrong as-built entry
    let err = Calibration::from_centres(&v, W, H, &b, Method::LeastSquares, 2.0, id()).unwrap_err();
    assert!(
        matches!(err, CalibError::Misplaced { hole: 9, .. }),
        "{err}"
    );
}

//= spec/calibration.md#hand-eye
//= type=test
//# The hand-eye matrix MUST be T_D_T of eq. (8), the pose of the camera TCP in the drill
//# TCP frame, equal to eq. (6) times the inverse of eq. (7).
#[test]
fn hand_eye_maps_board_holes_to_their_drill_tcp_positions() {
    let b = Board::paper();
    let t = truth(0.04);
    let cal =
        Calibration::from_centres(&centres(&t, &b), W, H, &b, Method::LeastSquares, 2.0, id())
            .unwrap();
    let c = PixelPoint::image_centre(W, H);
    for (i, q) in b.holes.iter().enumerate() {
        // The hole seen at the camera TCP, mapped to D, must be at (X, Y - L) (eq. 6).
        let at_tcp = cal.pixel_to_tcp(t.project(*q) + c);
        let d = cal.tcp_to_drill(at_tcp);
        assert!((d.x - q.x).abs() < 1e-9, "hole {}", i + 1);
        assert!((d.y - (q.y - 60.0)).abs() < 1e-9, "hole {}", i + 1);
    }
}

//= spec/calibration.md#calibration-file
//= type=test
//# The calibration file MUST be written atomically (temporary file in the same folder,
//# then rename), so that it is either complete or absent.
//= spec/calibration.md#calibration-file
//= type=test
//# The calibration file MUST record the board, the SHA-256 of the board image and the
//# software version.
#[test]
fn calibration_file_round_trips_and_records_its_origin() {
    let b = Board::paper();
    let cal = Calibration::from_centres(
        &centres(&truth(0.01), &b),
        W,
        H,
        &b,
        Method::LeastSquares,
        2.0,
        id(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("calibration.json");
    cal.save(&path).unwrap();
    let back = Calibration::load(&path).unwrap();
    // serde_json parses to within an ulp (no `float_roundtrip` feature), so compare numerically.
    for (a, c) in [
        (back.kx_mm_per_px, cal.kx_mm_per_px),
        (back.ky_mm_per_px, cal.ky_mm_per_px),
        (back.x0_mm, cal.x0_mm),
        (back.y0_mm, cal.y0_mm),
        (back.alpha_rad, cal.alpha_rad),
        (back.hand_eye[1][3], cal.hand_eye[1][3]),
    ] {
        assert!((a - c).abs() <= 1e-15 * c.abs().max(1.0), "{a} vs {c}");
    }
    assert_eq!(back.method, cal.method);
    assert_eq!(back.holes.len(), 9);
    assert_eq!(back.board, b);
    assert_eq!(back.image.sha256.len(), 64);
    assert!(back.software_version.starts_with("drillvision "));
    let entries: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(entries.len(), 1);
    // A damaged file is an error that names the file.
    std::fs::write(&path, "{\"format\": \"drillvision-calibration/1\", \"kx_mm").unwrap();
    let err = Calibration::load(&path).unwrap_err().to_string();
    assert!(err.contains("calibration.json"), "{err}");
}

#[test]
fn least_squares_agrees_with_the_equation_modules_fit() {
    use drillvision::equations::{board_fit::fit_board, BoardHoleCentres, BoardPitch};
    let b = Board::paper();
    let t = truth(0.035);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let noise = Normal::new(0.0, 0.2).unwrap();
    let uv = b.holes.map(|q| {
        let p = t.project(q);
        PixelPoint::new(p.u + noise.sample(&mut rng), p.v + noise.sample(&mut rng))
    });
    let mine = least_squares(&uv, &b.holes).unwrap();
    let theirs = fit_board(&BoardHoleCentres::new(uv).unwrap(), &BoardPitch::PAPER).unwrap();
    let p = theirs.parameters;
    assert!((mine.params.kx.value() / p.kx.value() - 1.0).abs() < 1e-9);
    assert!((mine.params.ky.value() / p.ky.value() - 1.0).abs() < 1e-9);
    assert!((mine.params.alpha.value() - p.alpha.value()).abs() < 1e-9);
    assert!((mine.params.x0.value() - p.x0.value()).abs() < 1e-9);
    assert!((mine.params.y0.value() - p.y0.value()).abs() < 1e-9);
    for r in 0..5 {
        for c in 0..5 {
            let (a, b) = (mine.covariance[r][c], theirs.covariance[r][c]);
            // relative to the scale of the entry, sqrt(var_r var_c)
            let scale = (mine.covariance[r][r] * mine.covariance[c][c]).sqrt();
            assert!((a - b).abs() <= 1e-6 * scale, "cov[{r}][{c}] {a} vs {b}");
        }
    }
}

/// The calibration file format as other programs read it (fixed inputs; the creation time is
/// set to a constant for the snapshot).
#[test]
fn calibration_json_snapshot() {
    let b = Board::paper();
    let c = PixelPoint::image_centre(W, H);
    // exact centres rounded to 1/1000 px so the snapshot does not depend on the last ulp
    let v: Vec<PixelPoint> = b
        .holes
        .iter()
        .map(|q| {
            let p = truth(0.02).project(*q) + c;
            PixelPoint::new(
                (p.u * 1000.0).round() / 1000.0,
                (p.v * 1000.0).round() / 1000.0,
            )
        })
        .collect();
    let mut cal = Calibration::from_centres(&v, W, H, &b, Method::Paper, 2.0, id()).unwrap();
    cal.created_utc = "2026-12-13T00:00:00Z".into();
    cal.software_version = "drillvision (snapshot)".into();
    // Round to 9 significant digits so platform libm differences cannot change the text.
    let mut json: serde_json::Value = serde_json::to_value(&cal).unwrap();
    fn round(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) => {
                if let Some(f) = n.as_f64() {
                    if f.fract() != 0.0 {
                        let r: f64 = format!("{f:.9e}").parse().unwrap();
                        *v = serde_json::json!(r);
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(round),
            serde_json::Value::Object(o) => o.values_mut().for_each(round),
            _ => {}
        }
    }
    round(&mut json);
    insta::assert_json_snapshot!(json);
}
