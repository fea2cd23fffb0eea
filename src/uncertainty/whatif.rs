//! What-if: one input's standard uncertainty, or one numeric model parameter, varied over a
//! range; at each value the budget's calibration method is evaluated (GUF and Monte Carlo on
//! the same seed) and the 95 % radius and the probability of conformity are tabulated
//! (spec/budget-evidence.md, "What-if").

use super::bivariate::summarise_xy;
use super::conformity::{assess, covariances_from_guf};
use super::gum::gum_framework;
use super::montecarlo::MonteCarlo;
use super::report::sha256_hex;
use super::vision::Budget;
use super::BudgetError;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// What is varied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The standard uncertainty of the named input (its distribution scaled about its mean).
    InputUncertainty(String),
    /// A numeric key of the budget's `[model]` table.
    Parameter(String),
}

/// One step of a what-if.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WhatIfRow {
    /// The value set (the standard uncertainty in the input's unit, or the parameter's value).
    pub value: f64,
    /// u_c(e_x), u_c(e_y) from the GUF (mm).
    pub guf_u_mm: [f64; 2],
    /// u(e_x), u(e_y) from the Monte Carlo values (mm).
    pub mc_u_mm: [f64; 2],
    /// Radius of the circle about the nominal position holding the coverage probability of
    /// the Monte Carlo values (mm).
    pub circle_radius_mm: f64,
    /// The probability of conformity from the Monte Carlo values.
    pub probability_mc: f64,
    /// The probability of conformity from the GUF normal approximation.
    pub probability_guf: f64,
    /// 1 - p_c from the GUF (accurate for small values).
    pub nonconformity_guf: f64,
    /// Whether the position conforms at the chosen risk (Monte Carlo).
    pub conforms: bool,
}

/// A whole what-if.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WhatIf {
    /// The budget file as given.
    pub budget_path: String,
    /// SHA-256 of its bytes.
    pub budget_sha256: String,
    /// What was varied.
    pub target: Target,
    /// Its unit.
    pub unit: String,
    /// The value in the budget file.
    pub budget_value: f64,
    /// Seed and trials per step (the same draws of the engine's streams at every step).
    pub seed: u64,
    /// Monte Carlo trials per step.
    pub trials: u64,
    /// Coverage probability of the circle.
    pub coverage: f64,
    /// The tolerance radius (mm).
    pub tolerance_radius_mm: f64,
    /// The specific consumer's risk of the decision.
    pub consumer_risk: f64,
    /// One row per value.
    pub rows: Vec<WhatIfRow>,
}

fn bad(path: &str, message: String) -> BudgetError {
    BudgetError::Budget {
        path: path.to_string(),
        message,
    }
}

/// The budget text with `target` set to `value` (the input's distribution scaled about its
/// mean to standard uncertainty `value`, or the model key set), and the budget's own value.
pub fn budget_with(
    text: &str,
    path: &str,
    target: &Target,
    value: f64,
) -> Result<(String, f64, String), BudgetError> {
    let (budget, _) = (Budget::from_toml_str(text, path)?, ());
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| bad(path, format!("not TOML: {e}")))?;
    if !value.is_finite() {
        return Err(bad(path, format!("what-if value {value} is not finite")));
    }
    match target {
        Target::Parameter(key) => {
            let model = table
                .get_mut("model")
                .and_then(|m| m.as_table_mut())
                .ok_or_else(|| bad(path, "no [model] table".into()))?;
            let old = model.get(key.as_str()).cloned().ok_or_else(|| {
                bad(
                    path,
                    format!(
                        "[model] has no key `{key}` (numeric keys: {})",
                        numeric_keys(text)
                    ),
                )
            })?;
            let (was, new) = match old {
                toml::Value::Float(f) => (f, toml::Value::Float(value)),
                toml::Value::Integer(i) => {
                    if value.fract() != 0.0 || value.abs() > 1e15 {
                        return Err(bad(
                            path,
                            format!("[model] {key} is an integer; {value} is not"),
                        ));
                    }
                    (i as f64, toml::Value::Integer(value as i64))
                }
                _ => {
                    return Err(bad(
                        path,
                        format!(
                            "[model] {key} is not a number (numeric keys: {})",
                            numeric_keys(text)
                        ),
                    ))
                }
            };
            model.insert(key.clone(), new);
            let unit = if key.ends_with("_mm") {
                "mm"
            } else if key.ends_with("_rad") {
                "rad"
            } else if key.ends_with("_mm_per_px") {
                "mm/px"
            } else {
                "1"
            };
            let out = toml::to_string(&table).map_err(|e| bad(path, e.to_string()))?;
            Ok((out, was, unit.to_string()))
        }
        Target::InputUncertainty(name) => {
            if value < 0.0 {
                return Err(bad(
                    path,
                    format!("a standard uncertainty of {value} is negative"),
                ));
            }
            let input = budget
                .inputs
                .iter()
                .find(|i| &i.name == name)
                .ok_or_else(|| bad(path, format!("no input `{name}` in the budget")))?;
            let u0 = input.distribution.standard_deviation();
            let inputs = table
                .get_mut("input")
                .and_then(|v| v.as_array_mut())
                .ok_or_else(|| bad(path, "no [[input]] tables".into()))?;
            let t = inputs
                .iter_mut()
                .filter_map(|v| v.as_table_mut())
                .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name.as_str()))
                .ok_or_else(|| bad(path, format!("no input `{name}` in the budget")))?;
            let get = |t: &toml::Table, k: &str| {
                t.get(k)
                    .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            };
            let dist = t
                .get("distribution")
                .and_then(|d| d.as_str())
                .unwrap_or("")
                .to_string();
            if u0 == 0.0 && dist != "normal" {
                return Err(bad(
                    path,
                    format!("input `{name}` has zero width: only a normal one can be given an uncertainty"),
                ));
            }
            let f = if u0 > 0.0 { value / u0 } else { 0.0 };
            match dist.as_str() {
                "normal" => {
                    t.insert("sd".into(), toml::Value::Float(value));
                }
                "student_t" => {
                    let s = get(t, "scale").unwrap_or(0.0);
                    t.insert("scale".into(), toml::Value::Float(s * f));
                }
                _ => {
                    let (a, b) = (get(t, "a").unwrap_or(0.0), get(t, "b").unwrap_or(0.0));
                    let mid = 0.5 * (a + b);
                    t.insert("a".into(), toml::Value::Float(mid + (a - mid) * f));
                    t.insert("b".into(), toml::Value::Float(mid + (b - mid) * f));
                    if let Some(d) = get(t, "d") {
                        t.insert("d".into(), toml::Value::Float(d * f));
                    }
                }
            }
            let unit = input.unit.clone();
            let out = toml::to_string(&table).map_err(|e| bad(path, e.to_string()))?;
            Ok((out, u0, unit))
        }
    }
}

fn numeric_keys(text: &str) -> String {
    let t: toml::Table = toml::from_str(text).unwrap_or_default();
    t.get("model")
        .and_then(|m| m.as_table())
        .map(|m| {
            m.iter()
                .filter(|(_, v)| v.is_float() || v.is_integer())
                .map(|(k, _)| k.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default()
}

/// `steps` equally spaced values from `from` to `to` (both included; one value if steps = 1).
pub fn linspace(from: f64, to: f64, steps: usize) -> Vec<f64> {
    match steps {
        0 => Vec::new(),
        1 => vec![from],
        n => (0..n)
            .map(|k| from + (to - from) * k as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// Runs the what-if: at each value the budget's calibration method, GUF and `trials` Monte
/// Carlo trials of seed `mc.seed` (the same draws at every step).
//= spec/budget-evidence.md#what-if
//# At each value the what-if MUST evaluate the budget with only the varied input or parameter
//# changed, on the same seed and number of trials, and give the GUF standard uncertainties, the
//# coverage circle's radius and the probability of conformity from Monte Carlo and from the GUF.
#[allow(clippy::too_many_arguments)]
pub fn what_if(
    text: &str,
    path: &str,
    target: &Target,
    values: &[f64],
    trials: u64,
    mc: &MonteCarlo,
    risk: f64,
) -> Result<WhatIf, BudgetError> {
    let base = Budget::from_toml_str(text, path)?;
    let mut rows = Vec::with_capacity(values.len());
    let mut budget_value = f64::NAN;
    let mut unit = String::new();
    for &v in values {
        let (t, was, u) = budget_with(text, path, target, v)?;
        budget_value = was;
        unit = u;
        let b = Budget::from_toml_str(&t, path)?;
        let model = b.model()?;
        let inputs = b.input_set();
        let p = b.model.coverage;
        let guf = gum_framework(&model, &inputs, p)?;
        let s = mc.simulate(&model, &inputs, 0..trials, &|_| {})?;
        let (x, y) = (s.column(0), s.column(1));
        let xy = summarise_xy(&x, &y, p, Some(b.model.tolerance_radius_mm))?;
        let (gc, ic) = covariances_from_guf(&guf.output_covariance);
        let c = assess(
            &x,
            &y,
            [guf.estimate[0], guf.estimate[1]],
            gc,
            ic,
            b.model.tolerance_radius_mm,
            risk,
        );
        let sd = |c: &[f64]| {
            let m = c.iter().sum::<f64>() / c.len() as f64;
            (c.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (c.len() as f64 - 1.0)).sqrt()
        };
        rows.push(WhatIfRow {
            value: v,
            guf_u_mm: [guf.standard_uncertainty[0], guf.standard_uncertainty[1]],
            mc_u_mm: [sd(&x), sd(&y)],
            circle_radius_mm: xy.circle_radius,
            probability_mc: c.probability_mc,
            probability_guf: c.probability_guf,
            nonconformity_guf: c.nonconformity_guf,
            conforms: c.conforms,
        });
    }
    Ok(WhatIf {
        budget_path: path.to_string(),
        budget_sha256: sha256_hex(text.as_bytes()),
        target: target.clone(),
        unit,
        budget_value,
        seed: mc.seed,
        trials,
        coverage: base.model.coverage,
        tolerance_radius_mm: base.model.tolerance_radius_mm,
        consumer_risk: risk,
        rows,
    })
}

fn target_name(t: &Target) -> String {
    match t {
        Target::InputUncertainty(n) => format!("u({n})"),
        Target::Parameter(n) => format!("[model] {n}"),
    }
}

/// The what-if as a text table.
pub fn what_if_text(w: &WhatIf) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "what-if: {} from the budget's {} {} (budget {}, sha256 {}), seed {}, {} trials per step, tolerance radius {} mm, consumer's risk {}",
        target_name(&w.target),
        w.budget_value,
        w.unit,
        w.budget_path,
        w.budget_sha256,
        w.seed,
        w.trials,
        w.tolerance_radius_mm,
        w.consumer_risk
    );
    let _ = writeln!(
        s,
        "{:>12} {:>10} {:>10} {:>12} {:>10} {:>10} {:>11} {:>9}",
        format!("value/{}", w.unit),
        "u_c(e_x)",
        "u_c(e_y)",
        format!("r{:.0}%/mm", 100.0 * w.coverage),
        "p_c MC",
        "p_c GUF",
        "1-p_c GUF",
        "decision"
    );
    for r in &w.rows {
        let _ = writeln!(
            s,
            "{:>12.6} {:>10.6} {:>10.6} {:>12.6} {:>10.6} {:>10.6} {:>11.3e} {:>9}",
            r.value,
            r.guf_u_mm[0],
            r.guf_u_mm[1],
            r.circle_radius_mm,
            r.probability_mc,
            r.probability_guf,
            r.nonconformity_guf,
            if r.conforms { "conforms" } else { "NOT" }
        );
    }
    s
}

/// The what-if as CSV (a header line, one line per value).
pub fn what_if_csv(w: &WhatIf) -> String {
    let mut s = String::from(
        "value,guf_u_x_mm,guf_u_y_mm,mc_u_x_mm,mc_u_y_mm,circle_radius_mm,p_conformity_mc,p_conformity_guf,nonconformity_guf,conforms\n",
    );
    for r in &w.rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{:e},{}",
            r.value,
            r.guf_u_mm[0],
            r.guf_u_mm[1],
            r.mc_u_mm[0],
            r.mc_u_mm[1],
            r.circle_radius_mm,
            r.probability_mc,
            r.probability_guf,
            r.nonconformity_guf,
            r.conforms
        );
    }
    s
}
