//! `drillvision compensate`: correct the nominal drilling positions from the measured
//! reference holes of a records file (Section 2.2, after Zhu et al. 2013).
//!
//! ```text
//! drillvision compensate RECORDS.xml HOLES.csv [--model rigid|similarity|affine]
//!                        [--outlier-mm D] [--format text|json] [-o CORRECTED.csv]
//! ```
//!
//! HOLES.csv: one `id,name,x,y,z` line per hole to drill (world mm; a header line and `#`
//! comments allowed). The last record of each hole id in the records file is a reference hole.
//! Output: the transform, every reference hole's residual, the outliers, and the corrected
//! positions (text, JSON, or `-o` CSV `id,name,x,y,z`, written atomically).

use super::CliError;
use drillvision::measure::compensate::{compensate_records, parse_holes_csv, TransformModel};
use drillvision::measure::records::Records;
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Readable lines.
    Text,
    /// One JSON object.
    Json,
}

/// Transform model (three or more reference holes; two always give the exact similarity).
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Rotation and translation.
    Rigid,
    /// Rotation, uniform scale and translation.
    Similarity,
    /// General affine.
    Affine,
}

/// Arguments of `drillvision compensate`.
#[derive(clap::Args, Debug)]
pub struct CompensateArgs {
    /// XML records file with the measured reference holes.
    #[arg(value_name = "RECORDS.xml")]
    pub records: PathBuf,
    /// The holes to drill: `id,name,x,y,z` per line (world mm).
    #[arg(value_name = "HOLES.csv")]
    pub holes: PathBuf,
    /// Transform model.
    #[arg(long, value_enum, default_value = "rigid")]
    pub model: ModelArg,
    /// Reference holes with a residual longer than this are reported as outliers, mm.
    #[arg(long, default_value_t = 0.2)]
    pub outlier_mm: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Write the corrected positions as CSV here.
    #[arg(short = 'o', long = "output", value_name = "CORRECTED.csv")]
    pub output: Option<PathBuf>,
}

/// Runs `compensate`.
pub fn run(args: CompensateArgs) -> Result<ExitCode, CliError> {
    if !(args.outlier_mm.is_finite() && args.outlier_mm > 0.0) {
        return Err(CliError::usage("--outlier-mm must be a positive number"));
    }
    let recs = Records::load(&args.records)?;
    let text = drillvision::input_file::read_text_bounded(
        &args.holes,
        drillvision::input_file::DATA_LIMIT,
    )
    .map_err(|e| CliError::failed(format!("cannot read {}: {e}", args.holes.display())))?;
    let holes = parse_holes_csv(&text).map_err(|e| {
        CliError::failed(if e.line == 0 {
            format!("{}: {}", args.holes.display(), e.message)
        } else {
            format!("{}:{e}", args.holes.display())
        })
    })?;
    let model = match args.model {
        ModelArg::Rigid => TransformModel::Rigid,
        ModelArg::Similarity => TransformModel::Similarity,
        ModelArg::Affine => TransformModel::Affine,
    };
    let result = compensate_records(&recs, &holes, model, args.outlier_mm)?;
    let comp = &result.compensation;
    let refs = &result.references;
    let corrected = &result.corrected;
    if let Some(out) = &args.output {
        drillvision::atomic_file::write(out, result.to_csv().as_bytes())
            .map_err(|e| CliError::failed(format!("cannot write {}: {e}", out.display())))?;
    }
    match args.format {
        Format::Json => outln!("{}", result.to_json()),
        Format::Text => {
            outln!(
                "{} compensation from {} reference holes: rotation {:.4} mrad, translation \
                 ({:+.4}, {:+.4}) mm in the workpiece plane; residual RMS {:.4} mm",
                comp.model.name(),
                refs.len(),
                comp.transform.rotation_rad() * 1e3,
                comp.transform.t[0],
                comp.transform.t[1],
                comp.rms_mm
            );
            for ((id, name), res) in refs.iter().zip(&comp.residuals_mm) {
                outln!(
                    "  reference {} ({}): residual ({:+.4}, {:+.4}) mm",
                    id,
                    name,
                    res[0],
                    res[1]
                );
            }
            if !comp.outliers.is_empty() {
                let ids: Vec<u32> = comp.outliers.iter().map(|&i| refs[i].0).collect();
                outln!(
                    "  OUTLIERS (residual > {} mm): holes {ids:?}: re-measure them",
                    args.outlier_mm
                );
            }
            for (h, c) in holes.iter().zip(corrected) {
                outln!(
                    "  {} {}: ({:.4}, {:.4}, {:.4}) -> ({:.4}, {:.4}, {:.4})",
                    h.id,
                    h.name,
                    h.p[0],
                    h.p[1],
                    h.p[2],
                    c[0],
                    c[1],
                    c[2]
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
