//! Bad inputs each give their own error, never a panic: truncated file, zero-size image,
//! all black, all white, no hole, two holes, hole on the border, bad region.

mod detect_common;

use detect_common::{centre_error, disc, discs};
use drillvision::detect::{self, DetectError, DetectorConfig, Ellipse, Method, Region};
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
        assert_eq!(e, DetectError::SeveralCandidates { count: 2 }, "{m}");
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
