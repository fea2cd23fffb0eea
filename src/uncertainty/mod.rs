//! Uncertainty evaluation of the vision system: the engine (crate `drillvision-uncertainty`:
//! the GUM Supplement 1 and 2 Monte Carlo method, JCGM 101:2008 and JCGM 102:2011, and the GUM
//! uncertainty framework, JCGM 100:2008), re-exported here, and on top of it the error model of
//! the vision system (`spec/uncertainty.md`), its budget files and reports.
//!
//! Map:
//! - engine (re-exported): [`distributions`], [`montecarlo`], [`summary`], [`bivariate`],
//!   [`gum`], [`special`];
//! - [`vision`]: the vision-system error model and budget file;
//! - [`report`]: the budget evaluated by both calibrations, its text, Markdown and SVG reports,
//!   and the shard files of a campaign;
//! - [`detector_study`]: the detector's centre noise measured on simulated images;
//! - [`conformity`]: the probability of conformity and the acceptance limit (JCGM 106);
//! - [`evidence`]: Type A inputs from a team's own data (frames, records, ISO 9283 tables);
//! - [`whatif`]: one input or parameter varied over a range;
//! - [`slurm`]: campaigns as Slurm job arrays (the shard of an array task);
//! - [`plot`], [`html`]: the SVG charts and the self-contained HTML report.
//!
//! Requirements: `spec/montecarlo.md` (engine) and `spec/uncertainty.md` (vision model).

pub mod conformity;
pub mod detector_study;
pub mod evidence;
pub mod html;
pub mod plot;
pub mod report;
pub mod simulated_cell;
pub mod slurm;
pub mod table1_joint;
pub mod vision;
pub mod whatif;

pub use drillvision_uncertainty::{
    bivariate, distributions, gum, montecarlo, special, summary, CorrelatedNormals, Distribution,
    FnModel, InputEntry, InputSet, Model, MonteCarlo, NormalGroup, Samples, UncertaintyError,
};

/// Errors of a budget evaluation: the engine's, and those of budget and shard files. Each says
/// which file, line, input or setting is wrong.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum BudgetError {
    /// The engine refused (a distribution parameter, a setting, a non-finite model output...).
    #[error(transparent)]
    Engine(#[from] UncertaintyError),
    /// A budget file is invalid; the message names the line.
    #[error("{path}: {message}")]
    Budget {
        /// The file.
        path: String,
        /// What is wrong, with the line number.
        message: String,
    },
    /// Shard files that cannot be read or merged.
    #[error("cannot merge shards: {0}")]
    Shard(String),
    /// An I/O error on a named file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
}
