//! Subcommands of the `drillvision` program, one module each.

pub mod budget;
pub mod calibrate;
pub mod cameras;
pub mod capture;
pub mod compensate;
pub mod detect;
pub mod experiment;
pub mod live;
pub mod measure;
pub mod simulate_camera;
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
