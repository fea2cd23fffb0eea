//! The paper's experiment end to end on the simulated cell (slow in a debug build: run with
//! `cargo test --release --test measure_experiment -- --ignored`).

use drillvision::measure::experiment::{run, ExperimentConfig};

//= spec/measurement.md#experiment
//= type=test
//# The experiment MUST compute the error of each hole as the distance from the laser-tracker
//# target to the total-least-squares line fitted to the tracker points on the drill axis.
//= spec/measurement.md#experiment
//= type=test
//# The experiment MUST run the same cell, seed and holes with the camera-TCP calibration (eq. 5)
//# and with a conventional camera-CS calibration (eq. 4), so that the two can be compared.
#[test]
#[ignore = "about 50 rendered frames: run in release"]
fn experiment_reproduces_table1_and_shows_the_abbe_error_of_the_conventional_calibration() {
    let (report, cal, _, records) = run(&ExperimentConfig::default()).unwrap();
    let c = &report.calibration;
    // Calibration recovers the simulator's parameters (issue 4 targets).
    assert!(
        c.kx_rel_error.abs() < 1e-4 && c.ky_rel_error.abs() < 1e-4,
        "{c:?}"
    );
    assert!(c.alpha_error_mrad.abs() < 0.1, "{c:?}");
    assert!(
        c.x0_error_um.abs() < 1.0 && c.y0_error_um.abs() < 1.0,
        "{c:?}"
    );
    assert_eq!(cal.holes.len(), 9);
    // Iterative measurement converges within 4 images.
    assert!(report.runs.iter().all(|r| r.iterations <= 4));
    let mean = |cal: &str, mode: &str| {
        report
            .summary
            .iter()
            .find(|s| s.calibration.starts_with(cal) && s.mode == mode)
            .unwrap()
            .mean_distance_mm
    };
    // Camera-TCP calibration within the paper's 0.15 mm; the conventional one visibly worse.
    assert!(mean("camera-tcp", "iterative") < 0.06);
    assert!(mean("camera-cs", "iterative") > mean("camera-tcp", "iterative") + 0.03);
    // Every distance is the tracker's: close to the true distance within the tracker noise.
    assert!(report
        .runs
        .iter()
        .all(|r| (r.distance_mm - r.true_distance_mm).abs() < 0.05));
    assert_eq!(report.runs.len(), 24);
    // Records: 6 holes x 2 modes for the camera-TCP calibration, and they round-trip.
    assert_eq!(records.records.len(), 12);
    let back =
        drillvision::measure::records::Records::from_xml(&records.to_xml().unwrap()).unwrap();
    assert_eq!(back, records);
}

#[test]
#[ignore = "two full runs: run in release"]
fn experiment_is_deterministic_for_a_seed() {
    let cfg = ExperimentConfig {
        seed: 7,
        ..ExperimentConfig::default()
    };
    let a = run(&cfg).unwrap().0;
    let b = run(&cfg).unwrap().0;
    let da: Vec<f64> = a.runs.iter().map(|r| r.distance_mm).collect();
    let db: Vec<f64> = b.runs.iter().map(|r| r.distance_mm).collect();
    assert_eq!(da, db);
}
