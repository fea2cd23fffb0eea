//! `drillvision serve`: the operator console, a local web application (feature `console`).
//!
//! ```text
//! drillvision serve [--cell FILE] [--address 127.0.0.1:PORT] [--token TOKEN]
//! ```
//!
//! Bound to loopback by default (127.0.0.1:8080). Bound to any other address it requires an
//! access token, generated at start and printed in the address to open unless `--token`
//! gives one. Without `--cell` it serves the built-in simulated cell, writing its files in
//! `console-data/` of the current directory.

use super::CliError;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `drillvision serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// The cell file (TOML; the Configuration page edits and saves it). Default: the built-in
    /// simulated cell.
    #[arg(long, value_name = "FILE")]
    pub cell: Option<PathBuf>,
    /// Address and port to listen on.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "IP:PORT")]
    pub address: SocketAddr,
    /// Access token (default: generated when the address is not loopback; none on loopback).
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
}

/// Runs `serve`.
#[cfg(feature = "console")]
pub fn run(args: ServeArgs) -> Result<ExitCode, CliError> {
    use drillvision::console::{hardware, CellFile, Console};
    if let Some(t) = &args.token {
        if t.len() < 16 || !t.chars().all(|c| c.is_ascii_graphic()) {
            return Err(CliError::usage(
                "--token must be at least 16 printable ASCII characters without spaces",
            ));
        }
    }
    let cell = match &args.cell {
        Some(p) => CellFile::load(p)?,
        None => CellFile::default(),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CliError::failed(format!("cannot start the runtime: {e}")))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.address)
            .await
            .map_err(|e| CliError::failed(format!("cannot listen on {}: {e}", args.address)))?;
        let address = listener.local_addr().map_err(CliError::failed)?;
        let console = Console::start(
            cell,
            args.cell.clone(),
            hardware::from_cell_file(),
            address,
            args.token.clone(),
        )?;
        outln!(
            "drillvision console on {} (cell: {}); open {}",
            address,
            args.cell
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "built-in simulated cell".into()),
            console.access.url()
        );
        if !address.ip().is_loopback() {
            outln!("not loopback: the address above holds the access token; share it only with the cell's operators");
        }
        {
            use std::io::Write as _;
            let _ = std::io::stdout().flush();
        }
        console
            .serve(listener, async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
            .map_err(|e| CliError::failed(format!("server: {e}")))?;
        Ok(ExitCode::SUCCESS)
    })
}

/// Runs `serve` in a build without the console.
#[cfg(not(feature = "console"))]
pub fn run(_args: ServeArgs) -> Result<ExitCode, CliError> {
    Err(CliError::usage(
        "this drillvision was built without the console; rebuild with the default features \
         (`cargo build --release`) or `--features console`",
    ))
}
