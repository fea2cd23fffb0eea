//! The simulator's seeded reference cases (spec/sim.md#presets), on which the detector's
//! accuracy tests and README's accuracy table rest: checked over 400 seeds per category.

use drillvision::image::BitDepth;
use drillvision::sim::{reference_case_spec, CaseSpec, Category, NoiseConfig};

mod readme_common;

const SEEDS: std::ops::Range<u64> = 0..400;

//= spec/sim.md#presets
//= type=test
//# The reference case of every category of `Category::ALL` MUST be a hole of 4 to 6 mm diameter seen at k_x = 0.0216
//# and k_y = 0.0218 mm/px, so of radius 90 to 140 px, centred within 150 px of the image centre
//# along each axis, on a 1296x966 8-bit frame.
#[test]
fn every_case_is_a_4_to_6_mm_hole_near_the_centre_of_a_1296x966_frame() {
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    for cat in Category::ALL {
        for seed in SEEDS {
            let c = reference_case_spec(cat, seed);
            let h = &c.hole;
            assert!((4.0..=6.0).contains(&h.diameter.0), "{cat:?} {seed}: {h:?}");
            assert_eq!((h.k_x.0, h.k_y.0), (0.0216, 0.0218));
            assert_eq!((c.imaging.width, c.imaging.height), (1296, 966));
            assert_eq!(c.imaging.bit_depth, BitDepth::Eight);
            assert!((h.centre.u - 647.5).abs() <= 150.0 && (h.centre.v - 482.5).abs() <= 150.0);
            // Radius in px along u and v (the tilt shortens one axis by cos(tilt)).
            for r in [h.diameter.0 / 2.0 / h.k_x.0, h.diameter.0 / 2.0 / h.k_y.0] {
                rmin = rmin.min(r);
                rmax = rmax.max(r);
            }
        }
    }
    assert!(rmin >= 90.0 && rmax <= 140.0, "radius {rmin}..{rmax}");
    // The seeds cover the range (not one size repeated).
    assert!(rmin < 95.0 && rmax > 135.0, "radius {rmin}..{rmax}");
    readme_common::assert_readme_states(
        "the accuracy table's frames",
        "(20 seeds per category, 1296x966 8-bit frames, holes of radius 90-140 px)",
    );
}

//= spec/sim.md#presets
//= type=test
//# The burrs category MUST add 3 to 5 burrs, the dust category 2 fibres and 2 blobs, the heavy-noise
//# category a full well of 800 electrons with 3 grey levels of read noise, the under- and
//# over-exposed categories an exposure of 0.25 and 2.5, and the tilted category a tilt of 0.1 to
//# 0.35 rad about an axis at a random angle; every other setting of a case MUST be that of the
//# clean case of the same seed.
#[test]
fn each_category_changes_only_its_own_settings() {
    let mut burrs_seen = [false; 3];
    for seed in SEEDS {
        let clean = reference_case_spec(Category::Clean, seed);
        assert_eq!(clean.disturbances.burr_count, 0);
        assert_eq!(clean.hole.tilt.0, 0.0);
        for cat in Category::ALL {
            let c = reference_case_spec(cat, seed);
            // Undo the category's own change; what remains must be the clean case.
            let mut undone: CaseSpec = c;
            undone.category = Category::Clean;
            match cat {
                Category::Clean => {}
                Category::Burrs => {
                    let n = c.disturbances.burr_count;
                    assert!((3..=5).contains(&n), "{seed}: {n} burrs");
                    burrs_seen[n as usize - 3] = true;
                    undone.disturbances.burr_count = 0;
                }
                Category::Dust => {
                    assert_eq!(
                        (c.disturbances.fibre_count, c.disturbances.blob_count),
                        (2, 2)
                    );
                    undone.disturbances.fibre_count = clean.disturbances.fibre_count;
                    undone.disturbances.blob_count = clean.disturbances.blob_count;
                }
                Category::HeavyNoise => {
                    assert_eq!(
                        c.imaging.noise,
                        NoiseConfig {
                            full_well_electrons: Some(800.0),
                            read_noise_dn: 3.0
                        }
                    );
                    undone.imaging.noise = clean.imaging.noise;
                }
                Category::UnderExposed | Category::OverExposed => {
                    let want = if cat == Category::UnderExposed {
                        0.25
                    } else {
                        2.5
                    };
                    assert_eq!(c.imaging.exposure, want);
                    undone.imaging.exposure = clean.imaging.exposure;
                }
                Category::Tilted => {
                    assert!(
                        (0.1..=0.35).contains(&c.hole.tilt.0),
                        "{seed}: {:?}",
                        c.hole
                    );
                    assert!((0.0..std::f64::consts::PI).contains(&c.hole.tilt_axis.0));
                    undone.hole.tilt = clean.hole.tilt;
                    undone.hole.tilt_axis = clean.hole.tilt_axis;
                }
                other => unreachable!("{other:?} is not in Category::ALL"),
            }
            assert_eq!(undone, clean, "{cat:?} seed {seed}");
        }
    }
    assert_eq!(burrs_seen, [true; 3], "3, 4 and 5 burrs all occur");
}

//= spec/sim.md#presets
//= type=test
//# The real-surface categories MUST each change only their own settings of the clean case of
//# the same seed: a ring-light reflection with glints, a chamfer, an occluder over 20 to 45 % of
//# the rim, a blur of 2.5 to 4 px with an illumination gradient, a woven surface with scratches,
//# a 3.2 mm hole, or a 2448x2048 16-bit frame at half the clean case's mm per px.
#[test]
fn real_surface_categories_change_only_their_own_settings() {
    use drillvision::sim::{rim_visible_fraction, Disturbances};
    for seed in 0..100 {
        let clean = reference_case_spec(Category::Clean, seed);
        for cat in Category::REAL_SURFACES {
            let c = reference_case_spec(cat, seed);
            let mut undone: CaseSpec = c;
            undone.category = Category::Clean;
            let s = c.disturbances.surface;
            match cat {
                Category::RingLight => {
                    let r = s.ring_light.expect("ring");
                    assert!(r.inner_scale >= 1.0 && r.outer_scale > r.inner_scale + 0.1);
                    assert!((3..=6).contains(&s.glint_count));
                    undone.disturbances.surface = Default::default();
                }
                Category::Chamfer => {
                    let ch = s.chamfer.expect("chamfer");
                    assert!((1.1..=1.25).contains(&ch.outer_scale));
                    // Brighter than the surface on even seeds, darker on odd ones.
                    assert_eq!(ch.level > c.imaging.surface_level, seed.is_multiple_of(2));
                    undone.disturbances.surface = Default::default();
                }
                Category::Occluded => {
                    let o = s.occluder.expect("occluder");
                    assert!((0.2..=0.45).contains(&o.covered_fraction));
                    // The drawn half-plane covers that fraction of the rim's length.
                    let e = c.hole.ellipse().unwrap();
                    let d = Disturbances::generate(&c.disturbances, &e, 0, seed).unwrap();
                    let vis = rim_visible_fraction(&e, &d.overlays);
                    assert!(
                        (vis - (1.0 - o.covered_fraction)).abs() < 0.01,
                        "{vis} {o:?}"
                    );
                    undone.disturbances.surface = Default::default();
                }
                Category::Defocus => {
                    assert!((2.5..=4.0).contains(&c.imaging.blur_sigma_px));
                    let [gu, gv] = c.imaging.light_gradient_per_px;
                    assert!((0.0004..=0.0008).contains(&gu.hypot(gv)));
                    undone.imaging.blur_sigma_px = clean.imaging.blur_sigma_px;
                    undone.imaging.light_gradient_per_px = [0.0, 0.0];
                }
                Category::Cfrp => {
                    assert!((0.15..=0.25).contains(&c.imaging.texture.weave_amplitude));
                    assert!((2..=4).contains(&s.scratch_count));
                    undone.imaging.texture = clean.imaging.texture;
                    undone.disturbances.surface = Default::default();
                }
                Category::Pilot => {
                    assert_eq!(c.hole.diameter.0, 3.2);
                    undone.hole.diameter = clean.hole.diameter;
                }
                Category::Sensor5Mp => {
                    assert_eq!((c.imaging.width, c.imaging.height), (2448, 2048));
                    assert_eq!(c.imaging.bit_depth, BitDepth::Sixteen);
                    assert_eq!((c.hole.k_x.0, c.hole.k_y.0), (0.0108, 0.0109));
                    assert!((c.hole.centre.u - 1223.5).abs() <= 300.0);
                    undone.imaging.width = 1296;
                    undone.imaging.height = 966;
                    undone.imaging.bit_depth = BitDepth::Eight;
                    undone.hole.k_x = clean.hole.k_x;
                    undone.hole.k_y = clean.hole.k_y;
                    undone.hole.centre = clean.hole.centre;
                }
                other => unreachable!("{other:?}"),
            }
            if cat == Category::Sensor5Mp {
                let d = c.hole.centre;
                let e = clean.hole.centre;
                assert!(((d.u - 1223.5) - 2.0 * (e.u - 647.5)).abs() < 1e-9);
            }
            assert_eq!(undone, clean, "{cat:?} seed {seed}");
        }
    }
}
