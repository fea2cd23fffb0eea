//! The simulator's ground truth is exact: rendered images agree with the truth they report
//! (spec/sim.md). Reference values: geometry by construction; tolerances stated per test.

use drillvision::image::BitDepth;
use drillvision::pose::{Pose, SpacePoint};
use drillvision::sim::{
    render_board, render_ellipses, render_reference_hole, render_scene, BoardSpec, CameraModel,
    Category, DisturbanceConfig, Disturbances, Dust, HoleSpec, ImagingConfig, NoiseConfig,
    SceneSpec, SimError, TrueEllipse, Visibility, WorkpieceHole,
};
use drillvision::units::{Millimetres, MmPerPixel, PixelPoint, Pixels, PlanePoint, Radians};
use proptest::prelude::*;

/// Darkness-weighted centroid and darkness sum (in units of full-contrast pixels) over a
/// window; `bright` and `dark` are the uniform surface and hole values.
fn dark_moments(
    img: &drillvision::image::GreyImage,
    win: (usize, usize, usize, usize),
    bright: f64,
    dark: f64,
) -> (f64, f64, f64) {
    let (u0, u1, v0, v1) = win;
    let (mut s, mut su, mut sv) = (0.0, 0.0, 0.0);
    for v in v0..v1 {
        for u in u0..u1 {
            let x = f64::from(img.get(u, v).unwrap());
            let d = (bright - x) / (bright - dark);
            s += d;
            su += d * u as f64;
            sv += d * v as f64;
        }
    }
    (su / s, sv / s, s)
}

fn window(e: &TrueEllipse, pad: f64, w: usize, h: usize) -> (usize, usize, usize, usize) {
    let (hu, hv) = e.half_extents();
    let c = e.centre;
    (
        (c.u - hu - pad).floor().max(0.0) as usize,
        ((c.u + hu + pad).ceil() as usize).min(w),
        (c.v - hv - pad).floor().max(0.0) as usize,
        ((c.v + hv + pad).ceil() as usize).min(h),
    )
}

fn levels(img: &ImagingConfig) -> (f64, f64) {
    let max = f64::from(img.bit_depth.max_value());
    (
        img.surface_level * img.exposure * max,
        img.hole_level * img.exposure * max,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    //= spec/sim.md#imaging
    //= type=test
    //# Edges MUST be anti-aliased by area coverage: every pixel that an edge may touch is
    //# the mean of `supersampling`^2 stratified samples of the scene.

    //= spec/sim.md#geometry
    //= type=test
    //# The rendered dark area of a hole MUST have its centroid at the truth ellipse centre
    //# and its area equal to pi a b of the truth ellipse.
    #[test]
    fn rendered_dark_area_has_the_truth_centroid_and_area(
        cu in 90.0f64..150.0, cv in 80.0f64..120.0,
        a in 20.0f64..55.0, ratio in 0.6f64..1.0, angle in 0.0f64..3.2,
    ) {
        let img = ImagingConfig::ideal(240, 200, BitDepth::Sixteen);
        let e = TrueEllipse::new(PixelPoint::new(cu, cv), Pixels(a), Pixels(a * ratio), Radians(angle)).unwrap();
        let r = render_ellipses(&[e], &Disturbances::none(), &img, 1).unwrap();
        let (bright, dark) = levels(&img);
        let (u, v, s) = dark_moments(&r.image, window(&e, 3.0, 240, 200), bright, dark);
        // Tolerances: 16x16 stratified coverage errs by < 1/256 per edge pixel and the errors
        // largely cancel around the edge; 16-bit rounding adds < 1e-5 per pixel.
        prop_assert!((u - cu).abs() < 2e-3 && (v - cv).abs() < 2e-3, "centroid ({u}, {v}) vs ({cu}, {cv})");
        prop_assert!((s / e.area() - 1.0).abs() < 1e-3, "area {s} vs {}", e.area());
    }
}

//= spec/sim.md#imaging
//= type=test
//# The optics blur MUST be a normalised, symmetric Gaussian, so it moves neither edges nor
//# centres.
#[test]
fn blurred_edge_crosses_the_half_level_at_the_true_edge() {
    let mut img = ImagingConfig::ideal(200, 160, BitDepth::Sixteen);
    img.blur_sigma_px = 1.5;
    let (cu, cv, r) = (100.3, 80.0, 50.0);
    let e = TrueEllipse::circle(PixelPoint::new(cu, cv), Pixels(r)).unwrap();
    let rend = render_ellipses(&[e], &Disturbances::none(), &img, 3).unwrap();
    let (bright, dark) = levels(&img);
    let half = 0.5 * (bright + dark);
    let row = rend.image.row(80);
    let crossing = |range: std::ops::Range<usize>| {
        for u in range {
            let (a, b) = (f64::from(row[u]), f64::from(row[u + 1]));
            if (a - half) * (b - half) <= 0.0 && a != b {
                return u as f64 + (a - half) / (a - b);
            }
        }
        panic!("no crossing");
    };
    let left = crossing(40..70);
    let right = crossing(130..160);
    // The 50 % contour of a blurred disc moves inwards by ~sigma^2 / (2 r) = 0.0225 px.
    assert!((left - (cu - r)).abs() < 0.05, "left edge {left}");
    assert!((right - (cu + r)).abs() < 0.05, "right edge {right}");
    // Linear interpolation between pixels errs by up to ~0.02 px depending on the edge's
    // sub-pixel phase (mirrored on the two sides), so the mid-point is checked to 0.03 px.
    assert!(
        (0.5 * (left + right) - cu).abs() < 0.03,
        "centre {}",
        0.5 * (left + right)
    );
}

//= spec/sim.md#determinism
//= type=test
//# The same inputs and seed MUST give the same image bit for bit.
#[test]
fn same_seed_gives_the_same_image_bit_for_bit() {
    let a = drillvision::sim::reference_case(Category::Dust, 7).unwrap();
    let b = drillvision::sim::reference_case(Category::Dust, 7).unwrap();
    assert_eq!(a.image, b.image);
    assert_eq!(a.holes, b.holes);
    assert_eq!(a.disturbances, b.disturbances);
    let c = drillvision::sim::reference_case(Category::Dust, 8).unwrap();
    assert_ne!(a.image, c.image);
}

//= spec/sim.md#imaging
//= type=test
//# Pixel values MUST be rounded to integers and clipped to `[0, full scale]` of the
//# bit depth, so over-exposure saturates at full scale.
#[test]
fn over_exposure_saturates_and_under_exposure_stays_dark() {
    let over = drillvision::sim::reference_case(Category::OverExposed, 2).unwrap();
    let px = over.image.pixels();
    let sat = px.iter().filter(|&&v| v == 255).count() as f64 / px.len() as f64;
    assert!(sat > 0.5, "only {sat} saturated");
    let under = drillvision::sim::reference_case(Category::UnderExposed, 2).unwrap();
    let max = *under.image.pixels().iter().max().unwrap();
    assert!(max < 90, "under-exposed maximum {max}");
    assert!(max > 30, "under-exposed maximum {max}");
}

#[test]
fn sixteen_bit_images_use_the_sixteen_bit_range() {
    let mut img = ImagingConfig {
        width: 300,
        height: 200,
        ..ImagingConfig::default()
    };
    img.bit_depth = BitDepth::Sixteen;
    img.exposure = 1.5;
    let hole = HoleSpec::new(
        Millimetres(3.0),
        PixelPoint::new(150.0, 100.0),
        MmPerPixel(0.0216),
        MmPerPixel(0.0218),
    )
    .unwrap();
    let r = render_reference_hole(&hole, &DisturbanceConfig::default(), &img, 5).unwrap();
    assert_eq!(r.image.bit_depth(), BitDepth::Sixteen);
    let px = r.image.pixels();
    assert!(px.contains(&u16::MAX), "no clipping at 65535");
    let distinct: std::collections::BTreeSet<u16> = px.iter().copied().collect();
    assert!(
        distinct.len() > 2000,
        "only {} distinct values",
        distinct.len()
    );
}

#[test]
fn shot_noise_has_the_configured_size() {
    let mut img = ImagingConfig::ideal(200, 200, BitDepth::Eight);
    img.noise = NoiseConfig {
        full_well_electrons: Some(10_000.0),
        read_noise_dn: 0.0,
    };
    let r = render_ellipses(&[], &Disturbances::none(), &img, 9).unwrap();
    let px = r.image.pixels();
    let n = px.len() as f64;
    let mean = px.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = px
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    // sigma = sqrt(0.78 * 1e4) e- * 255 / 1e4 = 2.25 DN; rounding adds 1/12 DN^2.
    let expected = (0.78f64 * 1e4).sqrt() * 255.0 / 1e4;
    assert!((mean - 0.78 * 255.0).abs() < 0.05, "mean {mean}");
    assert!(
        ((var - 1.0 / 12.0).sqrt() / expected - 1.0).abs() < 0.05,
        "sigma {} vs {expected}",
        var.sqrt()
    );
}

//= spec/sim.md#board
//= type=test
//# The board truth MUST give, for holes 1..9, the exact image centres of equation (7) under
//# weak perspective: `u = (W-1)/2 + (x0 + cos(alpha) X - sin(alpha) Y) / k_x` and
//# `v = (H-1)/2 + (y0 + sin(alpha) X + cos(alpha) Y) / k_y`.
#[test]
fn board_truth_is_eq7_and_matches_the_rendered_holes() {
    let board = BoardSpec {
        alpha: Radians::from_degrees(3.0),
        offset: PlanePoint::new(0.4, -0.25),
        ..BoardSpec::default()
    };
    let img = ImagingConfig::ideal(1296, 966, BitDepth::Sixteen);
    let r = render_board(&board, &img, 11).unwrap();
    assert_eq!(r.holes.len(), 9);
    let (s, c) = board.alpha.0.sin_cos();
    let (kx, ky) = (board.k_x.0, board.k_y.0);
    for (k, h) in r.holes.iter().enumerate() {
        assert_eq!(h.id, k + 1);
        assert_eq!(h.visibility, Visibility::Full);
        let (x, y) = (((k % 3) as f64 - 1.0) * 7.0, ((k / 3) as f64 - 1.0) * 7.0);
        assert_eq!(h.plane_centre, Some(PlanePoint::new(x, y)));
        let u = 647.5 + (0.4 + c * x - s * y) / kx;
        let v = 482.5 + (-0.25 + s * x + c * y) / ky;
        assert!((h.ellipse.centre.u - u).abs() < 1e-9 && (h.ellipse.centre.v - v).abs() < 1e-9);
        // A circle under k_x != k_y images to an axis-aligned ellipse 2.5/k_x by 2.5/k_y.
        assert!((h.ellipse.semi_major.0 - 2.5 / kx).abs() < 1e-9);
        assert!((h.ellipse.semi_minor.0 - 2.5 / ky).abs() < 1e-9);
        let (bright, dark) = levels(&img);
        let (mu, mv, _) = dark_moments(&r.image, window(&h.ellipse, 3.0, 1296, 966), bright, dark);
        assert!(
            (mu - u).abs() < 2e-3 && (mv - v).abs() < 2e-3,
            "hole {} centroid ({mu}, {mv}) vs ({u}, {v})",
            k + 1
        );
    }
    // Eq. (9)-(11) read back from the truth.
    let p5 = r.holes[4].ellipse.centre;
    let p6 = r.holes[5].ellipse.centre;
    assert!((kx * (p5.u - 647.5) - 0.4).abs() < 1e-9);
    assert!((ky * (p5.v - 482.5) + 0.25).abs() < 1e-9);
    let (dx, dy) = (kx * (p6.u - p5.u), ky * (p6.v - p5.v));
    assert!((dx / dx.hypot(dy) - c).abs() < 1e-12 && (dy / dx.hypot(dy) - s).abs() < 1e-12);
}

//= spec/sim.md#scene
//= type=test
//# Holes whose ellipse does not reach into the image MUST be reported as outside the view
//# and MUST NOT change any pixel.
#[test]
fn scene_shows_the_holes_in_view_and_reports_the_others_outside() {
    let holes = vec![
        WorkpieceHole {
            id: 10,
            centre: PlanePoint::new(100.0, 50.0),
            diameter: Millimetres(5.0),
        },
        WorkpieceHole {
            id: 11,
            centre: PlanePoint::new(140.0, 50.0),
            diameter: Millimetres(5.0),
        },
        WorkpieceHole {
            id: 12,
            centre: PlanePoint::new(114.0, 50.0),
            diameter: Millimetres(5.0),
        },
    ];
    // The camera TCP 1.5 mm right of and 0.5 mm below hole 10, turned by 0.02 rad.
    let t_w_t = Pose::from_rotation_vector(
        [Radians(0.0), Radians(0.0), Radians(0.02)],
        SpacePoint::new(101.5, 50.5, 0.0),
    );
    let scene = SceneSpec {
        t_workpiece_tcp: t_w_t,
        holes,
        camera: CameraModel {
            k_x: MmPerPixel(0.0216),
            k_y: MmPerPixel(0.0218),
        },
    };
    let img = ImagingConfig::ideal(1296, 966, BitDepth::Eight);
    let r = render_scene(&scene, &DisturbanceConfig::default(), &img, 4).unwrap();
    let vis: Vec<_> = r.holes.iter().map(|h| (h.id, h.visibility)).collect();
    assert_eq!(
        vis,
        vec![
            (10, Visibility::Full),
            (11, Visibility::Outside),
            (12, Visibility::Partial)
        ]
    );
    // Hole 10 relative to the TCP: R(-0.02) (-1.5, -0.5).
    let (s, c) = 0.02f64.sin_cos();
    let (x, y) = (c * -1.5 + s * -0.5, -s * -1.5 + c * -0.5);
    let e = r.holes[0].ellipse;
    assert!((e.centre.u - (647.5 + x / 0.0216)).abs() < 1e-9);
    assert!((e.centre.v - (482.5 + y / 0.0218)).abs() < 1e-9);
    // Without hole 11 the image is the same.
    let mut scene2 = scene.clone();
    scene2.holes.remove(1);
    let r2 = render_scene(&scene2, &DisturbanceConfig::default(), &img, 4).unwrap();
    assert_eq!(r.image, r2.image);
}

//= spec/sim.md#geometry
//= type=test
//# The truth ellipse of a hole MUST be the exact weak-perspective image of its edge
//# circle, and its centre MUST be the image of the hole centre.
#[test]
fn tilt_shortens_the_axis_across_the_tilt_axis_by_cos_tilt() {
    let k = MmPerPixel(0.02);
    let hole = HoleSpec {
        diameter: Millimetres(5.0),
        centre: PixelPoint::new(600.25, 470.75),
        tilt: Radians(0.3),
        tilt_axis: Radians(0.5),
        k_x: k,
        k_y: k,
    };
    let e = hole.ellipse().unwrap();
    assert!((e.semi_major.0 - 125.0).abs() < 1e-9);
    assert!((e.semi_minor.0 - 125.0 * 0.3f64.cos()).abs() < 1e-9);
    assert!((e.angle.0 - 0.5).abs() < 1e-9);
    assert_eq!(e.centre, hole.centre);
}

//= spec/sim.md#disturbances
//= type=test
//# Every generated burr, fibre and blob MUST cross the edge of its hole.
#[test]
fn generated_disturbances_cross_the_edge() {
    let e = TrueEllipse::new(
        PixelPoint::new(640.0, 480.0),
        Pixels(120.0),
        Pixels(110.0),
        Radians(0.3),
    )
    .unwrap();
    let cfg = DisturbanceConfig {
        burr_count: 6,
        fibre_count: 4,
        blob_count: 4,
        ..DisturbanceConfig::default()
    };
    let d = Disturbances::generate(&cfg, &e, 0, 21).unwrap();
    assert_eq!((d.burrs.len(), d.dust.len()), (6, 8));
    for b in &d.burrs {
        let t = b.triangle(&e);
        assert!(
            e.normalised_radius(t[2].u, t[2].v) < 1.0,
            "burr apex inside"
        );
        assert!(
            e.normalised_radius(t[0].u, t[0].v) > 1.0 && e.normalised_radius(t[1].u, t[1].v) > 1.0
        );
    }
    for dust in &d.dust {
        let (inside, outside) = match dust {
            Dust::Fibre(f) => (
                f.points.iter().any(|p| e.contains(p.u, p.v)),
                f.points.iter().any(|p| !e.contains(p.u, p.v)),
            ),
            Dust::Blob(b) => {
                let r = e.normalised_radius(b.centre.u, b.centre.v);
                // Blob centres are within r/2 of the edge, so the disc spans it.
                (r < 1.0 + b.radius.0 / 110.0, r > 1.0 - b.radius.0 / 110.0)
            }
        };
        assert!(inside && outside, "{dust:?}");
    }
    // And they are drawn: the disturbed image differs from the clean one.
    let img = ImagingConfig::ideal(1296, 966, BitDepth::Eight);
    let clean = render_ellipses(&[e], &Disturbances::none(), &img, 21).unwrap();
    let dirty = render_ellipses(&[e], &d, &img, 21).unwrap();
    let changed = clean
        .image
        .pixels()
        .iter()
        .zip(dirty.image.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed > 500, "{changed} pixels changed");
}

//= spec/sim.md#appearance
//= type=test
//# Holes MUST be rendered darker than the surrounding surface (reflectance `hole_level`
//# inside, `surface_level` times the texture outside).
#[test]
fn every_category_renders_a_fully_visible_dark_hole_on_a_bright_surface() {
    for cat in Category::ALL {
        let r = drillvision::sim::reference_case(cat, 1).unwrap();
        assert_eq!(r.holes.len(), 1);
        let e = r.holes[0].ellipse;
        assert_eq!(r.holes[0].visibility, Visibility::Full, "{cat:?}");
        assert_eq!((r.image.width(), r.image.height()), (1296, 966));
        // Mean inside a disc of half the minor axis vs a ring just outside the edge.
        let (mut inside, mut ni, mut outside, mut no) = (0.0, 0, 0.0, 0);
        for v in 0..966 {
            for u in 0..1296 {
                let q = e.normalised_radius(u as f64, v as f64);
                let x = f64::from(r.image.get(u, v).unwrap());
                if q < 0.5 {
                    inside += x;
                    ni += 1;
                } else if (1.2..1.5).contains(&q) {
                    outside += x;
                    no += 1;
                }
            }
        }
        let (inside, outside) = (inside / ni as f64, outside / no as f64);
        assert!(
            inside + 25.0 < outside,
            "{cat:?}: hole {inside}, surface {outside}"
        );
    }
}

//= spec/sim.md#validation
//= type=test
//# Every configuration MUST be validated before rendering, and an invalid value MUST be
//# reported as an error that names the field.
#[test]
fn invalid_fields_are_errors_that_name_the_field() {
    let field_of = |e: SimError| match e {
        SimError::InvalidField { field, .. }
        | SimError::InvalidIndex { field, .. }
        | SimError::Degenerate { field, .. } => field,
        other => panic!("an error without a field: {other}"),
    };
    let img = ImagingConfig {
        blur_sigma_px: f64::NAN,
        ..ImagingConfig::default()
    };
    assert_eq!(
        field_of(img.checked().unwrap_err()),
        "imaging.blur_sigma_px"
    );
    let img = ImagingConfig {
        exposure: -1.0,
        ..ImagingConfig::default()
    };
    assert_eq!(
        field_of(render_ellipses(&[], &Disturbances::none(), &img, 0).unwrap_err()),
        "imaging.exposure"
    );
    let img = ImagingConfig {
        width: 0,
        ..ImagingConfig::default()
    };
    assert_eq!(field_of(img.validate().unwrap_err()), "imaging.width");
    let mut img = ImagingConfig::default();
    img.noise.read_noise_dn = f64::INFINITY;
    assert_eq!(field_of(img.validate().unwrap_err()), "noise.read_noise_dn");
    let hole = HoleSpec::new(
        Millimetres(-2.0),
        PixelPoint::new(1.0, 1.0),
        MmPerPixel(0.02),
        MmPerPixel(0.02),
    );
    assert_eq!(field_of(hole.unwrap_err()), "hole.diameter");
    let board = BoardSpec {
        hole_diameter: Millimetres(8.0),
        ..BoardSpec::default()
    };
    assert_eq!(
        field_of(board.validate().unwrap_err()),
        "board.hole_diameter"
    );
    let board = BoardSpec {
        k_y: MmPerPixel(0.0),
        ..BoardSpec::default()
    };
    assert_eq!(field_of(board.validate().unwrap_err()), "board.k_y");
    let cfg = DisturbanceConfig {
        burr_height_px: f64::NAN,
        ..DisturbanceConfig::default()
    };
    let e = TrueEllipse::circle(PixelPoint::new(5.0, 5.0), Pixels(3.0)).unwrap();
    assert_eq!(
        field_of(Disturbances::generate(&cfg, &e, 0, 0).unwrap_err()),
        "disturbances.burr_height_px"
    );
    let d = Disturbances {
        burrs: vec![drillvision::sim::Burr {
            hole: 3,
            at: Radians(0.0),
            width: Radians(0.1),
            height: Pixels(2.0),
        }],
        dust: vec![],
        overlays: vec![],
    };
    assert_eq!(
        field_of(render_ellipses(&[e], &d, &ImagingConfig::default(), 0).unwrap_err()),
        "burr.hole"
    );
    // A workpiece seen edge-on cannot be imaged.
    let scene = SceneSpec {
        t_workpiece_tcp: Pose::from_rotation_vector(
            [
                Radians(std::f64::consts::FRAC_PI_2),
                Radians(0.0),
                Radians(0.0),
            ],
            SpacePoint::default(),
        ),
        holes: vec![WorkpieceHole {
            id: 1,
            centre: PlanePoint::new(0.0, 0.0),
            diameter: Millimetres(5.0),
        }],
        camera: CameraModel {
            k_x: MmPerPixel(0.02),
            k_y: MmPerPixel(0.02),
        },
    };
    assert_eq!(
        field_of(
            render_scene(
                &scene,
                &DisturbanceConfig::default(),
                &ImagingConfig::default(),
                0
            )
            .unwrap_err()
        ),
        "scene.t_workpiece_tcp"
    );
}

/// The real-surface items are drawn where their geometry puts them, with their levels, and
/// leave the bore's truth unchanged (ideal imaging, so the pixel is the reflectance).
#[test]
fn chamfer_ring_light_and_occluder_are_drawn_with_their_levels() {
    use drillvision::image::BitDepth;
    use drillvision::sim::{
        render_reference_hole, Chamfer, DisturbanceConfig, HoleSpec, ImagingConfig, Occluder,
        RingLight, SurfaceConfig,
    };
    use drillvision::units::{Millimetres, MmPerPixel, PixelPoint, Radians};
    let hole = HoleSpec {
        diameter: Millimetres(2.0),
        centre: PixelPoint::new(100.3, 90.6),
        tilt: Radians(0.0),
        tilt_axis: Radians(0.0),
        k_x: MmPerPixel(0.02),
        k_y: MmPerPixel(0.02),
    };
    let img = ImagingConfig::ideal(200, 180, BitDepth::Sixteen);
    let level = |r: &drillvision::sim::Rendering, u: usize, v: usize| {
        f64::from(r.image.get(u, v).unwrap()) / 65535.0
    };
    let with = |surface: SurfaceConfig| {
        let d = DisturbanceConfig {
            surface,
            ..DisturbanceConfig::default()
        };
        render_reference_hole(&hole, &d, &img, 1).unwrap()
    };
    // Radius 50 px. Chamfer out to 60 px at 0.4: at 55 px from the centre.
    let r = with(SurfaceConfig {
        chamfer: Some(Chamfer {
            outer_scale: 1.2,
            level: 0.4,
        }),
        ..Default::default()
    });
    assert!((level(&r, 155, 91) - 0.4).abs() < 1e-4);
    assert!((level(&r, 165, 91) - img.surface_level).abs() < 1e-4);
    assert!((level(&r, 140, 91) - img.hole_level).abs() < 1e-4);
    assert_eq!(r.holes[0].ellipse.semi_major.0, 50.0);
    // Ring light from 1.1 to 1.3 radii, level 1.2 (saturated), no modulation.
    let r = with(SurfaceConfig {
        ring_light: Some(RingLight {
            inner_scale: 1.1,
            outer_scale: 1.3,
            level: 1.2,
            modulation: 0.0,
            phase: Radians(0.0),
        }),
        ..Default::default()
    });
    assert_eq!(r.image.get(160, 91), Some(65535));
    assert!((level(&r, 152, 91) - img.surface_level).abs() < 1e-4);
    // Occluder over 25 % of the rim around +u: the chord at cos(pi/4) r = 35.4 px.
    let r = with(SurfaceConfig {
        occluder: Some(Occluder {
            direction: Radians(0.0),
            covered_fraction: 0.25,
            level: 0.05,
        }),
        ..Default::default()
    });
    assert!((level(&r, 140, 91) - 0.05).abs() < 1e-4);
    assert!((level(&r, 180, 20) - 0.05).abs() < 1e-4);
    assert!((level(&r, 130, 91) - img.hole_level).abs() < 1e-4);
    assert!((level(&r, 20, 91) - img.surface_level).abs() < 1e-4);
}
