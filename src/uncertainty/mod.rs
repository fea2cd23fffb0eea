//! Uncertainty evaluation: the GUM Supplement 1 and 2 Monte Carlo method (JCGM 101:2008,
//! JCGM 102:2011) and the GUM uncertainty framework (JCGM 100:2008) beside it, plus the
//! error model of the vision system (`spec/uncertainty.md`) and its budget files.
//!
//! Map:
//! - [`distributions`]: the input distributions of JCGM 101 6.4 and correlated normals;
//! - [`montecarlo`]: the [`Model`] trait, seeded thread-count-independent sampling, a fixed
//!   number of trials or the adaptive procedure of JCGM 101 7.9, shards;
//! - [`summary`]: estimate, standard uncertainty, coverage intervals, histogram (JCGM 101 7.6-7.7);
//! - [`bivariate`]: covariance, coverage ellipse and circle, tolerance probability (JCGM 102);
//! - [`gum`]: sensitivities, combined and expanded uncertainty, Welch-Satterthwaite, the budget
//!   table and the validation of the GUM framework by Monte Carlo (JCGM 101 clause 8);
//! - [`special`]: normal and Student t quantiles;
//! - [`vision`]: the vision-system error model and budget file.
//!
//! Requirements: `spec/montecarlo.md` (engine) and `spec/uncertainty.md` (vision model).

pub mod bivariate;
pub mod detector_study;
pub mod distributions;
pub mod gum;
pub mod montecarlo;
pub mod report;
pub mod special;
pub mod summary;
pub mod vision;

pub use distributions::{CorrelatedNormals, Distribution, InputEntry, InputSet, NormalGroup};
pub use montecarlo::{FnModel, Model, MonteCarlo, Samples};

/// Errors of the uncertainty domain. Each says which parameter, input or file line is wrong.
#[derive(Debug, thiserror::Error)]
pub enum UncertaintyError {
    /// A distribution parameter is out of its domain.
    #[error(
        "{distribution} distribution: parameter `{parameter}` = {value} must be {requirement}"
    )]
    InvalidParameter {
        /// The distribution's name.
        distribution: &'static str,
        /// The parameter's name.
        parameter: &'static str,
        /// The offending value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A covariance matrix is unusable.
    #[error("correlated normals: {0}")]
    Covariance(String),
    /// An input entry of an input set is invalid.
    #[error("input {index}: {source}")]
    Input {
        /// Index of the entry in the input set.
        index: usize,
        /// What is wrong with it.
        source: Box<UncertaintyError>,
    },
    /// The model and the input set disagree on the number of inputs.
    #[error("the model takes {model} inputs but the input set has {inputs}")]
    InputCount {
        /// Inputs the model takes.
        model: usize,
        /// Slots of the input set.
        inputs: usize,
    },
    /// Too few trials for the requested statistic.
    #[error("{trials} trials are too few: {what} needs at least {needed}")]
    TooFewTrials {
        /// Trials available.
        trials: usize,
        /// Trials needed.
        needed: usize,
        /// The statistic.
        what: &'static str,
    },
    /// A Monte Carlo setting is out of range.
    #[error("Monte Carlo setting `{setting}`: {message}")]
    Setting {
        /// The setting's name.
        setting: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The model returned a non-finite value.
    #[error("the model returned a non-finite output {output} at trial {trial}")]
    NonFiniteOutput {
        /// Index of the output.
        output: usize,
        /// Index of the trial.
        trial: u64,
    },
    /// A budget file is invalid; the message names the line.
    #[error("{path}: {message}")]
    Budget {
        /// The file.
        path: String,
        /// What is wrong, with the line number.
        message: String,
    },
    /// Shards that cannot be merged.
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
