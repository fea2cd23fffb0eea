//! One set of optics (issue 13): the simulated cell's camera, the shipped budget and the
//! simulated cell's budget take the object distance and the scales from `optics::Optics::PAPER`.

use drillvision::measure::experiment::ExperimentConfig;
use drillvision::optics::Optics;
use drillvision::robot::TrueCamera;
use drillvision::uncertainty::simulated_cell;
use drillvision::uncertainty::vision::{Budget, CalibrationMethod};

#[test]
fn the_cell_and_the_budgets_use_the_papers_optics() {
    let o = Optics::PAPER;
    let cam = TrueCamera::paper(60.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert_eq!(cam.z0, o.object_distance_mm());
    assert_eq!((cam.kx, cam.ky), (o.kx_mm_per_px, o.ky_mm_per_px));
    assert_eq!((cam.width, cam.height), (o.width_px, o.height_px));
    let (paper, _) = Budget::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/budgets/paper.toml"
    ))
    .unwrap();
    // The budget file states z to 0.1 mm.
    assert!((paper.model.object_distance_mm - o.object_distance_mm()).abs() < 0.05);
    assert!((paper.model.scale_mm_per_px - o.kx_mm_per_px).abs() < 1e-12);
    let sim =
        simulated_cell::budget(&ExperimentConfig::default(), CalibrationMethod::Direct, 3).unwrap();
    assert_eq!(sim.model.object_distance_mm, o.object_distance_mm());
}

/// The examples of spec/eq01.md, eq03.md and eq05.md at the paper's object distance.
#[test]
fn the_spec_examples_at_the_papers_object_distance() {
    use drillvision::equations::eq03_weak_perspective::PinholeCamera;
    use drillvision::equations::eq04_camera_cs_calibration_error::abbe_terms;
    use drillvision::pose::{SmallPoseError, SpacePoint};
    use drillvision::units::{Millimetres, Radians};
    let z = Millimetres(Optics::PAPER.object_distance_mm());
    let abbe = |eps: f64| {
        let e = SmallPoseError::new(
            [Millimetres(0.0); 3],
            [Radians(eps), Radians(0.0), Radians(0.0)],
        );
        abbe_terms(&e, z).norm().0
    };
    // eq01.md: 0.5 mrad gives 0.118 mm; eq05.md: 1 mrad gives 0.237 mm.
    assert!((abbe(0.5e-3) - 0.118).abs() < 5e-4);
    assert!((abbe(1e-3) - 0.237).abs() < 5e-4);
    // eq03.md: a relief of 0.1 mm at the field's corner (17.5 mm off the axis) is seen
    // 0.0074 mm aside: the pinhole images the raised point as if it lay z / (z - h) farther out.
    let cam = PinholeCamera::new(z, Millimetres(0.0216), Millimetres(0.0216)).unwrap();
    let at = |depth: f64| cam.project(SpacePoint::new(17.5, 0.0, depth)).unwrap().u * 0.0216;
    let shift = at(z.0 - 0.1) - at(z.0);
    assert!((shift - 0.0074).abs() < 5e-5, "{shift}");
}
