//! Bad inputs each give their own error, never a panic: truncated file, zero-size image,
//! all black, all white, no hole, two holes, hole on the border, bad region.

mod detect_common;

use detect_common::{centre_error, disc, discs};
use drillvision::detect::{self, DetectError, DetectorConfig, Ellipse, Method, Polarity, Region};
use drillvision::image::{BitDepth, GreyImage, ImageError};

fn cfg() -> DetectorConfig {
    DetectorConfig::default()
}

#[test]
fn truncated_file_and_zero_size_are_image_errors() {
    let img = GreyImage::filled(16, 16, BitDepth::Eight, 9).unwrap();
    let png = img.encode_png().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cut.png");
    std::fs::write(&path, &png[..png.len() / 2]).unwrap();
    assert!(matches!(
        GreyImage::load(&path),
        Err(ImageError::Decode { .. })
    ));
    assert!(matches!(
        GreyImage::new(0, 0, BitDepth::Eight, vec![]),
        Err(ImageError::ZeroSize { .. })
    ));
}

//= spec/detector.md#failures
//= type=test
//# An image whose grey levels span less than `min_contrast` of full scale MUST be rejected as
//# empty, and one whose pixels are all at full scale as saturated.
#[test]
fn black_blank_and_white_images_are_rejected() {
    for m in Method::ALL {
        let black = GreyImage::filled(200, 100, BitDepth::Eight, 0).unwrap();
        assert!(matches!(
            detect::detect(&black, m, &cfg()),
            Err(DetectError::EmptyImage { min: 0, max: 0 })
        ));
        let grey = GreyImage::filled(200, 100, BitDepth::Sixteen, 30_000).unwrap();
        assert!(matches!(
            detect::detect(&grey, m, &cfg()),
            Err(DetectError::EmptyImage { .. })
        ));
        let white = GreyImage::filled(200, 100, BitDepth::Eight, 255).unwrap();
        let e = detect::detect(&white, m, &cfg()).unwrap_err();
        assert!(matches!(e, DetectError::Saturated { max: 255, .. }), "{e}");
        assert!(e.to_string().contains("saturated"));
    }
    let black = GreyImage::filled(200, 100, BitDepth::Eight, 0).unwrap();
    assert!(matches!(
        detect::find_hole_regions(&black, &cfg()),
        Err(DetectError::EmptyImage { .. })
    ));
}

//= spec/detector.md#failures
//= type=test
//# An image with no salient region of at least `min_radius_px` MUST be reported as having no
//# hole.
#[test]
fn surface_without_hole_is_no_hole() {
    // A smooth ramp (light falloff) with noise, no hole.
    let (w, h) = (320, 240);
    let data: Vec<u16> = (0..w * h)
        .map(|i| {
            let (u, v) = ((i % w) as f64, (i / w) as f64);
            (150.0 + 30.0 * (u / w as f64) + 10.0 * (v / h as f64) + ((i * 7919) % 5) as f64) as u16
        })
        .collect();
    let img = GreyImage::new(w, h, BitDepth::Eight, data).unwrap();
    let e = detect::detect(&img, Method::SaliencySnakeSubpixel, &cfg()).unwrap_err();
    assert!(matches!(e, DetectError::NoHole { .. }), "{e}");
    // A dot smaller than min_radius_px is no hole either.
    let dot = disc(
        320,
        240,
        &Ellipse::new(100.0, 100.0, 3.0, 3.0, 0.0).unwrap(),
        20.0,
        200.0,
        2.0,
    );
    let e = detect::detect(&dot, Method::SaliencySnake, &cfg()).unwrap_err();
    assert!(matches!(e, DetectError::NoHole { .. }), "{e}");
    assert!(detect::find_hole_regions(&dot, &cfg()).unwrap().is_empty());
}

//= spec/detector.md#failures
//= type=test
//# When a second hole-like region of at least `several_ratio` of the largest one's area is
//# present, `detect` MUST fail with "several candidates".
#[test]
fn two_holes_are_several_candidates() {
    let a = Ellipse::new(150.0, 150.0, 50.0, 50.0, 0.0).unwrap();
    let b = Ellipse::new(450.0, 160.0, 45.0, 40.0, 0.3).unwrap();
    let img = discs(640, 320, &[a, b], 30.0, 200.0, 4.0);
    for m in [Method::SaliencySnake, Method::SaliencySnakeSubpixel] {
        let e = detect::detect(&img, m, &cfg()).unwrap_err();
        let DetectError::SeveralCandidates { count, candidates } = &e else {
            panic!("{m}: {e}");
        };
        assert_eq!(*count, 2, "{m}");
        // The message lists both, each with its centre and why it was kept.
        let text = e.to_string();
        assert!(
            text.contains("[1] centre (149.") && text.contains("[2] centre (449."),
            "{text}"
        );
        assert_eq!(text.matches("kept (").count(), 2, "{text}");
        assert!(candidates.iter().all(|c| c.polarity == Polarity::Dark));
    }
    // A small dust blob beside the hole is not a second candidate.
    let dust = Ellipse::new(450.0, 160.0, 12.0, 10.0, 0.3).unwrap();
    let img = discs(640, 320, &[a, dust], 30.0, 200.0, 4.0);
    let d = detect::detect(&img, Method::SaliencySnakeSubpixel, &cfg()).unwrap();
    assert!(centre_error(&d, &a) < 0.05, "{d:?}");
}

//= spec/detector.md#failures
//= type=test
//# A hole whose fitted ellipse reaches the border of the image or region MUST be reported as cut
//# by the border, not fitted.
#[test]
fn hole_on_the_border_is_cut_by_border() {
    for (cu, cv) in [(30.0, 150.0), (300.0, 5.0), (620.0, 160.0), (320.0, 300.0)] {
        let e = Ellipse::new(cu, cv, 50.0, 50.0, 0.0).unwrap();
        let img = disc(640, 320, &e, 30.0, 200.0, 4.0);
        for m in Method::ALL {
            let err = detect::detect(&img, m, &cfg()).unwrap_err();
            assert!(
                matches!(err, DetectError::CutByBorder { .. }),
                "{m} at {cu},{cv}: {err}"
            );
        }
    }
    // Inside the image but cut by a region of interest.
    let e = Ellipse::new(300.0, 160.0, 50.0, 50.0, 0.0).unwrap();
    let img = disc(640, 320, &e, 30.0, 200.0, 4.0);
    let region = Region {
        u0: 280,
        v0: 60,
        width: 200,
        height: 200,
    };
    let err =
        detect::detect_in_region(&img, region, Method::SaliencySnakeSubpixel, &cfg()).unwrap_err();
    assert!(matches!(err, DetectError::CutByBorder { .. }), "{err}");
}

#[test]
fn bad_regions_are_errors() {
    let e = Ellipse::new(300.0, 160.0, 50.0, 50.0, 0.0).unwrap();
    let img = disc(640, 320, &e, 30.0, 200.0, 4.0);
    for region in [
        Region {
            u0: 0,
            v0: 0,
            width: 0,
            height: 10,
        },
        Region {
            u0: 600,
            v0: 0,
            width: 100,
            height: 10,
        },
        Region {
            u0: usize::MAX,
            v0: 0,
            width: 2,
            height: 10,
        },
    ] {
        let err =
            detect::detect_in_region(&img, region, Method::SaliencySnake, &cfg()).unwrap_err();
        assert!(matches!(err, DetectError::BadRegion { .. }), "{err}");
    }
}

//= spec/detector.md#api
//= type=test
//# `detect_in_region` MUST report its result in full-image pixel coordinates.
//= spec/detector.md#api
//= type=test
//# `find_hole_regions` MUST return one region per hole-like salient blob that does not touch the
//# image border.
#[test]
fn board_of_nine_holes_through_regions() {
    let mut holes = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            let (cu, cv) = (
                160.3 + 200.0 * i as f64 + 3.0 * j as f64,
                120.7 + 180.0 * j as f64 - 3.0 * i as f64,
            );
            holes.push(Ellipse::new(cu, cv, 40.0, 38.0, 0.2).unwrap());
        }
    }
    // And one hole cut by the border, which must not be a region.
    let mut all = holes.clone();
    all.push(Ellipse::new(5.0, 300.0, 40.0, 40.0, 0.0).unwrap());
    let img = discs(720, 600, &all, 30.0, 200.0, 4.0);
    let regions = detect::find_hole_regions(&img, &cfg()).unwrap();
    assert_eq!(regions.len(), 9, "{regions:?}");
    for (c, truth) in regions.iter().zip(&holes) {
        // Raster order: row by row, left to right.
        assert!(
            c.approx_center
                .distance(drillvision::units::PixelPoint::new(truth.cu, truth.cv))
                .0
                < 4.0
        );
        let d = detect::detect_in_region(&img, c.region, Method::SaliencySnakeSubpixel, &cfg())
            .unwrap();
        assert!(centre_error(&d, truth) < 0.02, "{d:?} vs {truth:?}");
    }
    // The whole board is several candidates for `detect`.
    assert!(matches!(
        detect::detect(&img, Method::SaliencySnake, &cfg()),
        Err(DetectError::SeveralCandidates { .. })
    ));
}

/// A dark and a bright disc on a mid-grey surface, and a smaller dark one: the selection by
/// polarity, radius and position picks each in turn, and says why it left the others.
//= spec/detector.md#choosing-the-hole
//= type=test
//# A candidate MUST be rejected when its polarity is not the configured one (dark by
//# default), when its semi-major axis lies outside the configured radius range, when its
//# axis ratio is below `min_axis_ratio`, or when its centre is farther than `near_radius_px`
//# from `near_px` (the image centre by default).
//= spec/detector.md#choosing-the-hole
//= type=test
//# When no candidate or more than one passes, the error MUST list every salient blob with its
//# centre, semi-axes, polarity and the test it failed or that it was kept.
//= spec/detector.md#choosing-the-hole
//= type=test
//# When a salient region holds both pixels darker than the reference level by more than
//# half the saliency threshold's deviation and pixels brighter by as much, the dark and
//# the bright salient pixels MUST be taken as separate regions.
#[test]
fn the_hole_is_chosen_by_polarity_radius_and_position() {
    use drillvision::detect::{DetectorParams, Verdict};
    let (w, h) = (800, 400);
    let dark = Ellipse::new(150.3, 200.6, 60.0, 58.0, 0.0).unwrap();
    let small = Ellipse::new(640.2, 210.4, 40.0, 40.0, 0.0).unwrap();
    // Surface 120, dark holes 20, the bright disc 220.
    let base = discs(w, h, &[dark, small], 20.0, 120.0, 2.0);
    let mut data = base.pixels().to_vec();
    for v in 0..h {
        for u in 0..w {
            let (du, dv) = (u as f64 - 400.0, v as f64 - 200.0);
            if du * du + dv * dv < 55.0 * 55.0 {
                data[v * w + u] = 220;
            }
        }
    }
    let img = GreyImage::new(w, h, BitDepth::Eight, data).unwrap();
    let with = |p: DetectorParams| DetectorConfig::new(p).unwrap();
    let m = Method::SaliencySnakeSubpixel;
    // Default (dark): the two dark discs are kept, the bright one rejected by polarity.
    let e = detect::detect(&img, m, &cfg()).unwrap_err();
    let DetectError::SeveralCandidates { count, candidates } = &e else {
        panic!("{e}")
    };
    assert_eq!(*count, 2, "{e}");
    let bright_c = candidates
        .iter()
        .find(|c| (c.center.u - 400.0).abs() < 4.0)
        .expect("the bright disc is listed");
    assert_eq!(bright_c.polarity, Polarity::Bright);
    assert_eq!(bright_c.verdict, Verdict::WrongPolarity);
    assert!(e.to_string().contains("bright: rejected: polarity"), "{e}");
    // The radius range picks the large dark disc, then the small one.
    let d = detect::detect(
        &img,
        m,
        &with(DetectorParams {
            radius_range_px: Some([50.0, 70.0]),
            ..Default::default()
        }),
    )
    .unwrap();
    assert!(centre_error(&d, &dark) < 0.05, "{d:?}");
    let d = detect::detect(
        &img,
        m,
        &with(DetectorParams {
            radius_range_px: Some([30.0, 45.0]),
            ..Default::default()
        }),
    )
    .unwrap();
    assert!(centre_error(&d, &small) < 0.05, "{d:?}");
    // Bright polarity: the bright disc.
    let d = detect::detect(
        &img,
        m,
        &with(DetectorParams {
            polarity: Polarity::Bright,
            ..Default::default()
        }),
    )
    .unwrap();
    assert!(
        (d.center.u - 400.0).abs() < 0.3 && (d.center.v - 200.0).abs() < 0.3,
        "{d:?}"
    );
    // Nearness to a position.
    let d = detect::detect(
        &img,
        m,
        &with(DetectorParams {
            near_px: Some([620.0, 200.0]),
            near_radius_px: Some(60.0),
            ..Default::default()
        }),
    )
    .unwrap();
    assert!(centre_error(&d, &small) < 0.05, "{d:?}");
    // Nothing passes: every blob listed with the test it failed.
    let e = detect::detect(
        &img,
        m,
        &with(DetectorParams {
            radius_range_px: Some([80.0, 90.0]),
            ..Default::default()
        }),
    )
    .unwrap_err();
    let DetectError::NoHole { candidates, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(candidates.len(), 3, "{e}");
    assert_eq!(
        candidates
            .iter()
            .filter(|c| matches!(c.verdict, Verdict::RadiusOutOfRange { .. }))
            .count(),
        2,
        "{e}"
    );
    assert!(e.to_string().contains("outside 80.0..90.0 px"), "{e}");
    // Too elongated for the allowed tilt.
    let e = detect::detect(
        &img,
        m,
        &with(DetectorParams {
            min_axis_ratio: 0.995,
            radius_range_px: Some([50.0, 70.0]),
            ..Default::default()
        }),
    )
    .unwrap_err();
    assert!(e.to_string().contains("axis ratio 0.9"), "{e}");
    // The expected radius from a diameter and k.
    let [lo, hi] = DetectorParams::expected_radius(5.0, 0.02, 0.025, 0.1, 0.0);
    assert!(
        (lo - 90.0).abs() < 1e-9 && (hi - 137.5).abs() < 1e-9,
        "{lo} {hi}"
    );
}
