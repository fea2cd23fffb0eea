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

/// Arguments of `drillvision budget evidence`.
#[derive(Args, Debug)]
pub struct EvidenceArgs {
    /// Which data.
    #[command(subcommand)]
    pub data: EvidenceData,
}

/// The output option of each kind of evidence.
#[derive(Args, Debug)]
pub struct EvidenceOutput {
    /// Output format (toml: only the budget entries, to paste).
    #[arg(long, value_enum, default_value_t = EvidenceFormat::Text)]
    pub format: EvidenceFormat,
}

/// Output format of `budget evidence`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum EvidenceFormat {
    /// The evaluations, figures, notes and entries.
    Text,
    /// JSON.
    Json,
    /// The budget entries only.
    Toml,
}

/// The kinds of evidence.
#[derive(clap::Subcommand, Debug)]
pub enum EvidenceData {
    /// Detector repeatability from frames of a static hole (PNG/TIFF/PNM files, or simulated).
    Frames {
        /// The frames (at least 4), one hole each, camera and hole not moved.
        #[arg(required_unless_present = "simulate")]
        files: Vec<PathBuf>,
        /// Instead of files: this many simulated frames of one static hole.
        #[arg(long, value_name = "N", conflicts_with = "files")]
        simulate: Option<usize>,
        /// Seed of the simulated hole and noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Grey-level noise of the simulated frames (standard deviation, DN).
        #[arg(long, default_value_t = 2.0)]
        noise_dn: f64,
        /// A calibration file (calibration.json) for the repeatability in mm.
        #[arg(long)]
        calibration: Option<PathBuf>,
        #[command(flatten)]
        out: EvidenceOutput,
    },
    /// Repeatability of the measured deviation from repeated measurements in records XML.
    Records {
        /// The records file.
        file: PathBuf,
        /// The hole id (needed when the file holds several holes).
        #[arg(long)]
        hole: Option<u32>,
        /// A calibration file for k_x, k_y (default: --scale).
        #[arg(long, conflicts_with = "scale")]
        calibration: Option<PathBuf>,
        /// k in mm/px for the detector inputs' pixels when no calibration is given.
        #[arg(long, default_value_t = 0.0216)]
        scale: f64,
        #[command(flatten)]
        out: EvidenceOutput,
    },
    /// Robot repeatability RP and accuracy AP of one pose from an ISO 9283 table (CSV x_mm,y_mm,z_mm).
    Iso9283 {
        /// The CSV of attained positions, one row per cycle.
        file: PathBuf,
        /// The commanded position X,Y,Z in mm.
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        command: String,
        #[command(flatten)]
        out: EvidenceOutput,
    },
}

fn read_data(p: &std::path::Path) -> Result<Vec<u8>, CliError> {
    drillvision::input_file::read_bounded(p, drillvision::input_file::DATA_LIMIT)
        .map_err(|e| CliError::failed(format!("{}: {e}", p.display())))
}

fn scales(cal: &Option<PathBuf>) -> Result<Option<[f64; 2]>, CliError> {
    match cal {
        None => Ok(None),
        Some(p) => {
            let c = drillvision::calib::file::Calibration::load(p)
                .map_err(|e| CliError::failed(format!("{}: {e}", p.display())))?;
            Ok(Some([c.kx_mm_per_px, c.ky_mm_per_px]))
        }
    }
}

/// Runs `budget evidence`.
pub fn run_evidence(a: EvidenceArgs) -> Result<ExitCode, CliError> {
    use drillvision::uncertainty::evidence as ev;
    let format;
    let e = match a.data {
        EvidenceData::Frames {
            files,
            simulate,
            seed,
            noise_dn,
            calibration,
            out,
        } => {
            format = out.format;
            let k = scales(&calibration)?;
            let (frames, origin) = match simulate {
                Some(n) => {
                    if !(ev::MIN_OBSERVATIONS..=1000).contains(&n) {
                        return Err(CliError::usage(format!(
                            "--simulate {n}: expected {} to 1000 frames",
                            ev::MIN_OBSERVATIONS
                        )));
                    }
                    let (f, truth) =
                        ev::simulated_frames(n, seed, noise_dn).map_err(CliError::failed)?;
                    (
                        f,
                        format!(
                            "simulated (clean reference case of seed {seed}, {noise_dn} DN noise, true centre ({:.3}, {:.3}) px)",
                            truth[0], truth[1]
                        ),
                    )
                }
                None => {
                    let mut f = Vec::new();
                    for p in &files {
                        f.push((p.display().to_string(), read_data(p)?));
                    }
                    (f, "captured frames".to_string())
                }
            };
            let sha = ev::files_sha256(&frames);
            let centres = ev::detect_centres(&frames).map_err(CliError::failed)?;
            let names = if simulate.is_some() {
                Vec::new()
            } else {
                frames.iter().map(|f| f.0.clone()).collect()
            };
            ev::from_centres(&centres, k, names, sha, &origin).map_err(CliError::failed)?
        }
        EvidenceData::Records {
            file,
            hole,
            calibration,
            scale,
            out,
        } => {
            format = out.format;
            let k = match scales(&calibration)? {
                Some(k) => k,
                None => {
                    if !(scale.is_finite() && scale > 0.0) {
                        return Err(CliError::usage(format!(
                            "--scale {scale}: expected > 0 mm/px"
                        )));
                    }
                    [scale, scale]
                }
            };
            let bytes = read_data(&file)?;
            ev::from_records(&file.display().to_string(), &bytes, hole, k)
                .map_err(CliError::failed)?
        }
        EvidenceData::Iso9283 { file, command, out } => {
            format = out.format;
            let c: Vec<f64> = command
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    CliError::usage(format!("--command `{command}`: expected X,Y,Z in mm"))
                })?;
            if c.len() != 3 || c.iter().any(|v| !v.is_finite()) {
                return Err(CliError::usage(format!(
                    "--command `{command}`: expected three finite numbers X,Y,Z in mm"
                )));
            }
            let bytes = read_data(&file)?;
            ev::from_iso9283(&file.display().to_string(), &bytes, [c[0], c[1], c[2]])
                .map_err(CliError::failed)?
        }
    };
    match format {
        EvidenceFormat::Text => out!("{}", ev::evidence_text(&e)),
        EvidenceFormat::Toml => out!("{}", e.toml),
        EvidenceFormat::Json => outln!(
            "{}",
            serde_json::to_string_pretty(&e).map_err(CliError::failed)?
        ),
    }
    Ok(ExitCode::SUCCESS)
}
