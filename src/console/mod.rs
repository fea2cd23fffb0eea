//! The operator console (feature `console`): the paper's calibration and measurement modules
//! (Section 2.2, Figs. 6-7) as a local web application, `drillvision serve`.
//!
//! - [`cell`]: the cell file of the Configuration page (frames, data files, settings).
//! - [`hardware`]: the robot, light and camera behind the library's traits; the simulated cell.
//! - [`worker`]: the one thread that owns the hardware and runs every action with the
//!   library's functions (detection, calibration, the servo loop, records, compensation,
//!   budget); progress, cancel, live frames.
//! - [`http`]: the axum application: pages, JSON actions, the live view (a WebSocket of PNG
//!   frames with their overlay), the access token, the Origin check and the one controlling
//!   session.
//!
//! The console is behind the cargo feature `console` (on by default, like `cli`): a library
//! user with `default-features = false` gets neither axum nor tokio.

pub mod cell;
pub mod hardware;
pub mod http;
pub mod worker;

pub use cell::{CellError, CellFile};
pub use hardware::{Hardware, HardwareFactory, View};
pub use http::{router, Access};
pub use worker::Shared;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

/// What went wrong starting the console.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ConsoleError {
    /// The cell file is not valid.
    #[error("{0}")]
    Cell(#[from] CellError),
    /// The hardware or the cell thread could not be started.
    #[error("{0}")]
    Start(String),
    /// The address could not be bound or served.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// A console ready to serve: the cell thread running, the access rules decided.
pub struct Console {
    /// What the handlers share with the cell thread.
    pub shared: Arc<Shared>,
    /// The access rules.
    pub access: Access,
}

impl Console {
    /// Starts the cell thread for `cell` (read from `cell_path`, or the built-in default
    /// cell), with the hardware of `factory`, served at `address` with `token` (None: a token
    /// is generated when `address` is not loopback).
    pub fn start(
        cell: CellFile,
        cell_path: Option<PathBuf>,
        factory: HardwareFactory,
        address: SocketAddr,
        token: Option<String>,
    ) -> Result<Self, ConsoleError> {
        cell.validate()?;
        let shared = worker::start(cell, cell_path, factory).map_err(ConsoleError::Start)?;
        Ok(Self {
            shared,
            access: Access::new(address, token),
        })
    }

    /// The axum application.
    pub fn router(&self) -> axum::Router {
        http::router(self.shared.clone(), self.access.clone())
    }

    /// Serves on `listener` until `shutdown` completes.
    pub async fn serve(
        self,
        listener: tokio::net::TcpListener,
        shutdown: impl std::future::Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        axum::serve(listener, self.router())
            .with_graceful_shutdown(shutdown)
            .await
    }
}
