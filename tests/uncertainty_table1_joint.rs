//! Table 1 as one draw of six (issue 13): the paper's six holes share one calibration session,
//! so the shipped budget is compared with them as one session of six holes
//! (`uncertainty::table1_joint`), and README states what the data support.

use drillvision::measure::experiment::TABLE1_DISTANCES;
use drillvision::uncertainty::montecarlo::MonteCarlo;
use drillvision::uncertainty::table1_joint::{compare, Sharing};
use drillvision::uncertainty::vision::Budget;

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");
const SESSIONS: usize = 40_000;

#[test]
fn six_independent_holes_agree_with_the_single_hole_distribution_to_the_sixth_power() {
    // With nothing shared, P(all six >= d_min) = P(one >= d_min)^6; the single-hole share
    // comes from the engine's own Monte Carlo of the budget (another sampling route).
    let (budget, _) = Budget::load(PAPER).unwrap();
    let j = compare(
        &budget,
        &TABLE1_DISTANCES,
        Sharing::Independent,
        SESSIONS,
        11,
    )
    .unwrap();
    let s = MonteCarlo::new(5)
        .simulate(
            &budget.model().unwrap(),
            &budget.input_set(),
            0..200_000,
            &|_| {},
        )
        .unwrap();
    let (x, y) = (s.column(2), s.column(3));
    let one = x
        .iter()
        .zip(&y)
        .filter(|(a, b)| a.hypot(**b) >= 0.077)
        .count() as f64
        / x.len() as f64;
    let want = one.powi(6);
    // Binomial standard error of the joint share over the sessions, and of one^6 (delta method).
    let se = (want * (1.0 - want) / SESSIONS as f64).sqrt()
        + 6.0 * one.powi(5) * (one * (1.0 - one) / 200_000.0).sqrt();
    assert!(
        (j.p_min_at_least - want).abs() < 4.0 * se,
        "{} vs {want} +- {se}",
        j.p_min_at_least
    );
}

#[test]
fn sharing_the_session_widens_the_spread_of_the_mean_of_six() {
    let (budget, _) = Budget::load(PAPER).unwrap();
    let width = |s| {
        let j = compare(&budget, &TABLE1_DISTANCES, s, SESSIONS, 3).unwrap();
        j.mean_interval[1] - j.mean_interval[0]
    };
    let (ind, ses, shift) = (
        width(Sharing::Independent),
        width(Sharing::Session),
        width(Sharing::SessionAndShift),
    );
    assert!(ind < ses && ses < shift, "{ind} {ses} {shift}");
}

/// README's statements (section "Table 1, as one draw of six"): for each way of sharing, P(mean
/// of six >= Table 1's mean) and P(all six >= Table 1's smallest) in %, one decimal, and the
/// 95 % interval of the mean of six (mm, three decimals).
//= spec/uncertainty.md#table-1-as-one-draw-of-six
//= type=test
//# Table 1 MUST be compared with the model as one session of six holes that share the
//# per-session inputs, and the comparison MUST state the probability that six holes give a
//# mean distance at least Table 1's and that all six are at least as far as Table 1's nearest.
#[test]
fn the_readme_figures_of_the_joint_comparison() {
    let (budget, _) = Budget::load(PAPER).unwrap();
    let readme = [
        (Sharing::Independent, 24.6, 2.8, [0.054, 0.128]),
        (Sharing::Session, 24.9, 3.2, [0.053, 0.131]),
        (Sharing::SessionAndShift, 30.3, 14.8, [0.041, 0.167]),
    ];
    let got: Vec<_> = readme
        .iter()
        .map(|r| compare(&budget, &TABLE1_DISTANCES, r.0, 100_000, 1).unwrap())
        .collect();
    for ((s, ..), j) in readme.iter().zip(&got) {
        eprintln!("{s:?}: {j:?}");
    }
    for ((s, mean_pct, min_pct, interval), j) in readme.iter().zip(&got) {
        assert!(
            (100.0 * j.p_mean_at_least - mean_pct).abs() <= 0.05 + 1e-9,
            "{s:?}: {j:?}"
        );
        assert!(
            (100.0 * j.p_min_at_least - min_pct).abs() <= 0.05 + 1e-9,
            "{s:?}: {j:?}"
        );
        for (g, w) in j.mean_interval.iter().zip(interval) {
            assert!((g - w).abs() <= 5e-4 + 1e-12, "{s:?}: {j:?}");
        }
    }
}

#[test]
fn no_session_or_no_distance_is_an_error_not_a_panic() {
    let (budget, _) = Budget::load(PAPER).unwrap();
    assert!(compare(&budget, &TABLE1_DISTANCES, Sharing::Session, 0, 1).is_err());
    assert!(compare(&budget, &[], Sharing::Session, 10, 1).is_err());
}
