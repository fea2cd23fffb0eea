//! Evaluation of a vision budget (GUM framework and Monte Carlo, with the conventional
//! calibration beside it), its text/JSON presentation, the Markdown + SVG report, and the
//! shard files of a campaign split over machines.

use super::bivariate::{summarise_xy, BivariateSummary};
use super::gum::{budget_rows, gum_framework, validate, BudgetRow, GufResult, Validation};
use super::montecarlo::{AdaptiveConfig, AdaptiveStep, MonteCarlo, Samples};
use super::summary::{fraction_at_most, summarise, ScalarSummary};
use super::vision::{Budget, CalibrationMethod, OUTPUTS};
use super::{BudgetError, UncertaintyError};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::Path;

/// The paper's Table 1 distances (mm), holes 1-6.
pub const TABLE1_MM: [f64; 6] = [0.084, 0.077, 0.079, 0.108, 0.115, 0.141];

/// The per-axis standard deviation σ that the six Table 1 distances imply if they are the
/// radii of an isotropic zero-mean bivariate normal (Rayleigh maximum likelihood,
/// σ² = Σ d² / (2n)), and its 95 % confidence interval from χ² with 2n = 12 degrees of freedom
/// (quantiles 4.404 and 23.337, standard tables): `(σ, σ_low, σ_high)` in mm.
pub fn table1_rayleigh_sigma() -> (f64, f64, f64) {
    let ss: f64 = TABLE1_MM.iter().map(|d| d * d).sum();
    let n = TABLE1_MM.len() as f64;
    (
        (ss / (2.0 * n)).sqrt(),
        (ss / 23.337).sqrt(),
        (ss / 4.404).sqrt(),
    )
}

/// The requirement the paper quotes for aircraft assembly: ±0.5 mm.
pub const REQUIREMENT_MM: f64 = 0.5;

/// The most Monte Carlo trials per calibration method one evaluation runs (`--trials`, the
/// adaptive procedure's ceiling, a campaign of shards). The samples take 64 bytes per trial
/// (8 outputs), 3.2 GB at the limit, and the summaries work on copies of
/// columns of them: memory grows linearly with the trials and is bounded by this limit.
pub const MAX_TRIALS: u64 = 50_000_000;

/// How many trials.
#[derive(Clone, Debug)]
pub enum Trials {
    /// A fixed number (JCGM 101 7.2).
    Fixed(u64),
    /// The adaptive procedure for this many significant digits (JCGM 101 7.9).
    Adaptive(u32),
}

/// The Monte Carlo results of one calibration method.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MethodResult {
    /// Which calibration.
    pub calibration: CalibrationMethod,
    /// GUM framework for the four outputs.
    pub guf: GufResult,
    /// Budget table of hole_error_x.
    pub budget_x: Vec<BudgetRow>,
    /// Budget table of hole_error_y.
    pub budget_y: Vec<BudgetRow>,
    /// Monte Carlo summaries of the four outputs.
    pub outputs: Vec<ScalarSummary>,
    /// The radial hole error |e|.
    pub radial: ScalarSummary,
    /// The radial verification distance |e + tracker| (Table 1's quantity).
    pub verified_radial: ScalarSummary,
    /// JCGM 102 summary of (e_x, e_y).
    pub xy: BivariateSummary,
    /// JCGM 101 clause 8 on e_x and e_y (n_dig = 2, symmetric intervals).
    pub validation: Vec<Validation>,
    /// Fraction of trials with |e + tracker| <= each Table 1 distance.
    pub table1_percentiles: Vec<f64>,
    /// P(|e| <= 0.5 mm).
    pub within_requirement: f64,
    /// The conformity assessment against the budget's tolerance radius (JCGM 106).
    pub conformity: super::conformity::Conformity,
}

/// A whole budget evaluation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BudgetEvaluation {
    /// The budget's title.
    pub title: String,
    /// The budget file name as given.
    pub budget_path: String,
    /// SHA-256 of the budget file's bytes.
    pub budget_sha256: String,
    /// The seed.
    pub seed: u64,
    /// M, trials per method.
    pub trials: u64,
    /// The adaptive record, when the adaptive procedure chose M.
    pub adaptive: Option<AdaptiveRecord>,
    /// The budget's own calibration method.
    pub primary: MethodResult,
    /// The other calibration method, same inputs and trials.
    pub alternative: MethodResult,
    /// The software version.
    pub software: String,
}

/// The record of the adaptive procedure.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AdaptiveRecord {
    /// n_dig.
    pub significant_digits: u32,
    /// M per block.
    pub block_size: u64,
    /// h.
    pub blocks: u64,
    /// Whether it stabilised before the ceiling.
    pub converged: bool,
    /// The checks after each block.
    pub history: Vec<AdaptiveStep>,
}

/// SHA-256 in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

fn other(c: CalibrationMethod) -> CalibrationMethod {
    match c {
        CalibrationMethod::Direct => CalibrationMethod::Conventional,
        CalibrationMethod::Conventional => CalibrationMethod::Direct,
    }
}

/// Runs the Monte Carlo trials `range` of both calibration methods: 8 values per trial
/// (the budget's method's four outputs, then the other method's four).
pub fn simulate_both(
    budget: &Budget,
    mc: &MonteCarlo,
    range: std::ops::Range<u64>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Samples, BudgetError> {
    //= spec/uncertainty.md#report
    //# Both calibration methods MUST be evaluated on the same trials, that is on the same draws
    //# of every input.
    let inputs = budget.input_set();
    let m1 = budget.model()?;
    let m2 = budget
        .with_calibration(other(budget.model.calibration))
        .model()?;
    let n = range.end - range.start;
    let s1 = mc.simulate(&m1, &inputs, range.clone(), &|k| progress(k / 2))?;
    let s2 = mc.simulate(&m2, &inputs, range.clone(), &|k| progress(n / 2 + k / 2))?;
    let mut values = Vec::with_capacity(s1.values.len() * 2);
    for (a, b) in s1.values.chunks_exact(4).zip(s2.values.chunks_exact(4)) {
        values.extend_from_slice(a);
        values.extend_from_slice(b);
    }
    Ok(Samples {
        outputs: 8,
        first_trial: range.start,
        values,
    })
}

/// Evaluates a budget: GUF and Monte Carlo for the budget's calibration and the other one.
/// With `Trials::Adaptive` the number of trials is chosen on the budget's method and the
/// alternative is run with the same number.
pub fn evaluate(
    budget: &Budget,
    budget_path: &str,
    budget_bytes: &[u8],
    trials: &Trials,
    mc: &MonteCarlo,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<BudgetEvaluation, BudgetError> {
    let (samples, adaptive) = match *trials {
        Trials::Fixed(m) => (simulate_both(budget, mc, 0..m, progress)?, None),
        Trials::Adaptive(digits) => {
            let mut cfg = AdaptiveConfig::new(digits);
            cfg.coverage = budget.model.coverage;
            cfg.max_trials = MAX_TRIALS;
            let run = mc.adaptive(&budget.model()?, &budget.input_set(), &cfg, progress)?;
            let m = run.samples.trials() as u64;
            let rec = AdaptiveRecord {
                significant_digits: digits,
                block_size: run.block_size,
                blocks: run.blocks,
                converged: run.converged,
                history: run.history,
            };
            (simulate_both(budget, mc, 0..m, &|_| {})?, Some(rec))
        }
    };
    let mut e = from_samples(budget, budget_path, budget_bytes, mc.seed, &samples)?;
    e.adaptive = adaptive;
    Ok(e)
}

/// Builds the evaluation from the 8-value samples of [`simulate_both`] (also the merge of
/// shards).
pub fn from_samples(
    budget: &Budget,
    budget_path: &str,
    budget_bytes: &[u8],
    seed: u64,
    samples: &Samples,
) -> Result<BudgetEvaluation, BudgetError> {
    if samples.outputs != 8 {
        return Err(BudgetError::Shard(format!(
            "expected 8 values per trial, found {}",
            samples.outputs
        )));
    }
    let primary = method_result(budget, budget.model.calibration, samples, 0)?;
    let alt_budget = budget.with_calibration(other(budget.model.calibration));
    let alternative = method_result(&alt_budget, alt_budget.model.calibration, samples, 4)?;
    Ok(BudgetEvaluation {
        title: budget.title.clone(),
        budget_path: budget_path.to_string(),
        budget_sha256: sha256_hex(budget_bytes),
        seed,
        trials: samples.trials() as u64,
        adaptive: None,
        primary,
        alternative,
        software: crate::SOFTWARE_VERSION.to_string(),
    })
}

fn method_result(
    budget: &Budget,
    calibration: CalibrationMethod,
    samples: &Samples,
    offset: usize,
) -> Result<MethodResult, BudgetError> {
    let p = budget.model.coverage;
    let model = budget.model()?;
    let inputs = budget.input_set();
    let guf = gum_framework(&model, &inputs, p)?;
    let names = budget.names();
    let units = budget.units();
    let cols: Vec<Vec<f64>> = (0..4).map(|j| samples.column(offset + j)).collect();
    let outputs = cols
        .iter()
        .map(|c| summarise(c, p))
        .collect::<Result<Vec<_>, _>>()?;
    //= spec/uncertainty.md#report
    //# For each calibration method the report MUST give the mean radial hole error |e| over the
    //# trials, the radius of the circle about the origin that holds the coverage probability of
    //# the (e_x, e_y) values, and the fraction of trials with |e| at most 0.5 mm.
    //= spec/uncertainty.md#report
    //# For each calibration method the report MUST give the mean and the probabilistically
    //# symmetric coverage interval of the predicted Table 1 distance |e + τ|, and for each Table 1
    //# distance the fraction of trials with |e + τ| at most that distance.
    let radial_v: Vec<f64> = cols[0]
        .iter()
        .zip(&cols[1])
        .map(|(x, y)| x.hypot(*y))
        .collect();
    let verified_v: Vec<f64> = cols[2]
        .iter()
        .zip(&cols[3])
        .map(|(x, y)| x.hypot(*y))
        .collect();
    let xy = summarise_xy(
        &cols[0],
        &cols[1],
        p,
        Some(budget.model.tolerance_radius_mm),
    )?;
    let validation = (0..2)
        .map(|i| {
            validate(
                guf.interval(i),
                guf.standard_uncertainty[i],
                outputs[i].symmetric,
                2,
            )
        })
        .collect();
    let (guf_cov, inspection_cov) = super::conformity::covariances_from_guf(&guf.output_covariance);
    let conformity = super::conformity::assess(
        &cols[0],
        &cols[1],
        [guf.estimate[0], guf.estimate[1]],
        guf_cov,
        inspection_cov,
        budget.model.tolerance_radius_mm,
        super::conformity::DEFAULT_CONSUMER_RISK,
    );
    Ok(MethodResult {
        conformity,
        calibration,
        budget_x: budget_rows(&guf, &inputs, &names, &units, 0),
        budget_y: budget_rows(&guf, &inputs, &names, &units, 1),
        table1_percentiles: TABLE1_MM
            .iter()
            .map(|d| fraction_at_most(&verified_v, *d))
            .collect(),
        within_requirement: fraction_at_most(&radial_v, REQUIREMENT_MM),
        radial: summarise(&radial_v, p)?,
        verified_radial: summarise(&verified_v, p)?,
        guf,
        outputs,
        xy,
        validation,
    })
}

fn cal_name(c: CalibrationMethod) -> &'static str {
    match c {
        CalibrationMethod::Direct => "direct camera-TCP calibration (eq. 5)",
        CalibrationMethod::Conventional => "conventional hand-eye calibration (eq. 4)",
    }
}

/// The GUM budget table of one output as fixed-width text (snapshot-tested).
pub fn budget_table(rows: &[BudgetRow], output: &str, guf: &GufResult, i: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<24} {:>5} {:>12} {:>11} {:<22} {:>11} {:>11} {:>7}",
        "quantity", "unit", "estimate", "u(x)", "distribution", "c", "|c| u / mm", "share"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<24} {:>5} {:>12.4e} {:>11.3e} {:<22} {:>11.3e} {:>11.3e} {:>6.1}%",
            r.quantity,
            r.unit,
            r.estimate,
            r.standard_uncertainty,
            r.distribution,
            r.sensitivity,
            r.contribution,
            100.0 * r.share
        );
    }
    let nu = guf.effective_dof[i];
    let _ = writeln!(
        s,
        "{output}: y = {:.6} mm, u_c = {:.6} mm, nu_eff = {}, k = {:.3}, U({:.0} %) = {:.6} mm (sensitivities: {:?})",
        guf.estimate[i],
        guf.standard_uncertainty[i],
        if nu.is_finite() { format!("{nu:.1}") } else { "inf".into() },
        guf.coverage_factor[i],
        100.0 * guf.coverage,
        guf.expanded_uncertainty[i],
        guf.sensitivity_source
    );
    s
}

/// What the effective degrees of freedom printed beside u_c are, and where they hold
/// (spec/uncertainty.md, "Statements of the report").
pub const WELCH_SATTERTHWAITE_NOTE: &str = "nu_eff: Welch-Satterthwaite over the inputs with \
finite degrees of freedom (student_t), u_c from the full covariance; correlated inputs can only \
be normal (nu = inf): their covariance enters u_c and nothing else, so the formula's diagonal \
sum is its correct form here (correlated inputs with finite nu, which a budget file cannot \
state, would need a generalisation such as Willink's)";

/// The estimator the budget's calibration inputs model, and the correlation it creates
/// (spec/uncertainty.md, "Statements of the report").
pub const ESTIMATOR_NOTE: &str = "calibration inputs: they model the paper's estimator \
(eqs. 9-13: x0, y0 from hole 5, alpha from holes 5 and 6, k from the adjacent pairs; \
`calibrate --method paper`), whose hole-5 noise enters both y0 and alpha (the shipped budget \
correlates calib_alpha and calib_centre_noise_v, r = -1/sqrt(2)); `drillvision calibrate` \
defaults to the least-squares fit of all nine centres, whose uncertainties are smaller (its \
covariance is in calibration.json): for such a calibration these inputs are conservative";

fn method_text(s: &mut String, m: &MethodResult, p: f64) {
    let _ = writeln!(s, "== {} ==", cal_name(m.calibration));
    let _ = writeln!(s, "-- GUM budget, {} --", OUTPUTS[0]);
    s.push_str(&budget_table(&m.budget_x, OUTPUTS[0], &m.guf, 0));
    let _ = writeln!(s, "-- GUM budget, {} --", OUTPUTS[1]);
    s.push_str(&budget_table(&m.budget_y, OUTPUTS[1], &m.guf, 1));
    //= spec/uncertainty.md#statements-of-the-report
    //# Where the report prints the effective degrees of freedom it MUST say what they are
    //# computed over and when that form holds.
    let _ = writeln!(s, "{WELCH_SATTERTHWAITE_NOTE}.");
    let _ = writeln!(s, "-- Monte Carlo (JCGM 101/102) --");
    for (j, o) in m.outputs.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:<13} y = {:+.6} mm  u = {:.6} mm  {:.0} % symmetric [{:+.6}, {:+.6}]  shortest [{:+.6}, {:+.6}]",
            OUTPUTS[j],
            o.estimate,
            o.standard_uncertainty,
            100.0 * p,
            o.symmetric.low,
            o.symmetric.high,
            o.shortest.low,
            o.shortest.high
        );
    }
    for (j, v) in m.validation.iter().enumerate() {
        let _ =
            writeln!(
            s,
            "GUF validation ({}, n_dig = {}): d_low = {:.2e}, d_high = {:.2e}, delta = {:.1e}: {}",
            OUTPUTS[j],
            v.significant_digits,
            v.d_low,
            v.d_high,
            v.tolerance,
            if v.validated { "validated" } else { "NOT validated" }
        );
    }
    let xy = &m.xy;
    let _ = writeln!(
        s,
        "XY error: covariance [[{:.3e}, {:.3e}], [{:.3e}, {:.3e}]] mm^2, r = {:+.3}",
        xy.covariance[0][0],
        xy.covariance[0][1],
        xy.covariance[1][0],
        xy.covariance[1][1],
        xy.correlation
    );
    let _ = writeln!(
        s,
        "{:.0} % coverage ellipse: k_p = {:.4}, semi-axes {:.4} / {:.4} mm at {:.1} deg; coverage circle radius {:.4} mm",
        100.0 * p,
        xy.ellipse.k_p,
        xy.ellipse.semi_axes[0],
        xy.ellipse.semi_axes[1],
        xy.ellipse.angle.to_degrees(),
        xy.circle_radius
    );
    let _ = writeln!(
        s,
        "radial hole error |e|: mean {:.4} mm, {:.0} % shortest [{:.4}, {:.4}] mm; P(|e| <= {} mm) = {:.6}",
        m.radial.estimate,
        100.0 * p,
        m.radial.shortest.low,
        m.radial.shortest.high,
        REQUIREMENT_MM,
        m.within_requirement
    );
    let _ = writeln!(
        s,
        "predicted Table 1 distance |e + tracker|: mean {:.4} mm, {:.0} % symmetric [{:.4}, {:.4}] mm",
        m.verified_radial.estimate,
        100.0 * p,
        m.verified_radial.symmetric.low,
        m.verified_radial.symmetric.high
    );
    let pct: Vec<String> = TABLE1_MM
        .iter()
        .zip(&m.table1_percentiles)
        .map(|(d, q)| format!("{d:.3} mm -> {:.1} %", 100.0 * q))
        .collect();
    let _ = writeln!(
        s,
        "Table 1 distances as percentiles of the prediction: {}",
        pct.join(", ")
    );
    s.push_str(&conformity_text(&m.conformity));
}

/// Sets the specific consumer's risk of both methods' conformity assessments (the decision and
/// the acceptance limit; the probabilities do not change).
pub fn set_consumer_risk(e: &mut BudgetEvaluation, risk: f64) {
    for m in [&mut e.primary, &mut e.alternative] {
        let (_, inspection) = super::conformity::covariances_from_guf(&m.guf.output_covariance);
        m.conformity = m.conformity.with_risk(risk, inspection);
    }
}

/// The conformity lines of one method's text report.
pub fn conformity_text(c: &super::conformity::Conformity) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "conformity (JCGM 106), true-position tolerance radius {} mm: p_c = {:.6} (Monte Carlo: {}), p_c = {:.6} (GUF normal; 1 - p_c = {:.3e})",
        c.tolerance_radius_mm,
        c.probability_mc,
        c.mc_nonconformity_text(),
        c.probability_guf,
        c.nonconformity_guf
    );
    let _ = writeln!(
        s,
        "decision at a specific consumer's risk of {}: {} (rule: conforms when 1 - p_c <= the risk)",
        c.consumer_risk,
        if c.conforms { "CONFORMS" } else { "DOES NOT CONFORM" }
    );
    match (c.acceptance_radius_mm, c.guard_band_mm) {
        (Some(a), Some(g)) => {
            let _ = writeln!(
                s,
                "inspection acceptance limit: accept a hole measured within {a:.4} mm of nominal (guard band {g:.4} mm; inspection u = {:.4} / {:.4} mm per axis)",
                c.inspection_u_mm[0], c.inspection_u_mm[1]
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "inspection acceptance limit: none (inspection u = {:.4} / {:.4} mm per axis is too large for this risk)",
                c.inspection_u_mm[0], c.inspection_u_mm[1]
            );
        }
    }
    s
}

/// The whole evaluation as text (the CLI's `--format text`).
pub fn text_report(e: &BudgetEvaluation) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", e.title);
    let _ = writeln!(
        s,
        "budget {} (sha256 {}), seed {}, {} trials per method, {}",
        e.budget_path, e.budget_sha256, e.seed, e.trials, e.software
    );
    if let Some(a) = &e.adaptive {
        let _ = writeln!(
            s,
            "adaptive procedure (JCGM 101 7.9.4): n_dig = {}, {} blocks of {} trials, {}",
            a.significant_digits,
            a.blocks,
            a.block_size,
            if a.converged {
                "stabilised"
            } else {
                "NOT stabilised (trial ceiling)"
            }
        );
    }
    let p = e.primary.guf.coverage;
    //= spec/uncertainty.md#statements-of-the-report
    //# The report MUST say which calibration estimator the budget's calibration inputs model and
    //# which one the calibrate command uses by default.
    let _ = writeln!(s, "{ESTIMATOR_NOTE}.");
    method_text(&mut s, &e.primary, p);
    let _ = writeln!(s);
    method_text(&mut s, &e.alternative, p);
    s
}

/// SVG histogram of the radial errors with the Table 1 distances marked (axes, ticks, units,
/// legend: [`super::html::histogram_chart`]).
pub fn histogram_svg(m: &MethodResult) -> String {
    super::html::histogram_chart(m, "hist")
}

/// SVG scatter of (a subsample of) the XY errors with the coverage ellipse, the coverage
/// circle and the tolerance circle ([`super::html::scatter_chart`]).
pub fn ellipse_svg(m: &MethodResult, samples: &Samples, offset: usize) -> String {
    super::html::scatter_chart(m, samples, offset, "xy")
}

/// SVG of the adaptive procedure's convergence: 2 s of each statistic vs δ, per block
/// ([`super::html::convergence_chart`]).
pub fn convergence_svg(a: &AdaptiveRecord) -> String {
    super::html::convergence_chart(a, "conv")
}

/// SVG bar chart of the contributions to e_x and e_y ([`super::html::contributions_chart`]).
pub fn contributions_svg(m: &MethodResult) -> String {
    super::html::contributions_chart(m, "contrib")
}

fn md_budget(s: &mut String, rows: &[BudgetRow]) {
    s.push_str("| quantity | unit | estimate | u(x) | distribution | c | \\|c\\| u / mm | share of u² |\n|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4e} | {:.3e} | {} | {:.3e} | {:.3e} | {:.1} % |",
            r.quantity,
            r.unit,
            r.estimate,
            r.standard_uncertainty,
            r.distribution,
            r.sensitivity,
            r.contribution,
            100.0 * r.share
        );
    }
}

/// Writes the report (report.md, report.html, histogram.svg, contributions.svg, ellipse.svg,
/// ellipse_alternative.svg, convergence.svg when adaptive, results.json) into `dir`, each file
/// atomically.
pub fn write_report(
    dir: &Path,
    e: &BudgetEvaluation,
    samples: &Samples,
    budget: &Budget,
) -> Result<(), BudgetError> {
    let io = |path: &Path, source: std::io::Error| BudgetError::Io {
        path: path.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(|err| io(dir, err))?;
    let put = |name: &str, text: &str| {
        let p = dir.join(name);
        crate::atomic_file::write(&p, text.as_bytes()).map_err(|err| io(&p, err))
    };
    put("histogram.svg", &histogram_svg(&e.primary))?;
    put("contributions.svg", &contributions_svg(&e.primary))?;
    put("report.html", &super::html::html_report(e, samples, budget))?;
    put("ellipse.svg", &ellipse_svg(&e.primary, samples, 0))?;
    put(
        "ellipse_alternative.svg",
        &ellipse_svg(&e.alternative, samples, 4),
    )?;
    if let Some(a) = &e.adaptive {
        put("convergence.svg", &convergence_svg(a))?;
    }
    let json = serde_json::to_string_pretty(e).map_err(|err| UncertaintyError::Setting {
        setting: "report",
        message: err.to_string(),
    })?;
    put("results.json", &json)?;
    let mut s = String::new();
    let p = e.primary.guf.coverage;
    let _ = writeln!(s, "# Uncertainty report: {}\n", e.title);
    let _ = writeln!(
        s,
        "- budget file: `{}`, SHA-256 `{}`",
        e.budget_path, e.budget_sha256
    );
    let _ = writeln!(
        s,
        "- seed {}, {} Monte Carlo trials per calibration method",
        e.seed, e.trials
    );
    let _ = writeln!(s, "- software: {}", e.software);
    let _ = writeln!(s, "- model: `spec/uncertainty.md`; engine: `spec/montecarlo.md` (JCGM 101:2008, JCGM 102:2011)");
    let _ = writeln!(
        s,
        "- measurement mode {:?}, {} iterations; coverage probability {p}",
        budget.model.mode, budget.model.iterations
    );
    let corr: Vec<String> = budget
        .correlations
        .iter()
        .map(|c| format!("r({}, {}) = {}", c.a, c.b, c.r))
        .collect();
    let _ = writeln!(
        s,
        "- correlations: {}",
        if corr.is_empty() {
            "none".to_string()
        } else {
            corr.join(", ")
        }
    );
    let _ = writeln!(s, "- {ESTIMATOR_NOTE}");
    let _ = writeln!(s, "- {WELCH_SATTERTHWAITE_NOTE}\n");
    let _ = writeln!(s, "## Prediction vs the paper\n");
    s.push_str("| | direct (eq. 5) | conventional (eq. 4) |\n|---|---|---|\n");
    let (d, c) = if e.primary.calibration == CalibrationMethod::Direct {
        (&e.primary, &e.alternative)
    } else {
        (&e.alternative, &e.primary)
    };
    let row = |s: &mut String, name: &str, f: &dyn Fn(&MethodResult) -> String| {
        let _ = writeln!(s, "| {name} | {} | {} |", f(d), f(c));
    };
    row(&mut s, "u(e_x), u(e_y) / mm (MC)", &|m| {
        format!(
            "{:.4}, {:.4}",
            m.outputs[0].standard_uncertainty, m.outputs[1].standard_uncertainty
        )
    });
    row(&mut s, "mean radial error / mm", &|m| {
        format!("{:.4}", m.radial.estimate)
    });
    row(
        &mut s,
        &format!("{:.0} % coverage circle radius / mm", 100.0 * p),
        &|m| format!("{:.4}", m.xy.circle_radius),
    );
    row(&mut s, "P(\\|e\\| <= 0.5 mm)", &|m| {
        format!("{:.6}", m.within_requirement)
    });
    row(&mut s, "predicted Table 1 distance, mean / mm", &|m| {
        format!("{:.4}", m.verified_radial.estimate)
    });
    row(
        &mut s,
        &format!(
            "predicted Table 1 distance, {:.0} % interval / mm",
            100.0 * p
        ),
        &|m| {
            format!(
                "[{:.4}, {:.4}]",
                m.verified_radial.symmetric.low, m.verified_radial.symmetric.high
            )
        },
    );
    let _ = writeln!(s, "\nPaper, Table 1 (laser tracker): 0.084, 0.077, 0.079, 0.108, 0.115, 0.141 mm (mean 0.1007 mm); requirement ±0.5 mm.");
    let pct: Vec<String> = TABLE1_MM
        .iter()
        .zip(&d.table1_percentiles)
        .map(|(x, q)| format!("{x:.3} mm at {:.1} %", 100.0 * q))
        .collect();
    let _ = writeln!(
        s,
        "Each measured distance as a percentile of the direct-calibration prediction: {}.\n",
        pct.join("; ")
    );
    let (sig, lo, hi) = table1_rayleigh_sigma();
    let _ = writeln!(
        s,
        "Read as radii of an isotropic zero-mean normal, the six distances give σ = {sig:.4} mm per axis (Rayleigh fit; 95 % confidence interval [{lo:.4}, {hi:.4}] mm from χ² with 12 degrees of freedom); the direct-calibration budget predicts σ(e + tracker) = {:.4} / {:.4} mm, the conventional one {:.4} / {:.4} mm.\n",
        d.outputs[2].standard_uncertainty,
        d.outputs[3].standard_uncertainty,
        c.outputs[2].standard_uncertainty,
        c.outputs[3].standard_uncertainty
    );
    let _ = writeln!(s, "## Conformity (JCGM 106)\n");
    for m in [&e.primary, &e.alternative] {
        let _ = writeln!(
            s,
            "- {}: {}",
            cal_name(m.calibration),
            conformity_text(&m.conformity)
                .trim_end()
                .replace('\n', "; ")
        );
    }
    s.push('\n');
    s.push_str(
        "![contributions](contributions.svg)\n\n![radial error](histogram.svg)\n\n![XY error and coverage regions](ellipse.svg)\n\n",
    );
    for m in [&e.primary, &e.alternative] {
        let _ = writeln!(s, "## GUM budget: {}\n", cal_name(m.calibration));
        for (i, rows) in [&m.budget_x, &m.budget_y].iter().enumerate() {
            let _ = writeln!(s, "### {}\n", OUTPUTS[i]);
            md_budget(&mut s, rows);
            let _ = writeln!(
                s,
                "\nu_c = {:.6} mm, ν_eff = {} (Welch-Satterthwaite: see the note at the top), k = {:.3}, U = {:.6} mm; Monte Carlo u = {:.6} mm, {:.0} % interval [{:.6}, {:.6}] mm; GUF {} (JCGM 101 clause 8, n_dig = 2, δ = {:.1e} mm).\n",
                m.guf.standard_uncertainty[i],
                if m.guf.effective_dof[i].is_finite() { format!("{:.1}", m.guf.effective_dof[i]) } else { "∞".into() },
                m.guf.coverage_factor[i],
                m.guf.expanded_uncertainty[i],
                m.outputs[i].standard_uncertainty,
                100.0 * p,
                m.outputs[i].symmetric.low,
                m.outputs[i].symmetric.high,
                if m.validation[i].validated { "validated" } else { "not validated" },
                m.validation[i].tolerance
            );
        }
    }
    if let Some(a) = &e.adaptive {
        let _ = writeln!(
            s,
            "## Adaptive procedure\n\nn_dig = {}, {} blocks of {} trials: {}.\n\n![convergence](convergence.svg)\n",
            a.significant_digits,
            a.blocks,
            a.block_size,
            if a.converged { "stabilised" } else { "not stabilised before the trial ceiling" }
        );
    }
    let _ = writeln!(
        s,
        "## Inputs\n\n| input | unit | distribution | source |\n|---|---|---|---|"
    );
    for i in &budget.inputs {
        let _ = writeln!(
            s,
            "| {} | {} | {:?} | {} |",
            i.name,
            i.unit,
            i.distribution,
            i.source.replace('|', "/")
        );
    }
    put("report.md", &s)
}

/// The header of a shard file (a JSON line followed by the little-endian f64 values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardHeader {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// SHA-256 of the budget file.
    pub budget_sha256: String,
    /// The seed.
    pub seed: u64,
    /// Trials of the whole campaign.
    pub total_trials: u64,
    /// 1-based shard index.
    pub shard: u64,
    /// Number of shards.
    pub shards: u64,
    /// First trial held.
    pub first_trial: u64,
    /// Trials held.
    pub trials: u64,
    /// Values per trial.
    pub outputs: usize,
    /// SHA-256 of the value bytes that follow the header line (set by [`shard_bytes`]).
    #[serde(default)]
    pub values_sha256: String,
}

/// The shard format tag (version 2: the header holds the checksum of the values).
pub const SHARD_FORMAT: &str = "drillvision-budget-shard/2";

/// Values per trial in a shard (the four outputs of both calibration methods).
pub const SHARD_OUTPUTS: usize = 8;

/// Serialises a shard; the header's `values_sha256` is set to the checksum of the values.
//= spec/uncertainty.md#shards
//# A shard file MUST carry in its header the SHA-256 of its value bytes.
pub fn shard_bytes(h: &ShardHeader, s: &Samples) -> Vec<u8> {
    let mut body = Vec::with_capacity(s.values.len() * 8);
    for v in &s.values {
        body.extend_from_slice(&v.to_le_bytes());
    }
    let h = ShardHeader {
        values_sha256: sha256_hex(&body),
        ..h.clone()
    };
    let mut out = serde_json::to_vec(&h).unwrap_or_default();
    out.push(b'\n');
    out.extend_from_slice(&body);
    out
}

/// The largest header line of a shard file, bytes.
const MAX_HEADER: usize = 4096;

/// Parses a shard, checking its format, its size, the checksum of its values and that every
/// value is finite; `path` names the file in errors.
pub fn parse_shard(bytes: &[u8], path: &str) -> Result<(ShardHeader, Samples), BudgetError> {
    let bad = |m: String| BudgetError::Shard(format!("{path}: {m}"));
    let nl = bytes
        .iter()
        .take(MAX_HEADER)
        .position(|b| *b == b'\n')
        .ok_or_else(|| bad("no header line (not a shard file?)".into()))?;
    let h: ShardHeader =
        serde_json::from_slice(&bytes[..nl]).map_err(|e| bad(format!("bad header: {e}")))?;
    if h.format != SHARD_FORMAT {
        return Err(bad(format!(
            "format `{}` is not `{SHARD_FORMAT}` (shards of another version: run them again)",
            h.format
        )));
    }
    if h.outputs != SHARD_OUTPUTS {
        return Err(bad(format!(
            "{} values per trial, expected {SHARD_OUTPUTS}",
            h.outputs
        )));
    }
    if h.total_trials > MAX_TRIALS {
        return Err(bad(format!(
            "a campaign of {} trials is more than the {MAX_TRIALS} this program runs",
            h.total_trials
        )));
    }
    if h.shard == 0
        || h.shard > h.shards
        || h.first_trial
            .checked_add(h.trials)
            .is_none_or(|e| e > h.total_trials)
    {
        return Err(bad(format!(
            "shard {}/{} with trials {}+{} of {} is not a part of a campaign",
            h.shard, h.shards, h.first_trial, h.trials, h.total_trials
        )));
    }
    let body = &bytes[nl + 1..];
    let expect = (h.trials as u128) * (h.outputs as u128) * 8;
    if body.len() as u128 != expect {
        return Err(bad(format!(
            "{} bytes of values, expected {expect} (truncated file?)",
            body.len()
        )));
    }
    //= spec/uncertainty.md#shards
    //# Merging MUST refuse a shard whose values do not match the checksum in its header, or
    //# that holds a non-finite value (naming the trial), before any report is written.
    let sum = sha256_hex(body);
    if sum != h.values_sha256 {
        return Err(bad(format!(
            "the values do not match the checksum in the header (sha256 {sum}, header {}): \
             the file is corrupted; run this shard again",
            if h.values_sha256.is_empty() {
                "none"
            } else {
                &h.values_sha256
            }
        )));
    }
    let mut values = Vec::with_capacity(body.len() / 8);
    for (k, c) in body.chunks_exact(8).enumerate() {
        let v = f64::from_le_bytes(c.try_into().expect("8 bytes"));
        if !v.is_finite() {
            return Err(bad(format!(
                "trial {} holds the non-finite value {v} (output {})",
                h.first_trial + (k / h.outputs) as u64,
                k % h.outputs
            )));
        }
        values.push(v);
    }
    Ok((
        h.clone(),
        Samples {
            outputs: h.outputs,
            first_trial: h.first_trial,
            values,
        },
    ))
}

/// Reads and parses a shard file: the header line first, then exactly the value bytes it
/// announces, so that a wrong file (or a device) is refused without reading more.
pub fn read_shard(path: &Path) -> Result<(ShardHeader, Samples), BudgetError> {
    use std::io::Read;
    let name = path.display().to_string();
    let io = |source: std::io::Error| BudgetError::Io {
        path: name.clone(),
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io)?;
    let mut head = Vec::with_capacity(MAX_HEADER);
    (&mut f)
        .take(MAX_HEADER as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    let nl = head
        .iter()
        .position(|b| *b == b'\n')
        .ok_or_else(|| BudgetError::Shard(format!("{name}: no header line (not a shard file?)")))?;
    let h: ShardHeader = serde_json::from_slice(&head[..nl])
        .map_err(|e| BudgetError::Shard(format!("{name}: bad header: {e}")))?;
    let body_len =
        (h.trials.min(MAX_TRIALS) as usize).saturating_mul(h.outputs.min(SHARD_OUTPUTS)) * 8;
    let mut bytes = head;
    f.take((nl + 1 + body_len + 1).saturating_sub(bytes.len()) as u64)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    parse_shard(&bytes, &name)
}

/// Merges shards (any order) into the samples of the whole campaign, checking that they come
/// from the same budget and seed and cover every trial exactly once.
pub fn merge_shards(
    mut shards: Vec<(ShardHeader, Samples)>,
    budget_sha256: &str,
) -> Result<(u64, Samples), BudgetError> {
    let Some(first) = shards.first().map(|s| s.0.clone()) else {
        return Err(BudgetError::Shard("no shard files given".into()));
    };
    for (h, _) in &shards {
        if h.budget_sha256 != budget_sha256 {
            return Err(BudgetError::Shard(format!(
                "shard {}/{} was made from another budget file (sha256 {})",
                h.shard, h.shards, h.budget_sha256
            )));
        }
        if h.seed != first.seed || h.total_trials != first.total_trials || h.shards != first.shards
        {
            return Err(BudgetError::Shard(format!(
                "shard {}/{} has seed {} and {} trials, shard {}/{} has seed {} and {} trials",
                h.shard,
                h.shards,
                h.seed,
                h.total_trials,
                first.shard,
                first.shards,
                first.seed,
                first.total_trials
            )));
        }
    }
    shards.sort_by_key(|s| s.0.first_trial);
    let mut it = shards.into_iter();
    let (_, mut all) = it.next().expect("non-empty");
    if all.first_trial != 0 {
        return Err(BudgetError::Shard(format!(
            "the first shard starts at trial {} (shard 1 missing?)",
            all.first_trial
        )));
    }
    for (_, s) in it {
        all.append(s)?;
    }
    if all.trials() as u64 != first.total_trials {
        return Err(BudgetError::Shard(format!(
            "the shards hold {} of {} trials (a shard is missing)",
            all.trials(),
            first.total_trials
        )));
    }
    Ok((first.seed, all))
}
