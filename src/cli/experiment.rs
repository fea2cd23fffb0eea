//! `drillvision experiment`: the paper's Section 5 experiment end to end on the simulated cell
//! (the README's main job).
//!
//! ```text
//! drillvision experiment [--seed S] [--format text|json] [--out DIR]
//! ```
//!
//! Prints the Table 1 style table (text) or the whole report (JSON). With `--out DIR`, writes
//! `board.png`, `calibration.json`, `records.xml` and `report.md` there (each atomically).

use super::CliError;
use drillvision::measure::experiment::{run, ExperimentConfig};
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format of `experiment`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The readable table.
    Text,
    /// The report as one JSON object.
    Json,
}

/// Arguments of `drillvision experiment`.
#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// Seed of the simulated cell (robot, workpiece, images, tracker).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Folder for the board image, calibration, XML records and report.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Runs the experiment.
pub fn run_cli(args: ExperimentArgs) -> Result<ExitCode, CliError> {
    let cfg = ExperimentConfig {
        seed: args.seed,
        ..ExperimentConfig::default()
    };
    let t0 = std::time::Instant::now();
    let (report, cal, board, records) = run(&cfg)?;
    let elapsed = t0.elapsed().as_secs_f64();
    let text = report.to_text();
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::failed(format!("cannot create {}: {e}", dir.display())))?;
        board.save_png(dir.join("board.png"))?;
        cal.save(dir.join("calibration.json"))?;
        records.save(dir.join("records.xml"))?;
        let md = format!(
            "# Simulated experiment (Zhu et al. 2014, Section 5)\n\n{}\n\n```text\n{text}```\n",
            drillvision::SOFTWARE_VERSION
        );
        drillvision::atomic_file::write(&dir.join("report.md"), md.as_bytes())
            .map_err(|e| CliError::failed(format!("cannot write report.md: {e}")))?;
    }
    match args.format {
        Format::Text => {
            print!("{text}");
            println!("  ({elapsed:.1} s)");
        }
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(CliError::failed)?
        ),
    }
    Ok(ExitCode::SUCCESS)
}
