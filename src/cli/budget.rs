//! `drillvision budget`: the GUM budget table and the Monte Carlo results of an uncertainty
//! budget file (spec/uncertainty.md), a report directory, and campaign shards.

use super::CliError;
use clap::{Args, ValueEnum};
use drillvision::uncertainty::montecarlo::{shard_range, MonteCarlo};
use drillvision::uncertainty::report::{
    evaluate, from_samples, merge_shards, read_shard, set_consumer_risk, sha256_hex, shard_bytes,
    simulate_both, text_report, write_report, ShardHeader, Trials, MAX_TRIALS, SHARD_FORMAT,
};
use drillvision::uncertainty::vision::Budget;
use drillvision::uncertainty::{BudgetError, UncertaintyError};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};

/// Output format.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable tables.
    Text,
    /// The whole evaluation as JSON.
    Json,
}

/// The tools of `drillvision budget` beside the evaluation itself.
#[derive(clap::Subcommand, Debug)]
pub enum BudgetTool {
    /// Vary one input's standard uncertainty or one model parameter over a range and tabulate
    /// the 95 % radius and the probability of conformity (JCGM 106) at each value.
    WhatIf(super::budget_tools::WhatIfArgs),
    /// Type A inputs from a team's own data: frames of a static hole, repeated measurements
    /// in records XML, an ISO 9283 table of attained positions; prints budget entries.
    Evidence(super::budget_tools::EvidenceArgs),
}

/// Arguments of `drillvision budget`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BudgetArgs {
    /// A tool instead of the evaluation (what-if, evidence).
    #[command(subcommand)]
    pub tool: Option<BudgetTool>,
    /// The budget file (TOML), e.g. data/budgets/paper.toml.
    #[arg(required = true)]
    pub budget: Option<PathBuf>,
    /// Fixed number of Monte Carlo trials per calibration method (default 1000000; at most
    /// 50000000: the samples alone take 64 bytes per trial, 3.2 GB there).
    #[arg(long, conflicts_with = "adaptive")]
    pub trials: Option<u64>,
    /// Use the adaptive procedure of JCGM 101 7.9 for this many significant digits (1-6).
    #[arg(long, value_name = "DIGITS")]
    pub adaptive: Option<u32>,
    /// Seed of the random streams (same seed, same result, any thread count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write report.md, SVG plots and results.json into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Run only shard i of n (1-based, e.g. 3/8) of the trials (or of the detector study's
    /// frames) and write it to --out; without I/N, the shard of this Slurm array task
    /// (SLURM_ARRAY_TASK_ID, _MIN, _COUNT).
    #[arg(long, value_name = "I/N", num_args = 0..=1, default_missing_value = "slurm", conflicts_with_all = ["adaptive", "merge", "report"])]
    pub shard: Option<String>,
    /// The shard file to write (with --shard); `{shard}` in it is replaced by the index.
    #[arg(long, value_name = "FILE", requires = "shard")]
    pub out: Option<PathBuf>,
    /// Merge these shard files (instead of running trials) and report as for a single run.
    #[arg(long, value_name = "SHARD", num_args = 1.., conflicts_with_all = ["adaptive", "trials"])]
    pub merge: Vec<PathBuf>,
    /// The specific consumer's risk of the conformity decision and of the inspection's
    /// acceptance limit (JCGM 106), between 0 and 1.
    #[arg(long, value_name = "RISK", default_value_t = drillvision::uncertainty::conformity::DEFAULT_CONSUMER_RISK)]
    pub consumer_risk: f64,
    /// Worker threads (default: all cores; does not change results).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Instead of the budget: the image-level Monte Carlo of the detector, FRAMES simulated
    /// images per category (exposure, noise, tilt, burrs, dust), printing the centre noise and
    /// bias and budget-file lines for the detector inputs (at most 100000 frames).
    #[arg(long, value_name = "FRAMES", conflicts_with_all = ["report", "adaptive"])]
    pub detector_study: Option<usize>,
}

/// The most frames per category of `--detector-study` (5 categories of 100000 simulated
/// images take hours on two cores).
const MAX_DETECTOR_FRAMES: usize = 100_000;

/// The shard index and count of `--shard` (`slurm`: from the array task's environment).
fn shard_spec(s: &str) -> Result<(u64, u64), CliError> {
    if s == "slurm" {
        return drillvision::uncertainty::slurm::shard_from_env(&|k| std::env::var(k).ok())
            .map_err(CliError::usage);
    }
    parse_shard_arg(s)
}

fn parse_shard_arg(s: &str) -> Result<(u64, u64), CliError> {
    let bad = || {
        CliError::usage(format!(
            "--shard `{s}`: expected I/N with 1 <= I <= N, e.g. 2/8"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// An engine error of a run of the budget at `path`: a non-finite model output names the file.
fn in_budget(path: &str) -> impl Fn(BudgetError) -> CliError + '_ {
    move |e| match e {
        BudgetError::Engine(UncertaintyError::NonFiniteOutput { .. }) => CliError::failed(format!(
            "{path}: {e} (an input's uncertainty too large for the model's arithmetic?)"
        )),
        other => CliError::failed(other),
    }
}

/// A progress line on stderr for long runs, only when stderr is a terminal.
struct Progress {
    total: u64,
    shown: AtomicU64,
    enabled: bool,
}

impl Progress {
    fn new(total: u64) -> Self {
        Self {
            total,
            shown: AtomicU64::new(u64::MAX),
            enabled: total >= 200_000 && std::io::stderr().is_terminal(),
        }
    }
    fn update(&self, done: u64) {
        if !self.enabled || self.total == 0 {
            return;
        }
        let pct = (100 * done / self.total).min(100);
        if self.shown.swap(pct, Ordering::Relaxed) != pct {
            eprint!("\rbudget: {pct:3} % of {} trials", self.total);
            if pct == 100 {
                eprintln!();
            }
        }
    }
}

/// Runs the subcommand.
pub fn run(args: BudgetArgs) -> Result<ExitCode, CliError> {
    match args.tool {
        Some(BudgetTool::WhatIf(a)) => return super::budget_tools::run_what_if(a),
        Some(BudgetTool::Evidence(a)) => return super::budget_tools::run_evidence(a),
        None => {}
    }
    let Some(budget_path) = args.budget.clone() else {
        return Err(CliError::usage("budget: give a budget file (TOML)"));
    };
    //= spec/uncertainty.md#budget-file
    //# A number of trials or detector-study frames above the program's limit MUST be refused
    //# as a usage error naming the flag and the limit, before anything is computed.
    if let Some(t) = args.trials.filter(|t| *t > MAX_TRIALS) {
        return Err(CliError::usage(format!(
            "--trials {t}: at most {MAX_TRIALS} trials per calibration method (the samples take \
             64 bytes per trial), also for a campaign of shards"
        )));
    }
    if let Some(f) = args.detector_study.filter(|f| *f > MAX_DETECTOR_FRAMES) {
        return Err(CliError::usage(format!(
            "--detector-study {f}: at most {MAX_DETECTOR_FRAMES} frames per category"
        )));
    }
    if !(args.consumer_risk > 0.0 && args.consumer_risk < 1.0) {
        return Err(CliError::usage(format!(
            "--consumer-risk {}: expected a probability between 0 and 1 (exclusive)",
            args.consumer_risk
        )));
    }
    let path = budget_path.display().to_string();
    let (budget, bytes) = Budget::load(&path)?;
    let mut mc = MonteCarlo::new(args.seed);
    if let Some(t) = args.threads {
        if t == 0 {
            return Err(CliError::usage("--threads must be at least 1"));
        }
        mc = mc.with_threads(t);
    }
    if let Some(frames) = args.detector_study {
        use drillvision::uncertainty::detector_study::{
            budget_suggestion, detector_study, detector_study_frames, merge_detector_shards,
            DetectorShard, DETECTOR_SHARD_FORMAT,
        };
        let cats = drillvision::sim::Category::ALL;
        let method = drillvision::detect::Method::SaliencySnakeSubpixel;
        if let Some(spec) = &args.shard {
            let (i, n) = shard_spec(spec)?;
            let out = args
                .out
                .as_ref()
                .ok_or_else(|| CliError::usage("--shard needs --out FILE"))?;
            let out = PathBuf::from(drillvision::uncertainty::slurm::shard_path(
                &out.display().to_string(),
                i,
                n,
            ));
            let range = shard_range(frames as u64, i - 1, n)?;
            let records = detector_study_frames(
                &cats,
                range.start as usize..range.end as usize,
                method,
                args.seed,
                mc.threads,
            );
            let shard = DetectorShard {
                format: DETECTOR_SHARD_FORMAT.into(),
                seed: args.seed,
                frames,
                categories: cats.iter().map(|c| format!("{c:?}")).collect(),
                method: format!("{method:?}"),
                shard: i,
                shards: n,
                records,
            };
            let json = serde_json::to_vec(&shard).map_err(CliError::failed)?;
            drillvision::atomic_file::write(&out, &json)
                .map_err(|e| CliError::failed(format!("{}: {e}", out.display())))?;
            eprintln!(
                "budget: detector-study shard {i}/{n}: frames {}..{} of each category written to {}",
                range.start,
                range.end,
                out.display()
            );
            return Ok(ExitCode::SUCCESS);
        }
        let stats = if args.merge.is_empty() {
            detector_study(&cats, frames, method, args.seed, mc.threads)?
        } else {
            let mut shards = Vec::new();
            for p in &args.merge {
                let bytes =
                    drillvision::input_file::read_bounded(p, drillvision::input_file::DATA_LIMIT)
                        .map_err(|e| CliError::failed(format!("{}: {e}", p.display())))?;
                let s: DetectorShard = serde_json::from_slice(&bytes).map_err(|e| {
                    CliError::failed(format!("{}: not a detector-study shard: {e}", p.display()))
                })?;
                shards.push(s);
            }
            let (first, stats) = merge_detector_shards(&shards, &cats)?;
            if first.frames != frames || first.seed != args.seed {
                return Err(CliError::failed(format!(
                    "the shards are of a campaign of {} frames with seed {}, not {frames} with seed {}",
                    first.frames, first.seed, args.seed
                )));
            }
            stats
        };
        match args.format {
            Format::Json => outln!(
                "{}",
                serde_json::to_string_pretty(&stats).map_err(CliError::failed)?
            ),
            Format::Text => {
                outln!(
                    "detector centre error (detected - true), saliency-snake-subpixel, seed {}:",
                    args.seed
                );
                for c in &stats {
                    outln!(
                        "{:<13} frames {:>4} failures {:>3}  mean ({:+.4}, {:+.4}) px  sd ({:.4}, {:.4}) px  max |e| {:.3} px",
                        c.category, c.frames, c.failures, c.mean_px[0], c.mean_px[1], c.sd_px[0], c.sd_px[1], c.max_abs_px
                    );
                }
                outln!(
                    "\n# budget-file lines for the detector inputs:\n{}",
                    budget_suggestion(&stats)
                );
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let trials = args.trials.unwrap_or(1_000_000);
    if trials < 10_000 && args.merge.is_empty() {
        return Err(CliError::usage(format!(
            "--trials {trials}: at least 10000 trials are needed for 95 % intervals and regions"
        )));
    }

    if let Some(spec) = &args.shard {
        let (i, n) = shard_spec(spec)?;
        let out = args
            .out
            .as_ref()
            .ok_or_else(|| CliError::usage("--shard needs --out FILE"))?;
        let out = &PathBuf::from(drillvision::uncertainty::slurm::shard_path(
            &out.display().to_string(),
            i,
            n,
        ));
        let range = shard_range(trials, i - 1, n)?;
        let progress = Progress::new(range.end - range.start);
        let s = simulate_both(&budget, &mc, range.clone(), &|k| progress.update(k))
            .map_err(in_budget(&path))?;
        let h = ShardHeader {
            format: SHARD_FORMAT.into(),
            budget_sha256: sha256_hex(&bytes),
            seed: args.seed,
            total_trials: trials,
            shard: i,
            shards: n,
            first_trial: range.start,
            trials: range.end - range.start,
            outputs: s.outputs,
            values_sha256: String::new(),
        };
        drillvision::atomic_file::write(out, &shard_bytes(&h, &s))
            .map_err(|e| CliError::failed(format!("{}: {e}", out.display())))?;
        eprintln!(
            "budget: shard {i}/{n}: trials {}..{} written to {}",
            range.start,
            range.end,
            out.display()
        );
        return Ok(ExitCode::SUCCESS);
    }

    let (evaluation, samples) = if !args.merge.is_empty() {
        let mut shards = Vec::new();
        for p in &args.merge {
            shards.push(read_shard(p)?);
        }
        let (seed, samples) = merge_shards(shards, &sha256_hex(&bytes))?;
        (
            from_samples(&budget, &path, &bytes, seed, &samples)?,
            samples,
        )
    } else {
        let t = match args.adaptive {
            Some(d) => Trials::Adaptive(d),
            None => Trials::Fixed(trials),
        };
        let progress = Progress::new(match t {
            Trials::Fixed(m) => m,
            Trials::Adaptive(_) => 0,
        });
        let e = evaluate(&budget, &path, &bytes, &t, &mc, &|k| progress.update(k))
            .map_err(in_budget(&path))?;
        // The report's scatter plots need the samples: regenerate them (deterministic).
        let samples = if args.report.is_some() {
            simulate_both(&budget, &mc, 0..e.trials, &|_| {})?
        } else {
            drillvision::uncertainty::Samples {
                outputs: 8,
                first_trial: 0,
                values: Vec::new(),
            }
        };
        (e, samples)
    };
    let mut evaluation = evaluation;
    set_consumer_risk(&mut evaluation, args.consumer_risk);
    if let Some(dir) = &args.report {
        write_report(dir, &evaluation, &samples, &budget)?;
        eprintln!(
            "budget: report written to {}",
            dir.join("report.html").display()
        );
    }
    match args.format {
        Format::Text => out!("{}", text_report(&evaluation)),
        Format::Json => outln!(
            "{}",
            serde_json::to_string_pretty(&evaluation).map_err(CliError::failed)?
        ),
    }
    Ok(ExitCode::SUCCESS)
}
