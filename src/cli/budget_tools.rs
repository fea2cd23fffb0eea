//! `drillvision budget what-if` and `drillvision budget evidence`: the tools a team uses on
//! top of the budget (spec/budget-evidence.md).

use super::CliError;
use clap::{Args, ValueEnum};
use drillvision::uncertainty::montecarlo::MonteCarlo;
use drillvision::uncertainty::whatif::{linspace, what_if, what_if_csv, what_if_text, Target};
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format of the tools.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum TableFormat {
    /// A table for people.
    Text,
    /// JSON.
    Json,
    /// CSV with a header line.
    Csv,
}

/// Arguments of `drillvision budget what-if`.
#[derive(Args, Debug)]
pub struct WhatIfArgs {
    /// The budget file (TOML).
    pub budget: PathBuf,
    /// Vary this input's standard uncertainty (in the input's unit; its distribution is
    /// scaled about its mean).
    #[arg(
        long,
        value_name = "NAME",
        conflicts_with = "param",
        required_unless_present = "param"
    )]
    pub input: Option<String>,
    /// Vary this numeric key of the budget's [model] table instead.
    #[arg(long, value_name = "KEY")]
    pub param: Option<String>,
    /// First value.
    #[arg(long, allow_negative_numbers = true)]
    pub from: f64,
    /// Last value.
    #[arg(long, allow_negative_numbers = true)]
    pub to: f64,
    /// Number of values, both ends included (1-1000).
    #[arg(long, default_value_t = 5)]
    pub steps: usize,
    /// Monte Carlo trials per value (10000-10000000).
    #[arg(long, default_value_t = 100_000)]
    pub trials: u64,
    /// Seed (the same draws at every value).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The specific consumer's risk of the decision (JCGM 106).
    #[arg(long, default_value_t = drillvision::uncertainty::conformity::DEFAULT_CONSUMER_RISK)]
    pub consumer_risk: f64,
    /// Worker threads (do not change results).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    pub format: TableFormat,
}

/// Runs `budget what-if`.
pub fn run_what_if(a: WhatIfArgs) -> Result<ExitCode, CliError> {
    if a.steps == 0 || a.steps > 1000 {
        return Err(CliError::usage(format!(
            "--steps {}: expected 1 to 1000",
            a.steps
        )));
    }
    if !(10_000..=10_000_000).contains(&a.trials) {
        return Err(CliError::usage(format!(
            "--trials {}: expected 10000 to 10000000 per value",
            a.trials
        )));
    }
    if !(a.consumer_risk > 0.0 && a.consumer_risk < 1.0) {
        return Err(CliError::usage(format!(
            "--consumer-risk {}: expected a probability between 0 and 1 (exclusive)",
            a.consumer_risk
        )));
    }
    if !a.from.is_finite() || !a.to.is_finite() {
        return Err(CliError::usage("--from and --to must be finite numbers"));
    }
    let path = a.budget.display().to_string();
    let (_, bytes) = drillvision::uncertainty::vision::Budget::load(&path)?;
    let bytes = String::from_utf8(bytes).map_err(|e| CliError::failed(format!("{path}: {e}")))?;
    let target = match (&a.input, &a.param) {
        (Some(n), None) => Target::InputUncertainty(n.clone()),
        (None, Some(k)) => Target::Parameter(k.clone()),
        _ => return Err(CliError::usage("give one of --input NAME or --param KEY")),
    };
    let mut mc = MonteCarlo::new(a.seed);
    if let Some(t) = a.threads {
        if t == 0 {
            return Err(CliError::usage("--threads must be at least 1"));
        }
        mc = mc.with_threads(t);
    }
    let values = linspace(a.from, a.to, a.steps);
    let w = what_if(
        &bytes,
        &path,
        &target,
        &values,
        a.trials,
        &mc,
        a.consumer_risk,
    )
    .map_err(CliError::failed)?;
    match a.format {
        TableFormat::Text => out!("{}", what_if_text(&w)),
        TableFormat::Csv => out!("{}", what_if_csv(&w)),
        TableFormat::Json => outln!(
            "{}",
            serde_json::to_string_pretty(&w).map_err(CliError::failed)?
        ),
    }
    Ok(ExitCode::SUCCESS)
}
