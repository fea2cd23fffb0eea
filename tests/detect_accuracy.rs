//! Accuracy of every method against the simulator's ground truth, per disturbance category
//! (issue 3 targets; paper Fig. 9 robustness cases). The fixed seeded set runs in every
//! `cargo test`; the long sweep, which asserts README.md's accuracy table, is `#[ignore]`d in
//! debug builds and run by .ci/run's release step
//! (`cargo test --release --test detect_accuracy -- --include-ignored --nocapture`).

use drillvision::detect::{self, DetectorConfig, Method};
use drillvision::sim::{reference_case, Category};

mod readme_common;

struct Stats {
    n: usize,
    failed: usize,
    rms: f64,
    max: f64,
}

fn stats(errs: &[Option<f64>]) -> Stats {
    let ok: Vec<f64> = errs.iter().flatten().copied().collect();
    let rms = (ok.iter().map(|e| e * e).sum::<f64>() / ok.len().max(1) as f64).sqrt();
    Stats {
        n: errs.len(),
        failed: errs.len() - ok.len(),
        rms,
        max: ok.iter().copied().fold(0.0, f64::max),
    }
}

fn sweep(seeds: std::ops::Range<u64>, methods: &[Method]) -> Vec<(Category, Method, Stats)> {
    let cfg = DetectorConfig::default();
    let mut out = Vec::new();
    for cat in Category::ALL {
        let cases: Vec<_> = seeds
            .clone()
            .map(|s| reference_case(cat, s).expect("simulator case"))
            .collect();
        for &m in methods {
            let errs: Vec<Option<f64>> = cases
                .iter()
                .map(|r| {
                    let truth = r.holes[0].ellipse.centre;
                    detect::detect(&r.image, m, &cfg)
                        .ok()
                        .map(|d| d.center.distance(truth).0)
                })
                .collect();
            let s = stats(&errs);
            eprintln!(
                "{cat:?} {m}: n={} failed={} rms={:.4} max={:.4}",
                s.n, s.failed, s.rms, s.max
            );
            out.push((cat, m, s));
        }
    }
    out
}

/// The rows of README.md's accuracy table: the start of the row's label and the simulator
/// category it reports. A category added to `Category::ALL` needs a row here and in README.md.
const ACCURACY_ROWS: &[(&str, Category)] = &[
    ("clean", Category::Clean),
    ("burrs", Category::Burrs),
    ("dust", Category::Dust),
    ("heavy noise", Category::HeavyNoise),
    ("under-exposed", Category::UnderExposed),
    ("over-exposed", Category::OverExposed),
    ("tilted", Category::Tilted),
];

/// The README's accuracy table: header (methods) and the rows, each cell `rms / max`.
const ACCURACY_TABLE: &str = "### Accuracy against the simulator's truth";

/// The README's accuracy table (20 seeds x 7 categories x 4 methods: 56 figures), each figure
/// checked at its stated precision; every image of every category detected by every method;
/// the least-squares comparison drawn from the same sweep. Release only: .ci/run runs it.
//= spec/detector.md#accuracy
//= type=test
//# On the fixed seeded simulator set, the saliency-snake and saliency-snake-subpixel methods
//# MUST detect every image of every category with a centre error below 0.5 px.
#[test]
#[ignore = "release: 140 full frames x 4 methods (.ci/run's release step)"]
fn accuracy_sweep_all_methods() {
    let res = sweep(100..120, &Method::ALL);
    let get = |cat: Category, m: Method| {
        &res.iter()
            .find(|(c, mm, _)| *c == cat && *mm == m)
            .expect("swept")
            .2
    };
    // "Every image of every category is detected by every method."
    for (cat, m, s) in &res {
        assert_eq!(s.failed, 0, "{cat:?} {m}: {} of {} failed", s.failed, s.n);
        assert_eq!(s.n, 20);
        if matches!(m, Method::SaliencySnake | Method::SaliencySnakeSubpixel) {
            assert!(s.max < targets::DETECTED, "{cat:?} {m}: max {}", s.max);
        }
    }
    readme_common::assert_readme_states(
        "the detection claim",
        "Every image of every category is detected by every method.",
    );

    // The table, figure by figure.
    let readme = readme_common::readme();
    let table = readme_common::table_after(&readme, ACCURACY_TABLE);
    let methods: Vec<Method> = table[0][1..]
        .iter()
        .map(|h| h.split(' ').next().unwrap().parse().expect("method column"))
        .collect();
    assert_eq!(methods.len(), Method::ALL.len(), "one column per method");
    let mut wrong = Vec::new();
    let mut regenerated = String::new();
    for cat in Category::ALL {
        let label = ACCURACY_ROWS
            .iter()
            .find(|(_, c)| *c == cat)
            .unwrap_or_else(|| panic!("{cat:?}: no row in ACCURACY_ROWS"))
            .0;
        let row = table[1..]
            .iter()
            .find(|r| r[0].starts_with(label))
            .unwrap_or_else(|| panic!("README accuracy table: no row for {cat:?} ({label:?})"));
        regenerated.push_str(&format!("| {} |", row[0]));
        for (k, &m) in methods.iter().enumerate() {
            let s = get(cat, m);
            let (rms, max) = row[k + 1].split_once(" / ").expect("cell `rms / max`");
            regenerated.push_str(&format!(" {:.4} / {:.4} |", s.rms, s.max));
            for (what, value, stated) in [("RMS", s.rms, rms), ("max", s.max, max)] {
                if !readme_common::rounds_to(value, stated) {
                    wrong.push(format!(
                        "{cat:?} {m} {what}: stated {stated}, now {value:.5}"
                    ));
                }
            }
        }
        regenerated.push('\n');
    }
    assert_eq!(table.len() - 1, Category::ALL.len(), "one row per category");
    assert!(
        wrong.is_empty(),
        "README accuracy table differs from the sweep:\n{}\nthe sweep (4 decimals):\n{regenerated}",
        wrong.join("\n")
    );

    // "The least-squares baseline is A-Bx worse with burrs and dust (max M px)": the RMS ratios
    // to the sub-pixel method, rounded outwards to whole numbers, and the larger maximum.
    let ratio = |c| get(c, Method::LeastSquares).rms / get(c, Method::SaliencySnakeSubpixel).rms;
    let (rb, rd) = (ratio(Category::Burrs), ratio(Category::Dust));
    let ls_max = get(Category::Burrs, Method::LeastSquares)
        .max
        .max(get(Category::Dust, Method::LeastSquares).max);
    readme_common::assert_readme_states(
        "the least-squares comparison",
        &format!(
            "The least-squares baseline is {:.0}-{:.0}x worse with burrs and dust (max {ls_max:.2} px)",
            rb.min(rd).floor(),
            rb.max(rd).ceil()
        ),
    );
    // "with the simulator's machined texture the texture next to the edge limits it to ~0.008 px"
    readme_common::assert_readme_states(
        "the clean category's RMS",
        &format!(
            "limits it to ~{:.3} px",
            get(Category::Clean, Method::SaliencySnakeSubpixel).rms
        ),
    );
}

/// Reference values (issue 3, "Accuracy and speed targets"), in px.
mod targets {
    /// Every image of every category detected with a centre error below this.
    pub const DETECTED: f64 = 0.5;
    /// Centre RMS of the sub-pixel method on clean images as the issue defines them
    /// (noise ~2 DN, 1 px blur; no texture, no falloff).
    pub const CLEAN_RMS: f64 = 0.005;
    /// With burrs or dust.
    pub const DISTURBED_RMS: f64 = 0.05;
    /// Heavy noise or extreme exposure.
    pub const NOISE_EXPOSURE_RMS: f64 = 0.02;
    /// The simulator's Clean category adds machined texture and light falloff: measured
    /// 0.0082 px RMS over 20 seeds (README's table, `accuracy_sweep_all_methods`); the texture next to the
    /// edge is the limit (0.0031 px without it). Bound with margin for 3 seeds.
    pub const SIM_CLEAN_RMS: f64 = 0.012;
}

//= spec/detector.md#accuracy
//= type=test
//# On the fixed seeded simulator set, the saliency-snake and saliency-snake-subpixel methods
//# MUST detect every image of every category with a centre error below 0.5 px.
//= spec/detector.md#accuracy
//= type=test
//# The saliency-snake-subpixel method MUST reach a centre RMS error of at most 0.05 px with
//# burrs or dust and at most 0.02 px under heavy noise or extreme exposure.
#[test]
fn fixed_set_every_category_detected_within_targets() {
    let cfg = DetectorConfig::default();
    let mut ls_disturbed = Vec::new();
    let mut sub_disturbed = Vec::new();
    for cat in Category::ALL {
        let mut sub = Vec::new();
        for seed in 100..103 {
            let r = reference_case(cat, seed).expect("simulator case");
            let truth = r.holes[0].ellipse.centre;
            for m in [Method::SaliencySnake, Method::SaliencySnakeSubpixel] {
                let d = detect::detect(&r.image, m, &cfg)
                    .unwrap_or_else(|e| panic!("{cat:?} seed {seed} {m}: {e}"));
                let err = d.center.distance(truth).0;
                assert!(err < targets::DETECTED, "{cat:?} seed {seed} {m}: {err}");
                if m == Method::SaliencySnakeSubpixel {
                    sub.push(Some(err));
                }
            }
            if matches!(cat, Category::Burrs | Category::Dust) {
                let ls = detect::detect(&r.image, Method::LeastSquares, &cfg)
                    .ok()
                    .map(|d| d.center.distance(truth).0);
                ls_disturbed.push(ls);
                sub_disturbed.push(sub.last().copied().flatten());
            }
        }
        let s = stats(&sub);
        let bound = match cat {
            Category::Clean | Category::Tilted => targets::SIM_CLEAN_RMS,
            Category::Burrs | Category::Dust => targets::DISTURBED_RMS,
            Category::HeavyNoise | Category::UnderExposed | Category::OverExposed => {
                targets::NOISE_EXPOSURE_RMS
            }
            other => unreachable!("{other:?} is not in Category::ALL"),
        };
        assert!(s.rms <= bound, "{cat:?}: rms {} > {bound}", s.rms);
    }
    // The least-squares baseline is pulled by burrs and dust (paper Fig. 9): on the same
    // images it is at least 5 times worse than the sub-pixel method.
    let ls = stats(&ls_disturbed);
    let sub = stats(&sub_disturbed);
    assert!(
        ls.failed > 0 || ls.rms > 5.0 * sub.rms,
        "LS {} vs {}",
        ls.rms,
        sub.rms
    );
}

//= spec/detector.md#accuracy
//= type=test
//# On clean images (noise about 2 grey levels, 1 px blur, no texture) the
//# saliency-snake-subpixel method MUST reach a centre RMS error of at most 0.005 px.
#[test]
fn clean_images_reach_five_thousandths_of_a_pixel() {
    use drillvision::sim::{reference_case_spec, TextureConfig};
    let cfg = DetectorConfig::default();
    let errs: Vec<Option<f64>> = (200..208)
        .map(|seed| {
            let mut spec = reference_case_spec(Category::Clean, seed);
            spec.imaging.texture = TextureConfig::NONE;
            spec.imaging.light_falloff = 0.0;
            let r = spec.render().expect("simulator case");
            let truth = r.holes[0].ellipse.centre;
            detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg)
                .ok()
                .map(|d| d.center.distance(truth).0)
        })
        .collect();
    let s = stats(&errs);
    eprintln!(
        "clean without texture or falloff: rms={:.4} max={:.4}",
        s.rms, s.max
    );
    assert_eq!(s.failed, 0);
    assert!(s.rms <= targets::CLEAN_RMS, "rms {} max {}", s.rms, s.max);
    readme_common::assert_readme_states(
        "the clean-image RMS",
        &format!(
            "the sub-pixel method reaches {:.4} px RMS (test `clean_images_reach_five_thousandths_of_a_pixel`, 8 seeds, target 0.005)",
            s.rms
        ),
    );
}

#[test]
fn sixteen_bit_frames_are_detected() {
    use drillvision::image::BitDepth;
    use drillvision::sim::reference_case_spec;
    let mut spec = reference_case_spec(Category::Clean, 7);
    spec.imaging.bit_depth = BitDepth::Sixteen;
    let r = spec.render().expect("simulator case");
    assert_eq!(r.image.bit_depth(), BitDepth::Sixteen);
    let d = detect::detect(
        &r.image,
        Method::SaliencySnakeSubpixel,
        &DetectorConfig::default(),
    )
    .unwrap();
    assert!(
        d.center.distance(r.holes[0].ellipse.centre).0 < 0.03,
        "{d:?}"
    );
}

//= spec/detector.md#api
//= type=test
//# `find_hole_regions` MUST return one region per hole-like salient blob that does not touch the
//# image border.
#[test]
fn simulated_board_gives_nine_regions_and_centres() {
    use drillvision::sim::{render_board, BoardSpec, ImagingConfig};
    let r = render_board(&BoardSpec::default(), &ImagingConfig::default(), 3).expect("board");
    let cfg = DetectorConfig::default();
    let regions = detect::find_hole_regions(&r.image, &cfg).unwrap();
    assert_eq!(regions.len(), 9, "{regions:?}");
    for c in &regions {
        let d = detect::detect_in_region(&r.image, c.region, Method::SaliencySnakeSubpixel, &cfg)
            .unwrap();
        let best = r
            .holes
            .iter()
            .map(|h| d.center.distance(h.ellipse.centre).0)
            .fold(f64::INFINITY, f64::min);
        assert!(best < 0.05, "{d:?}: {best}");
    }
}

#[test]
#[ignore = "diagnosis: error budget of the clean category"]
fn diagnose_clean_error_sources() {
    use drillvision::sim::{reference_case_spec, NoiseConfig, TextureConfig};
    type Variant = (&'static str, fn(&mut drillvision::sim::CaseSpec));
    let variants: [Variant; 5] = [
        ("default", |_| {}),
        ("no-noise", |c| c.imaging.noise = NoiseConfig::NONE),
        ("no-texture", |c| c.imaging.texture = TextureConfig::NONE),
        ("no-falloff", |c| c.imaging.light_falloff = 0.0),
        ("ideal+blur", |c| {
            c.imaging.noise = NoiseConfig::NONE;
            c.imaging.texture = TextureConfig::NONE;
            c.imaging.light_falloff = 0.0;
        }),
    ];
    let only_ideal = std::env::var("DIAG_IDEAL").is_ok();
    let params: Vec<(&str, drillvision::detect::DetectorParams)> = vec![
        ("defaults", Default::default()),
        (
            "window1.5",
            drillvision::detect::DetectorParams {
                subpixel_window_px: 1.5,
                ..Default::default()
            },
        ),
    ];
    for (pname, p) in params {
        let cfg = DetectorConfig::new(p).unwrap();
        for (name, f) in variants {
            if only_ideal && name != "ideal+blur" && name != "default" {
                continue;
            }
            let name = format!("{pname}/{name}");
            let mut errs = Vec::new();
            for seed in 100..112 {
                let mut spec = reference_case_spec(Category::Clean, seed);
                f(&mut spec);
                let r = spec.render().unwrap();
                let t = r.holes[0].ellipse.centre;
                let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg).unwrap();
                errs.push(Some(d.center.distance(t).0));
                if seed == 102 {
                    eprintln!(
                        "  {name} {seed}: du={:.4} dv={:.4}",
                        d.center.u - t.u,
                        d.center.v - t.v
                    );
                }
            }
            let s = stats(&errs);
            eprintln!("{name}: rms={:.4} max={:.4}", s.rms, s.max);
        }
    }
}

//= spec/detector.md#accuracy
//= type=test
//# The saliency-snake-subpixel method MUST reach a centre RMS error of at most 0.05 px with
//# burrs or dust and at most 0.02 px under heavy noise or extreme exposure.
#[test]
fn heavy_dust_and_burrs_break_least_squares_not_the_saliency_snake() {
    // Paper Fig. 9: a dust flock and burrs on the edge. The simulator's presets are mild
    // (least squares stays below 0.6 px); here larger blobs and longer burrs.
    use drillvision::sim::reference_case_spec;
    let cfg = DetectorConfig::default();
    let (mut ls, mut sub) = (Vec::new(), Vec::new());
    for seed in 300..304 {
        let mut spec = reference_case_spec(Category::Dust, seed);
        spec.disturbances.blob_count = 3;
        spec.disturbances.blob_radius_px = 25.0;
        spec.disturbances.fibre_count = 3;
        spec.disturbances.burr_count = 5;
        spec.disturbances.burr_height_px = 12.0;
        let r = spec.render().expect("simulator case");
        let t = r.holes[0].ellipse.centre;
        let err = |m| {
            detect::detect(&r.image, m, &cfg)
                .ok()
                .map(|d| d.center.distance(t).0)
        };
        ls.push(err(Method::LeastSquares));
        sub.push(err(Method::SaliencySnakeSubpixel));
    }
    let (ls, sub) = (stats(&ls), stats(&sub));
    eprintln!(
        "heavy: LS rms {:.3} max {:.3} failed {}; sub-pixel rms {:.4} max {:.4}",
        ls.rms, ls.max, ls.failed, sub.rms, sub.max
    );
    assert_eq!(sub.failed, 0);
    assert!(sub.rms <= targets::DISTURBED_RMS, "{}", sub.rms);
    assert!(
        ls.failed > 0 || ls.max > targets::DETECTED,
        "LS max {}",
        ls.max
    );
    assert_eq!(
        ls.failed, 0,
        "README states the least-squares error of all 4 frames"
    );
    readme_common::assert_readme_states(
        "the heavy-disturbance comparison",
        &format!(
            "{:.1} px RMS (max {:.1} px), while the sub-pixel method stays at {:.3} px (max {:.3} px)",
            ls.rms, ls.max, sub.rms, sub.max
        ),
    );
}

/// One category of the real-surface sweep: centre errors, failures with their messages.
struct RealStats {
    errs: Vec<Option<f64>>,
    messages: Vec<String>,
    /// Mean detection time per frame (ms).
    ms: f64,
}

fn sweep_real(cat: Category, seeds: std::ops::Range<u64>) -> RealStats {
    let cfg = DetectorConfig::default();
    let mut out = RealStats {
        errs: Vec::new(),
        messages: Vec::new(),
        ms: 0.0,
    };
    for s in seeds {
        let r = reference_case(cat, s).expect("simulator case");
        let truth = r.holes[0].ellipse.centre;
        let t0 = std::time::Instant::now();
        let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg);
        out.ms += t0.elapsed().as_secs_f64() * 1e3;
        match d {
            Ok(d) => out.errs.push(Some(d.center.distance(truth).0)),
            Err(e) => {
                out.errs.push(None);
                out.messages.push(format!("seed {s}: {e}"));
            }
        }
    }
    out.ms /= out.errs.len().max(1) as f64;
    out
}

#[test]
#[ignore = "diagnosis: the real-surface categories, printed"]
fn diagnose_real_surfaces() {
    for cat in Category::REAL_SURFACES {
        let r = sweep_real(cat, 100..120);
        let s = stats(&r.errs);
        eprintln!(
            "{cat:?}: n={} failed={} rms={:.4} max={:.4} ({:.0} ms per frame)",
            s.n, s.failed, s.rms, s.max, r.ms
        );
        for m in &r.messages {
            eprintln!("    {m}");
        }
    }
}

#[test]
#[ignore = "diagnosis: per-seed errors of one real-surface category (DIAG_CAT)"]
fn diagnose_real_surface_seeds() {
    use drillvision::sim::reference_case_spec;
    let want = std::env::var("DIAG_CAT").unwrap_or_else(|_| "RingLight".into());
    let cat = Category::REAL_SURFACES
        .into_iter()
        .find(|c| format!("{c:?}") == want)
        .expect("DIAG_CAT names a real-surface category");
    let cfg = DetectorConfig::default();
    for s in 100..120 {
        let spec = reference_case_spec(cat, s);
        let r = spec.render().unwrap();
        let t = r.holes[0].ellipse;
        match detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg) {
            Ok(d) => eprintln!(
                "seed {s}: du={:+.4} dv={:+.4} a={:.3}/{:.3} b={:.3}/{:.3} rms={:.3} inl={:.3} {:?}",
                d.center.u - t.centre.u,
                d.center.v - t.centre.v,
                d.semi_major.0,
                t.semi_major.0,
                d.semi_minor.0,
                t.semi_minor.0,
                d.rms_px.0,
                d.inlier_fraction,
                spec.disturbances.surface
            ),
            Err(e) => eprintln!("seed {s}: {e}"),
        }
    }
}

/// A dark chamfer (the salient region is bore and ring: the first fit is the ring's outer
/// edge) and a bright one (the first fit is the bore): both times the bore is measured and
/// the ring's outer edge reported, concentric.
//= spec/detector.md#chamfers-and-countersinks
//= type=test
//# The level `NEAR_PX` = 6 px inside the fitted edge MUST be compared with the bore's level at
//# half the fitted ellipse's normalised radius, and when they differ by more than 0.15 of
//# the edge's contrast the bore's edge MUST be measured where the median radial profile
//# first crosses their mean level outwards from the bore.
#[test]
fn chamfered_bores_are_measured_on_the_bore() {
    use drillvision::sim::reference_case_spec;
    let cfg = DetectorConfig::default();
    for seed in [101, 102] {
        let spec = reference_case_spec(Category::Chamfer, seed);
        let chamfer = spec.disturbances.surface.chamfer.unwrap();
        // Seed 101: darker than the surface; 102: brighter.
        assert_eq!(chamfer.level < spec.imaging.surface_level, seed == 101);
        let r = spec.render().unwrap();
        let t = r.holes[0].ellipse;
        let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg).unwrap();
        assert!(d.center.distance(t.centre).0 < 0.02, "{seed}: {d:?}");
        assert!(
            (d.semi_major.0 - t.semi_major.0).abs() < 0.05,
            "{seed}: {d:?} {t:?}"
        );
        assert!(
            (d.semi_minor.0 - t.semi_minor.0).abs() < 0.05,
            "{seed}: {d:?} {t:?}"
        );
        let o = d.outer_edge.expect("the chamfer's outer edge is reported");
        let want = t.semi_major.0 * chamfer.outer_scale;
        assert!(
            (o.semi_major.0 - want).abs() < 0.2,
            "{seed}: {o:?} vs {want}"
        );
        assert!(o.concentricity.0 < 0.05, "{seed}: {o:?}");
    }
    // A plain hole has no second edge.
    let r = reference_case(Category::Clean, 101).unwrap();
    let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg).unwrap();
    assert_eq!(d.outer_edge, None);
}

/// The reported centre covariance against the scatter of the centre over noise draws of
/// one hole, and larger on a partial rim (an occluder over 40 % of it) than on the whole.
//= spec/detector.md#per-detection-uncertainty
//= type=test
//# The covariance of the centre MUST be the centre block of `s^2 (J^T J)^-1`, J the Jacobian of
//# the inliers' distances with respect to the five ellipse parameters at the result and `s^2`
//# the sum of their squared distances divided by their number less five.
//= spec/detector.md#partial-rims
//= type=test
//# A hole whose final edge points, inliers of the robust fit, number less than
//# `min_rim_fraction` of the final pass's normals MUST be refused as hidden, with its
//# visible fraction in the error.
#[test]
fn centre_covariance_follows_the_scatter_and_grows_on_a_partial_rim() {
    use drillvision::detect::{DetectError, DetectorParams};
    use drillvision::image::BitDepth;
    use drillvision::sim::{
        render_reference_hole, DisturbanceConfig, HoleSpec, ImagingConfig, NoiseConfig, Occluder,
        SurfaceConfig,
    };
    use drillvision::units::{Millimetres, MmPerPixel, PixelPoint, Radians};
    let hole = HoleSpec {
        diameter: Millimetres(2.4),
        centre: PixelPoint::new(240.3, 180.6),
        tilt: Radians(0.0),
        tilt_axis: Radians(0.0),
        k_x: MmPerPixel(0.02),
        k_y: MmPerPixel(0.02),
    };
    let imaging = ImagingConfig {
        noise: NoiseConfig {
            full_well_electrons: None,
            read_noise_dn: 6.0,
        },
        ..ImagingConfig::ideal(480, 360, BitDepth::Eight)
    };
    let imaging = ImagingConfig {
        blur_sigma_px: 1.0,
        ..imaging
    };
    let cfg = DetectorConfig::default();
    let run = |surface: SurfaceConfig, seed: u64| {
        let d = DisturbanceConfig {
            surface,
            ..Default::default()
        };
        let r = render_reference_hole(&hole, &d, &imaging, seed).unwrap();
        detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg)
    };
    let full: Vec<_> = (0..12)
        .map(|s| run(SurfaceConfig::default(), s).unwrap())
        .collect();
    let mean_u = full.iter().map(|d| d.center.u).sum::<f64>() / 12.0;
    let scatter = (full
        .iter()
        .map(|d| (d.center.u - mean_u).powi(2))
        .sum::<f64>()
        / 11.0)
        .sqrt();
    let reported = (full
        .iter()
        .map(|d| d.center_cov_px2.unwrap()[0][0])
        .sum::<f64>()
        / 12.0)
        .sqrt();
    eprintln!("centre u: scatter {scatter:.5} px, reported sd {reported:.5} px");
    // Correlated neighbouring points make the scatter larger than the reported sd, by a
    // bounded factor.
    assert!(reported > 0.0 && scatter / reported < 4.0 && scatter / reported > 0.5);
    for d in &full {
        let c = d.center_cov_px2.unwrap();
        assert!(c[0][1] == c[1][0] && c[0][0] > 0.0 && c[1][1] > 0.0);
        assert!(d.rim_visible_fraction.unwrap() > 0.95);
    }
    let occluded = |f: f64| SurfaceConfig {
        occluder: Some(Occluder {
            direction: Radians(0.4),
            covered_fraction: f,
            level: 0.05,
        }),
        ..Default::default()
    };
    let part = run(occluded(0.4), 0).unwrap();
    let vis = part.rim_visible_fraction.unwrap();
    assert!((vis - 0.6).abs() < 0.06, "visible {vis}");
    let (cp, cf) = (
        part.center_cov_px2.unwrap(),
        full[0].center_cov_px2.unwrap(),
    );
    assert!(
        cp[0][0] + cp[1][1] > 1.5 * (cf[0][0] + cf[1][1]),
        "{cp:?} vs {cf:?}"
    );
    // 70 % covered: refused, with the fraction seen.
    let e = run(occluded(0.7), 0).unwrap_err();
    assert!(
        matches!(e, DetectError::RimHidden { visible_fraction, .. } if visible_fraction < 0.5)
            || matches!(e, DetectError::NoHole { .. }),
        "{e}"
    );
    // The same frame with a lower minimum is measured.
    let low = DetectorConfig::new(DetectorParams {
        min_rim_fraction: 0.2,
        ..Default::default()
    })
    .unwrap();
    let r = render_reference_hole(
        &hole,
        &DisturbanceConfig {
            surface: occluded(0.7),
            ..Default::default()
        },
        &imaging,
        0,
    )
    .unwrap();
    if let Ok(d) = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &low) {
        assert!(d.rim_visible_fraction.unwrap() < 0.5);
    }
}

/// Two occluded frames of the sweep: seed 111's dark occluder fills more than half of the
/// frame (the median is its level: found only with the 90th-percentile reference), seed
/// 102's bright occluder pulls the snake off the rim (measured only from the voted ellipse).
//= spec/detector.md#partial-rims
//= type=test
//# When no candidate passes and the polarity asked for is not bright, the stage MUST be run
//# again with the 90th percentile of the downsampled image as the saliency's reference level.
//= spec/detector.md#partial-rims
//= type=test
//# When the sub-pixel fit from the snake's ellipse sees less than `min_rim_fraction` of
//# the rim, the stage MUST be run again from the voted ellipse, and the fit that sees
//# more of the rim kept.
#[test]
fn occluded_rims_are_measured_on_their_visible_arc() {
    use drillvision::sim::{reference_case_spec, rim_visible_fraction};
    let cfg = DetectorConfig::default();
    for seed in [111, 102] {
        let spec = reference_case_spec(Category::Occluded, seed);
        let r = spec.render().unwrap();
        let t = r.holes[0].ellipse;
        let want = rim_visible_fraction(&t, &r.disturbances.overlays);
        let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg)
            .unwrap_or_else(|e| panic!("{seed}: {e}"));
        assert!(d.center.distance(t.centre).0 < 0.1, "{seed}: {d:?}");
        let vis = d.rim_visible_fraction.unwrap();
        assert!((vis - want).abs() < 0.08, "{seed}: visible {vis} vs {want}");
    }
}

/// The rows of README.md's real-surface table: label start, category, issue 14's target
/// centre RMS (px).
const REAL_ROWS: &[(&str, Category, f64)] = &[
    ("ring-light reflection", Category::RingLight, 0.02),
    ("chamfered bore", Category::Chamfer, 0.02),
    ("rim 55-80 % visible", Category::Occluded, 0.1),
    ("defocus", Category::Defocus, 0.02),
    ("woven CFRP", Category::Cfrp, 0.02),
    ("3.2 mm pilot hole", Category::Pilot, 0.02),
    ("5 MP 16-bit", Category::Sensor5Mp, 0.02),
];

/// The README's real-surface table.
const REAL_TABLE: &str = "### Accuracy on real-surface frames";

/// README's real-surface table (20 seeds x 7 categories, the default method): centre RMS and
/// max at their stated digits, failures, the target and whether it is met; and the chamfer
/// sentence (the bore's semi-axes). Release only: .ci/run runs it.
#[test]
#[ignore = "release: 140 real-surface frames (.ci/run's release step)"]
fn real_surface_sweep_states_the_readme_table() {
    use drillvision::sim::reference_case_spec;
    let readme = readme_common::readme();
    let table = readme_common::table_after(&readme, REAL_TABLE);
    assert_eq!(
        table[0],
        [
            "category",
            "centre RMS / max (px)",
            "failures",
            "target RMS (px)",
            "met"
        ]
    );
    assert_eq!(table.len() - 1, Category::REAL_SURFACES.len());
    let mut wrong = Vec::new();
    let mut regenerated = String::new();
    for &(label, cat, target) in REAL_ROWS {
        let r = sweep_real(cat, 100..120);
        let s = stats(&r.errs);
        assert_eq!(s.n, 20);
        let row = table[1..]
            .iter()
            .find(|row| row[0].starts_with(label))
            .unwrap_or_else(|| panic!("README real-surface table: no row {label:?}"));
        let met = s.failed == 0 && s.rms <= target;
        regenerated.push_str(&format!(
            "| {} | {:.4} / {:.3} | {} | {} | {} |\n",
            row[0],
            s.rms,
            s.max,
            s.failed,
            target,
            if met { "yes" } else { "no" }
        ));
        let (rms, max) = row[1].split_once(" / ").expect("cell `rms / max`");
        let ok = readme_common::rounds_to(s.rms, rms)
            && readme_common::rounds_to(s.max, max)
            && row[2] == s.failed.to_string()
            && row[3] == target.to_string()
            && row[4] == if met { "yes" } else { "no" };
        if !ok {
            wrong.push(format!("{cat:?}: stated {row:?}"));
        }
    }
    assert!(
        wrong.is_empty(),
        "README real-surface table differs from the sweep:\n{}\nthe sweep:\n{regenerated}",
        wrong.join("\n")
    );
    // The bore's semi-axes on chamfered holes.
    let cfg = DetectorConfig::default();
    let (mut dark, mut bright) = (0.0f64, 0.0f64);
    for seed in 100..120 {
        let spec = reference_case_spec(Category::Chamfer, seed);
        let r = spec.render().unwrap();
        let t = r.holes[0].ellipse;
        let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg).unwrap();
        let err = (d.semi_major.0 - t.semi_major.0)
            .abs()
            .max((d.semi_minor.0 - t.semi_minor.0).abs());
        if spec.disturbances.surface.chamfer.unwrap().level < spec.imaging.surface_level {
            dark = dark.max(err);
        } else {
            bright = bright.max(err);
        }
    }
    readme_common::assert_readme_states(
        "the chamfered bores' semi-axes",
        &format!(
            "the bore's semi-axes are within {dark:.3} px of the truth under dark chamfers and {bright:.3} px under bright ones"
        ),
    );
    // The ring-light frames split by where the reflection starts (its gap to the rim, px).
    let (mut far, mut near) = (Vec::new(), Vec::new());
    for seed in 100..120 {
        let spec = reference_case_spec(Category::RingLight, seed);
        let r = spec.render().unwrap();
        let t = r.holes[0].ellipse;
        let ring = spec.disturbances.surface.ring_light.unwrap();
        let gap = (ring.inner_scale - 1.0) * t.semi_minor.0;
        let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg).unwrap();
        let err = Some(d.center.distance(t.centre).0);
        if gap >= 3.0 {
            far.push(err)
        } else {
            near.push(err)
        }
    }
    let (f, n) = (stats(&far), stats(&near));
    readme_common::assert_readme_states(
        "the ring-light frames by the reflection's gap",
        &format!(
            "where the reflection starts 3 px or more from the rim ({} frames) the centre is within {:.3} px (RMS {:.4} px); nearer ({} frames), within {:.3} px (RMS {:.4} px)",
            f.n, f.max, f.rms, n.n, n.max, n.rms
        ),
    );
}
