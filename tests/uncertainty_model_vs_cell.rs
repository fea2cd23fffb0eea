//! The vision error model against the simulated cell it did not write (issue 13): the budget
//! derived from the experiment's own error parameters (`uncertainty::simulated_cell`) predicts
//! the distribution of the hole errors that the simulated experiment produces (rendered
//! frames, the detector, calibration from a board image, the simulated robot), per axis and
//! as the 95 % circle, for both calibrations, within the sampling uncertainty of the run.
//!
//! `#[ignore]`d in debug builds, run by .ci/run's release step
//! (`cargo test --release --test uncertainty_model_vs_cell -- --include-ignored`).

use drillvision::measure::experiment::{self, ExperimentConfig};
use drillvision::uncertainty::report::{evaluate, Trials};
use drillvision::uncertainty::simulated_cell;
use drillvision::uncertainty::vision::CalibrationMethod;
use drillvision_uncertainty::MonteCarlo;

/// Seeds of the simulated experiment (six holes each).
const SEEDS: u64 = 40;

/// Every seed's runs.
fn simulate() -> Vec<Vec<experiment::HoleRun>> {
    let seeds: Vec<u64> = (1..=SEEDS).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = seeds
            .chunks(seeds.len().div_ceil(2))
            .map(|chunk| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|&seed| {
                            let cfg = ExperimentConfig {
                                seed,
                                ..ExperimentConfig::default()
                            };
                            experiment::run(&cfg).unwrap().0.runs
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    })
}

/// The true hole errors (drill frame X, Y, mm) of the iterative runs of `calibration` for
/// each seed, and the mean number of images per measurement.
fn observed(per_seed: &[Vec<experiment::HoleRun>], calibration: &str) -> (Vec<Vec<[f64; 2]>>, f64) {
    let mut images = Vec::new();
    let errors = per_seed
        .iter()
        .map(|runs| {
            runs.iter()
                .filter(|r| r.calibration.starts_with(calibration) && r.mode == "iterative")
                .map(|r| {
                    images.push(r.iterations as f64);
                    r.true_error_mm
                })
                .collect()
        })
        .collect();
    (errors, images.iter().sum::<f64>() / images.len() as f64)
}

/// The mean over seeds of a per-seed statistic and its standard error from the spread between
/// seeds (the six holes of a seed share its calibration and tool change, so they are not
/// independent; the seeds are).
fn clustered(per_seed: &[f64]) -> (f64, f64) {
    let k = per_seed.len() as f64;
    let mean = per_seed.iter().sum::<f64>() / k;
    let var = per_seed.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1.0);
    (mean, (var / k).sqrt())
}

/// README's figures of one calibration: observed u per axis, model u per axis (mm), the share
/// inside the model's 95 % circle (%), its radius (mm); each to its last stated digit.
struct Figures {
    observed_u: [f64; 2],
    model_u: [f64; 2],
    inside_percent: f64,
    r95: f64,
}

fn near(got: f64, want: f64, half_digit: f64, what: &str) {
    assert!(
        (got - want).abs() <= half_digit + 1e-12,
        "{what}: {got} vs README's {want}"
    );
}

fn check(
    per_seed: &[Vec<experiment::HoleRun>],
    calibration: CalibrationMethod,
    name: &str,
    readme: Figures,
) {
    let (errors, images) = observed(per_seed, name);
    let budget = simulated_cell::budget(
        &ExperimentConfig::default(),
        calibration,
        images.round() as u32,
    )
    .unwrap();
    let e = evaluate(
        &budget,
        "<simulated cell>",
        b"",
        &Trials::Fixed(200_000),
        &MonteCarlo {
            seed: 7,
            threads: 2,
        },
        &|_| {},
    )
    .unwrap();
    let m = &e.primary;
    let u = [m.guf.standard_uncertainty[0], m.guf.standard_uncertainty[1]];
    let r95 = m.xy.circle_radius;
    // Observed variance per axis: the mean square error (the model's errors have zero
    // expectation), averaged over seeds.
    for axis in 0..2 {
        let ms: Vec<f64> = errors
            .iter()
            .map(|h| h.iter().map(|e| e[axis] * e[axis]).sum::<f64>() / h.len() as f64)
            .collect();
        let (var, se) = clustered(&ms);
        eprintln!(
            "{name} axis {axis}: observed u = {:.4} mm (variance {var:.3e} +- {se:.1e}), model u = {:.4} mm",
            var.sqrt(),
            u[axis]
        );
        near(var.sqrt(), readme.observed_u[axis], 5e-5, "observed u");
        near(u[axis], readme.model_u[axis], 5e-5, "model u");
        assert!(
            (var - u[axis] * u[axis]).abs() <= 3.0 * se,
            "{name}, axis {axis}: observed variance {var:.3e} +- {se:.1e}, model {:.3e}",
            u[axis] * u[axis]
        );
    }
    // The model's 95 % circle holds 95 % of the simulated holes. The spread between seeds
    // understates the standard error of a rare event's share (a seed with a hole outside is
    // rare), so it is floored at the binomial one under the model (p = 0.95) with the seeds as
    // the independent draws when the error is mostly the session's (the conventional
    // calibration's Abbe term is one draw per calibration), with the holes otherwise.
    let inside: Vec<f64> = errors
        .iter()
        .map(|h| h.iter().filter(|e| e[0].hypot(e[1]) <= r95).count() as f64 / h.len() as f64)
        .collect();
    let (frac, se) = clustered(&inside);
    let draws = match calibration {
        CalibrationMethod::Conventional => SEEDS as f64,
        CalibrationMethod::Direct => inside.len() as f64 * errors[0].len() as f64,
    };
    let se = se.max((0.95 * 0.05 / draws).sqrt());
    eprintln!(
        "{name}: {:.1} % of the holes inside the model's 95 % circle r = {r95:.4} mm (+- {:.1} %)",
        100.0 * frac,
        100.0 * se
    );
    near(100.0 * frac, readme.inside_percent, 0.05, "share inside");
    near(r95, readme.r95, 5e-5, "r95");
    assert!(
        (frac - 0.95).abs() <= 3.0 * se,
        "{name}: {frac} of the holes inside r95 = {r95} (+- {se})"
    );
}

//= spec/uncertainty.md#model-against-the-simulated-cell
//= type=test
//# The budget derived from the simulated cell's error parameters MUST predict the per-axis
//# standard deviation of the simulated hole errors and the share of them inside its 95 %
//# circle, for both calibrations, within three standard errors of the simulated run.
#[test]
#[ignore = "release: 40 seeds of the simulated experiment (.ci/run's release step)"]
fn the_budget_predicts_the_simulated_cells_hole_errors_under_both_calibrations() {
    let runs = simulate();
    // The figures of README.md ("The budget against the simulated cell").
    check(
        &runs,
        CalibrationMethod::Direct,
        "camera-tcp",
        Figures {
            observed_u: [0.0394, 0.0276],
            model_u: [0.0406, 0.0273],
            inside_percent: 96.3,
            r95: 0.0865,
        },
    );
    check(
        &runs,
        CalibrationMethod::Conventional,
        "camera-cs",
        Figures {
            observed_u: [0.1261, 0.1398],
            model_u: [0.1414, 0.1381],
            inside_percent: 98.8,
            r95: 0.3410,
        },
    );
}
