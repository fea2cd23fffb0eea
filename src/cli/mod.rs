//! Subcommands of the `drillvision` program, one module each, and what they share: the error
//! type, stdout writing that reports a failed write (`outln!`), the image decoding limits.

/// `println!` that returns a [`CliError`] from the enclosing function when stdout cannot be
/// written (a full disk, a closed file), instead of panicking. A closed pipe never gets here:
/// SIGPIPE ends the program quietly first (see `main`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            return Err($crate::cli::CliError::stdout(e));
        }
    }};
}

/// `print!` with the error handling of `outln!`.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = write!(std::io::stdout().lock(), $($arg)*) {
            return Err($crate::cli::CliError::stdout(e));
        }
    }};
}

pub mod budget;
pub mod budget_tools;
pub mod calibrate;
pub mod cameras;
pub mod capture;
pub mod compensate;
pub mod detect;
pub mod experiment;
pub mod live;
pub mod measure;
pub mod render;
pub mod serve;
pub mod simulate_camera;
pub mod simulate_robot;
pub mod table1;
pub mod verify_axis;

/// An error that ends a subcommand: the message goes to stderr, the code is the exit status.
#[derive(Debug)]
pub struct CliError {
    message: String,
    code: u8,
}

#[allow(dead_code)]
impl CliError {
    /// A failure of the job itself (bad input file, detection failed, ...): exit status 1.
    pub fn failed(message: impl std::fmt::Display) -> Self {
        Self {
            message: message.to_string(),
            code: 1,
        }
    }

    /// A usage error (arguments that do not make sense together): exit status 2.
    pub fn usage(message: impl std::fmt::Display) -> Self {
        Self {
            message: message.to_string(),
            code: 2,
        }
    }

    /// Standard output could not be written (exit status 1).
    //= spec/inputs.md#outputs
    //# A failed write to standard output MUST end the command with an error message on stderr
    //# and a non-zero exit status, not a panic.
    pub fn stdout(e: std::io::Error) -> Self {
        Self {
            message: format!("cannot write to standard output: {e}"),
            code: 1,
        }
    }

    /// The exit status for this error.
    pub fn exit_code(&self) -> u8 {
        self.code
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError::failed(e)
    }
}

/// The error of a capture command in a build without the `aravis` feature.
#[cfg(not(feature = "aravis"))]
pub fn no_aravis() -> CliError {
    CliError::usage(
        "this drillvision was built without camera support; rebuild with \
         `cargo build --release --features aravis` (needs libaravis-dev and libusb-1.0-0-dev)",
    )
}

/// The image decoding limits: the default, or `DRILLVISION_MAX_PIXELS` (a positive integer
/// number of pixels) from the environment.
pub fn decode_limits() -> Result<drillvision::image::DecodeLimits, CliError> {
    let mut l = drillvision::image::DecodeLimits::default();
    if let Some(v) = std::env::var_os("DRILLVISION_MAX_PIXELS") {
        let s = v.to_string_lossy();
        l.max_pixels = s
            .trim()
            .parse::<u64>()
            .ok()
            .filter(|n| *n > 0)
            .ok_or_else(|| {
                CliError::usage(format!(
                    "DRILLVISION_MAX_PIXELS={s:?} is not a positive number of pixels"
                ))
            })?;
    }
    Ok(l)
}

/// Parses the value of option `what`: `n` finite numbers separated by commas.
pub fn numbers(what: &str, s: &str, n: usize) -> Result<Vec<f64>, CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(CliError::usage(format!(
            "{what} must be {n} finite numbers separated by commas, got {s:?}"
        ))),
    }
}

/// How long an append to the XML records waits for another writer: 30 s, or
/// `DRILLVISION_LOCK_TIMEOUT_S` seconds from the environment.
pub fn lock_timeout() -> Result<std::time::Duration, CliError> {
    match std::env::var_os("DRILLVISION_LOCK_TIMEOUT_S") {
        None => Ok(drillvision::atomic_file::LOCK_TIMEOUT),
        Some(v) => {
            let s = v.to_string_lossy();
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|t| t.is_finite() && *t >= 0.0 && *t <= 86_400.0)
                .map(std::time::Duration::from_secs_f64)
                .ok_or_else(|| {
                    CliError::usage(format!(
                        "DRILLVISION_LOCK_TIMEOUT_S={s:?} is not a number of seconds in 0..=86400"
                    ))
                })
        }
    }
}
