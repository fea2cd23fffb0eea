//! The cell thread: the one owner of the hardware, the calibration and the measurement state.
//!
//! The HTTP handlers never touch the hardware: they hand a [`Command`] to this thread (one at a
//! time: [`Shared::submit`] refuses a command while another runs, so nothing queues behind a
//! long measurement), read the [`Status`] it keeps, and subscribe to its live frames (a
//! `watch` channel that always holds the newest frame: a slow page skips frames, it never
//! slows the camera or the measurement). Every computation is the library's: detection
//! (`detect`), calibration (`calib::calibrate_image`), the measurement loop
//! (`measure::servo`), records, compensation and the uncertainty budget.

use super::cell::{nominal_holes, CellFile, NominalHole};
use super::hardware::{Hardware, HardwareFactory, View};
use crate::calib::{
    calibrate_image, detect_board_detections, image_identity, order_grid, Board, Calibration,
    ImageCalibrationConfig,
};
use crate::camera::{Camera, CameraError, Frame};
use crate::detect::{self, DetectError, DetectorConfig, HoleDetection};
use crate::image::GreyImage;
use crate::measure::compensate::{compensate_records, TransformModel};
use crate::measure::records::{append_with_timeout, Record, Records};
use crate::measure::{
    feature_search, measure_iterative, measure_once, Locate, Located, MeasureError, Measurement,
};
use crate::pose::{Pose, SpacePoint};
use crate::robot::{Robot, RobotError};
use serde::Serialize;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::{oneshot, watch};

/// One detected ellipse drawn over a live frame.
#[derive(Clone, Debug, Serialize)]
pub struct EllipseView {
    /// Board hole id 1..9 (board view), or None.
    pub id: Option<usize>,
    /// Centre u, px.
    pub cu: f64,
    /// Centre v, px.
    pub cv: f64,
    /// Semi-major axis, px.
    pub a: f64,
    /// Semi-minor axis, px.
    pub b: f64,
    /// Angle of the major axis from +u towards +v, rad.
    pub angle: f64,
}

impl From<&HoleDetection> for EllipseView {
    fn from(d: &HoleDetection) -> Self {
        Self {
            id: None,
            cu: d.center.u,
            cv: d.center.v,
            a: d.semi_major.0,
            b: d.semi_minor.0,
            angle: d.angle.0,
        }
    }
}

/// What is drawn over a live frame, and its numbers.
#[derive(Clone, Debug, Serialize)]
pub struct Overlay {
    /// Frame sequence number of the console.
    pub seq: u64,
    /// The camera's frame id.
    pub frame_id: u64,
    /// When the frame was grabbed, ms since the Unix epoch.
    pub captured_unix_ms: f64,
    /// What the camera looks at.
    pub view: View,
    /// Image width, px.
    pub width: usize,
    /// Image height, px.
    pub height: usize,
    /// The camera TCP in the image (the image centre of eq. 3), px.
    pub tcp_px: [f64; 2],
    /// Detected ellipses.
    pub ellipses: Vec<EllipseView>,
    /// Deviation of the hole from the camera TCP, mm (workpiece view with a calibration).
    pub deviation_mm: Option<[f64; 2]>,
    /// Why nothing was detected.
    pub error: Option<String>,
    /// The image of this iteration of a measurement (1-based), if it is one.
    pub iteration: Option<usize>,
}

/// A live frame: the image and its overlay.
#[derive(Clone, Debug)]
pub struct LiveFrame {
    /// The image.
    pub image: Arc<GreyImage>,
    /// The overlay.
    pub overlay: Overlay,
}

/// One image of a measurement, as shown on the Measurement page.
#[derive(Clone, Debug, Serialize)]
pub struct StepView {
    /// Image number, 1-based.
    pub image: usize,
    /// Deviation at the camera TCP, mm.
    pub deviation_mm: [f64; 2],
    /// Its length, mm.
    pub norm_mm: f64,
}

/// A long operation and how far it got.
#[derive(Clone, Debug, Serialize)]
pub struct JobStatus {
    /// Increasing id.
    pub id: u64,
    /// calibrate, search, measure-iterative, measure-once, approach, budget, ...
    pub kind: String,
    /// running, done, failed, cancelled.
    pub state: String,
    /// Fraction done, 0..1 (where known).
    pub progress: f64,
    /// What it is doing.
    pub message: String,
    /// The images of a measurement so far.
    pub steps: Vec<StepView>,
    /// The error, when failed or cancelled.
    pub error: Option<String>,
}

/// The state of the console, as every page sees it (`GET /api/state`).
#[derive(Clone, Debug, Serialize, Default)]
pub struct Status {
    /// The cell's name.
    pub cell_name: String,
    /// The hardware.
    pub hardware: String,
    /// The cell file (None: the built-in default cell).
    pub cell_path: Option<String>,
    /// What the camera looks at.
    pub view: View,
    /// Light on.
    pub light_on: bool,
    /// Light level, 0..1.
    pub light_level: f64,
    /// Exposure, us.
    pub exposure_us: f64,
    /// Gain, dB.
    pub gain_db: f64,
    /// The drill TCP `T_B_D` as the robot reports it: position mm, rotation vector rad.
    pub robot_pose: Option<[f64; 6]>,
    /// The current calibration (computed or loaded).
    pub calibration: Option<Value>,
    /// Whether it is saved to the cell's calibration file.
    pub calibration_saved: bool,
    /// The reference holes of the cell.
    pub holes: Vec<NominalHole>,
    /// The selected hole's id.
    pub selected_hole: Option<u32>,
    /// The hole whose approach pose is the reference of the next iterative measurement.
    pub approached_hole: Option<u32>,
    /// The current or last long operation.
    pub job: Option<JobStatus>,
    /// The last measurement.
    pub measurement: Option<Value>,
    /// The records file's records.
    pub records: Vec<Value>,
    /// Why the records could not be read.
    pub records_error: Option<String>,
    /// The last compensation.
    pub compensation: Option<Value>,
    /// The last budget run: text report and report folder.
    pub budget: Option<Value>,
    /// Live frames published.
    pub frames: u64,
    /// The last error of a quick action or of the live view.
    pub live_error: Option<String>,
}

/// What the handlers ask the cell thread to do.
#[derive(Clone, Debug)]
pub enum Command {
    /// Light on/off and level.
    Light {
        /// On.
        on: bool,
        /// Level 0..1.
        level: f64,
    },
    /// Exposure and gain.
    Camera {
        /// Exposure, us.
        exposure_us: f64,
        /// Gain, dB.
        gain_db: f64,
    },
    /// Board or workpiece view.
    View(View),
    /// Calibrate from a frame of the board.
    Calibrate,
    /// Save the current calibration to the cell's calibration file.
    SaveCalibration,
    /// Select a reference hole.
    SelectHole(u32),
    /// Move the calibrated camera TCP over the selected hole's nominal position.
    Approach,
    /// Feature search around the current pose.
    Search,
    /// Measure the selected hole.
    Measure {
        /// Iterative (servo) or one image.
        iterative: bool,
        /// Append the result to the records.
        record: bool,
    },
    /// Compensate the drill positions from the records.
    Compensate {
        /// Transform model.
        model: TransformModel,
        /// Outlier threshold, mm.
        outlier_mm: f64,
    },
    /// Run the uncertainty budget of the cell.
    Budget {
        /// Monte Carlo trials per calibration method.
        trials: u64,
    },
    /// Apply a (validated, saved) cell file.
    ApplyCell(Box<CellFile>),
}

impl Command {
    /// Whether this is a long operation (a job with progress).
    pub fn is_job(&self) -> bool {
        matches!(
            self,
            Command::Calibrate
                | Command::Approach
                | Command::Search
                | Command::Measure { .. }
                | Command::Budget { .. }
        )
    }
}

/// Why an action was refused or failed.
#[derive(Clone, Debug)]
pub enum ActionError {
    /// Another action runs: nothing was done.
    Busy(String),
    /// The request is not valid now (no calibration, bad value): nothing was done.
    Invalid(String),
    /// It was tried and failed.
    Failed(String),
}

impl std::fmt::Display for ActionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ActionError::Busy(m) | ActionError::Invalid(m) | ActionError::Failed(m) => {
                f.write_str(m)
            }
        }
    }
}

type Reply = oneshot::Sender<Result<Value, ActionError>>;

/// What the handlers share with the cell thread.
pub struct Shared {
    status: Mutex<Status>,
    frames: watch::Sender<Option<Arc<LiveFrame>>>,
    cancel: AtomicBool,
    busy: AtomicBool,
    commands: mpsc::Sender<(Command, Reply)>,
    /// The cell file's path (None: the built-in cell), for saving the configuration.
    pub cell_path: Option<PathBuf>,
    /// The folder relative paths of the cell resolve against.
    pub base: PathBuf,
}

impl Shared {
    /// A copy of the status.
    pub fn status(&self) -> Status {
        self.lock().clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Status> {
        self.status.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn update(&self, f: impl FnOnce(&mut Status)) {
        f(&mut self.lock())
    }

    /// A new subscriber to the live frames (the cell thread grabs frames while one exists).
    pub fn subscribe(&self) -> watch::Receiver<Option<Arc<LiveFrame>>> {
        self.frames.subscribe()
    }

    /// Asks the running operation to stop: the measurement stops before its next image or
    /// move, the budget before its next block of trials. The robot is not moved by a cancel.
    pub fn cancel(&self) -> bool {
        let running = self.busy.load(Ordering::SeqCst);
        if running {
            self.cancel.store(true, Ordering::SeqCst);
        }
        running
    }

    /// Whether an operation runs.
    pub fn is_busy(&self) -> bool {
        self.busy.load(Ordering::SeqCst)
    }

    /// Hands a command to the cell thread. Refused (nothing done) while another command or job
    /// runs. Quick commands answer with their result; jobs answer when started, and report
    /// their progress and result in the status.
    pub async fn submit(&self, cmd: Command) -> Result<Value, ActionError> {
        if self
            .busy
            .compare_exchange(false, true, Ordering::SeqCst, Ordering::SeqCst)
            .is_err()
        {
            let what = self
                .lock()
                .job
                .as_ref()
                .filter(|j| j.state == "running")
                .map(|j| format!("{} is running", j.kind))
                .unwrap_or_else(|| "another action is running".into());
            return Err(ActionError::Busy(format!("busy: {what}; nothing was done")));
        }
        self.cancel.store(false, Ordering::SeqCst);
        let (tx, rx) = oneshot::channel();
        if self.commands.send((cmd, tx)).is_err() {
            self.busy.store(false, Ordering::SeqCst);
            return Err(ActionError::Failed("the cell thread has stopped".into()));
        }
        rx.await
            .unwrap_or_else(|_| Err(ActionError::Failed("the cell thread has stopped".into())))
    }
}

/// Starts the cell thread: builds the hardware with `factory` there, loads the calibration
/// and the records of the cell, and serves commands until every [`Shared`] is dropped.
pub fn start(
    cell: CellFile,
    cell_path: Option<PathBuf>,
    factory: HardwareFactory,
) -> Result<Arc<Shared>, String> {
    let base = match &cell_path {
        Some(p) => p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from(".")),
        None => PathBuf::from("."),
    };
    let board = cell.board(&base).map_err(|e| e.to_string())?;
    let holes = nominal_holes(&cell, &base).map_err(|e| e.to_string())?;
    let (tx, rx) = mpsc::channel();
    let (frames, _) = watch::channel(None);
    let shared = Arc::new(Shared {
        status: Mutex::new(Status {
            cell_name: cell.name.clone(),
            cell_path: cell_path.as_ref().map(|p| p.display().to_string()),
            holes: holes.clone(),
            selected_hole: holes.first().map(|h| h.id),
            light_on: true,
            light_level: 1.0,
            ..Status::default()
        }),
        frames,
        cancel: AtomicBool::new(false),
        busy: AtomicBool::new(false),
        commands: tx,
        cell_path,
        base: base.clone(),
    });
    let (ready_tx, ready_rx) = mpsc::channel();
    let s2 = shared.clone();
    std::thread::Builder::new()
        .name("drillvision-cell".into())
        .spawn(move || {
            let hw = match factory(&cell, &base, &board) {
                Ok(hw) => hw,
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            let mut w = Worker::new(s2, hw, cell, base, board, holes);
            let _ = ready_tx.send(Ok(()));
            w.run(rx);
        })
        .map_err(|e| format!("cannot start the cell thread: {e}"))?;
    ready_rx
        .recv()
        .map_err(|_| "the cell thread stopped while starting".to_string())??;
    Ok(shared)
}

fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64() * 1e3)
        .unwrap_or(0.0)
}

fn pose6(p: &Pose) -> [f64; 6] {
    let t = p.translation_part();
    let r = p.rotation_vector();
    [t.x, t.y, t.z, r[0].0, r[1].0, r[2].0]
}

const CANCELLED: &str = "cancelled by the operator";

/// The camera as a measurement sees it: stops at the next image once cancelled.
struct JobCamera<'a> {
    inner: &'a mut dyn Camera,
    cancel: &'a AtomicBool,
}

impl Camera for JobCamera<'_> {
    fn grab(&mut self) -> Result<Frame, CameraError> {
        if self.cancel.load(Ordering::SeqCst) {
            return Err(CameraError::Driver(CANCELLED.into()));
        }
        self.inner.grab()
    }
    fn set_exposure_us(&mut self, v: f64) -> Result<f64, CameraError> {
        self.inner.set_exposure_us(v)
    }
    fn exposure_us(&self) -> Result<f64, CameraError> {
        self.inner.exposure_us()
    }
    fn set_gain_db(&mut self, v: f64) -> Result<f64, CameraError> {
        self.inner.set_gain_db(v)
    }
    fn gain_db(&self) -> Result<f64, CameraError> {
        self.inner.gain_db()
    }
}

/// The robot as a job sees it: no move is commanded once cancelled.
struct JobRobot<'a> {
    inner: &'a mut dyn Robot,
    cancel: &'a AtomicBool,
}

impl Robot for JobRobot<'_> {
    fn pose(&self) -> Result<Pose, RobotError> {
        self.inner.pose()
    }
    fn move_to(&mut self, target: &Pose) -> Result<(), RobotError> {
        if self.cancel.load(Ordering::SeqCst) {
            return Err(RobotError::Controller(format!("{CANCELLED}; not moved")));
        }
        self.inner.move_to(target)
    }
    fn move_relative_tool(&mut self, delta: &Pose) -> Result<(), RobotError> {
        if self.cancel.load(Ordering::SeqCst) {
            return Err(RobotError::Controller(format!("{CANCELLED}; not moved")));
        }
        self.inner.move_relative_tool(delta)
    }
}

struct Worker {
    shared: Arc<Shared>,
    hw: Hardware,
    cell: CellFile,
    base: PathBuf,
    board: Board,
    holes: Vec<NominalHole>,
    cal: Option<Calibration>,
    /// The approach pose `T_B_D` of a hole: the reference of its iterative measurement.
    reference: Option<(u32, Pose)>,
    view: View,
    light: (bool, f64),
    seq: u64,
    job_id: u64,
    detector: DetectorConfig,
}

impl Worker {
    fn new(
        shared: Arc<Shared>,
        hw: Hardware,
        cell: CellFile,
        base: PathBuf,
        board: Board,
        holes: Vec<NominalHole>,
    ) -> Self {
        let mut w = Self {
            shared,
            hw,
            cell,
            base,
            board,
            holes,
            cal: None,
            reference: None,
            view: View::Workpiece,
            light: (true, 1.0),
            seq: 0,
            job_id: 0,
            detector: DetectorConfig::default(),
        };
        let cal_path = w.path(&w.cell.files.calibration.clone());
        let (cal, saved) = match Calibration::load(&cal_path) {
            Ok(c) => (Some(c), true),
            Err(_) => (None, false),
        };
        w.cal = cal;
        let description = w.hw.description.clone();
        let (e, g) = (
            w.hw.camera.exposure_us().unwrap_or(f64::NAN),
            w.hw.camera.gain_db().unwrap_or(f64::NAN),
        );
        let calv = w.cal.as_ref().map(calibration_view);
        w.shared.update(|s| {
            s.hardware = description;
            s.exposure_us = e;
            s.gain_db = g;
            s.calibration = calv;
            s.calibration_saved = saved;
        });
        w.refresh_robot();
        w.reload_records();
        w
    }

    fn path(&self, p: &Path) -> PathBuf {
        CellFile::resolve(&self.base, p)
    }

    fn run(&mut self, rx: mpsc::Receiver<(Command, Reply)>) {
        loop {
            let live = self.shared.frames.receiver_count() > 0;
            let next = if live {
                rx.try_recv().map_err(|e| match e {
                    mpsc::TryRecvError::Empty => mpsc::RecvTimeoutError::Timeout,
                    mpsc::TryRecvError::Disconnected => mpsc::RecvTimeoutError::Disconnected,
                })
            } else {
                rx.recv_timeout(Duration::from_millis(200))
            };
            match next {
                Ok((cmd, reply)) => self.handle(cmd, reply),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => return,
            }
            if live {
                self.live_frame();
            }
        }
    }

    fn done(&self) {
        self.shared.busy.store(false, Ordering::SeqCst);
    }

    fn handle(&mut self, cmd: Command, reply: Reply) {
        if cmd.is_job() {
            self.job_id += 1;
            let id = self.job_id;
            let kind = match &cmd {
                Command::Calibrate => "calibrate",
                Command::Approach => "approach",
                Command::Search => "feature search",
                Command::Measure {
                    iterative: true, ..
                } => "iterative measurement",
                Command::Measure { .. } => "non-iterative measurement",
                Command::Budget { .. } => "uncertainty budget",
                _ => "job",
            }
            .to_string();
            // Checks that need no hardware come first, so a refused job leaves no trace.
            if let Err(e) = self.precheck(&cmd) {
                self.done();
                let _ = reply.send(Err(e));
                return;
            }
            self.shared.update(|s| {
                s.job = Some(JobStatus {
                    id,
                    kind: kind.clone(),
                    state: "running".into(),
                    progress: 0.0,
                    message: "started".into(),
                    steps: vec![],
                    error: None,
                })
            });
            let _ = reply.send(Ok(json!({ "job": id, "kind": kind })));
            if let Command::Budget { trials } = cmd {
                // No hardware: on its own thread, so the live view goes on meanwhile.
                self.start_budget(trials);
                return;
            }
            let result = self.run_job(&cmd);
            let cancelled = self.shared.cancel.swap(false, Ordering::SeqCst);
            self.shared.update(|s| {
                if let Some(j) = s.job.as_mut() {
                    match &result {
                        Ok(msg) => {
                            j.state = "done".into();
                            j.progress = 1.0;
                            j.message = msg.clone();
                        }
                        Err(e) => {
                            j.state = if cancelled { "cancelled" } else { "failed" }.into();
                            j.error = Some(e.clone());
                            j.message = e.clone();
                        }
                    }
                }
            });
            self.refresh_robot();
            self.done();
        } else {
            let r = self.quick(cmd);
            self.refresh_robot();
            // Free before answering: the page's next action may follow at once.
            self.done();
            let _ = reply.send(r);
        }
    }

    fn precheck(&self, cmd: &Command) -> Result<(), ActionError> {
        let need_cal = || {
            self.cal.as_ref().map(|_| ()).ok_or_else(|| {
                ActionError::Invalid(
                    "no calibration: calibrate on the Calibration page first".into(),
                )
            })
        };
        match cmd {
            Command::Approach | Command::Search | Command::Measure { .. } => {
                need_cal()?;
                if self.selected_hole().is_none() && !matches!(cmd, Command::Search) {
                    return Err(ActionError::Invalid("no reference hole selected".into()));
                }
                Ok(())
            }
            Command::Budget { trials } => {
                if !(10_000..=crate::uncertainty::report::MAX_TRIALS).contains(trials) {
                    return Err(ActionError::Invalid(format!(
                        "trials = {trials}: between 10000 and {} per calibration method",
                        crate::uncertainty::report::MAX_TRIALS
                    )));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn selected_hole(&self) -> Option<NominalHole> {
        let id = self.shared.lock().selected_hole?;
        self.holes.iter().find(|h| h.id == id).cloned()
    }

    fn refresh_robot(&mut self) {
        let p = self.hw.robot.pose().ok().map(|p| pose6(&p));
        self.shared.update(|s| s.robot_pose = p);
    }

    fn reload_records(&mut self) {
        let path = self.path(&self.cell.files.records.clone());
        let (recs, err) = if path.exists() {
            match Records::load(&path) {
                Ok(r) => (r.records, None),
                Err(e) => (vec![], Some(e.to_string())),
            }
        } else {
            (vec![], None)
        };
        let v: Vec<Value> = recs
            .iter()
            .map(|r| {
                json!({
                    "id": r.hole_id,
                    "name": r.name,
                    "nominal_mm": r.nominal.to_array(),
                    "deviation_tcp_mm": [r.deviation_tcp.x_mm, r.deviation_tcp.y_mm],
                    "deviation_world_mm": r.deviation_world.to_array(),
                    "measured_world_mm": r.measured_world(),
                    "method": r.method,
                    "iterations": r.iterations,
                    "residual_mm": r.residual_mm,
                    "calibration": r.calibration,
                    "timestamp": r.timestamp,
                })
            })
            .collect();
        self.shared.update(|s| {
            s.records = v;
            s.records_error = err;
        });
    }

    fn set_view(&mut self, v: View) {
        self.view = v;
        if let Some(f) = self.hw.set_view.as_mut() {
            f(v);
        }
        self.shared.update(|s| s.view = v);
    }

    fn quick(&mut self, cmd: Command) -> Result<Value, ActionError> {
        let invalid = |e: &dyn std::fmt::Display| ActionError::Invalid(e.to_string());
        match cmd {
            Command::Light { on, level } => {
                if !(0.0..=1.0).contains(&level) {
                    return Err(ActionError::Invalid(format!(
                        "light level {level}: must be a fraction in 0..=1"
                    )));
                }
                let applied = self
                    .hw
                    .light
                    .set_intensity(if on { level } else { 0.0 })
                    .map_err(|e| invalid(&e))?;
                self.light = (on, level);
                self.shared.update(|s| {
                    s.light_on = on;
                    s.light_level = level;
                });
                Ok(json!({ "intensity": applied }))
            }
            Command::Camera {
                exposure_us,
                gain_db,
            } => {
                let e = self
                    .hw
                    .camera
                    .set_exposure_us(exposure_us)
                    .map_err(|e| invalid(&e))?;
                let g = self
                    .hw
                    .camera
                    .set_gain_db(gain_db)
                    .map_err(|e| invalid(&e))?;
                self.shared.update(|s| {
                    s.exposure_us = e;
                    s.gain_db = g;
                });
                Ok(json!({ "exposure_us": e, "gain_db": g }))
            }
            Command::View(v) => {
                self.set_view(v);
                Ok(json!({ "view": v }))
            }
            Command::SaveCalibration => {
                let cal = self
                    .cal
                    .as_ref()
                    .ok_or_else(|| ActionError::Invalid("no calibration to save".into()))?;
                let path = self.path(&self.cell.files.calibration.clone());
                if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(d)
                        .map_err(|e| ActionError::Failed(format!("{}: {e}", d.display())))?;
                }
                cal.save(&path)
                    .map_err(|e| ActionError::Failed(e.to_string()))?;
                self.shared.update(|s| s.calibration_saved = true);
                Ok(json!({ "saved": path.display().to_string() }))
            }
            Command::SelectHole(id) => {
                if !self.holes.iter().any(|h| h.id == id) {
                    return Err(ActionError::Invalid(format!("no reference hole {id}")));
                }
                self.shared.update(|s| s.selected_hole = Some(id));
                Ok(json!({ "selected": id }))
            }
            Command::Compensate { model, outlier_mm } => self.compensate(model, outlier_mm),
            Command::ApplyCell(cell) => {
                let board = cell.board(&self.base).map_err(|e| invalid(&e))?;
                let holes = nominal_holes(&cell, &self.base).map_err(|e| invalid(&e))?;
                self.cell = *cell;
                self.board = board;
                self.holes = holes.clone();
                let name = self.cell.name.clone();
                self.shared.update(|s| {
                    s.cell_name = name;
                    if !holes.iter().any(|h| Some(h.id) == s.selected_hole) {
                        s.selected_hole = holes.first().map(|h| h.id);
                    }
                    s.holes = holes;
                });
                self.reload_records();
                Ok(json!({ "applied": true }))
            }
            other => Err(ActionError::Invalid(format!(
                "not a quick action: {other:?}"
            ))),
        }
    }

    fn progress(&self, progress: f64, message: impl Into<String>) {
        let m = message.into();
        self.shared.update(|s| {
            if let Some(j) = s.job.as_mut() {
                j.progress = progress;
                j.message = m;
            }
        });
    }

    fn run_job(&mut self, cmd: &Command) -> Result<String, String> {
        match cmd {
            Command::Calibrate => self.calibrate(),
            Command::Approach => self.approach(),
            Command::Search => self.search(),
            Command::Measure { iterative, record } => self.measure(*iterative, *record),
            _ => Err("not a job".into()),
        }
    }

    /// Grabs one frame and publishes it with its overlay (the live view when idle).
    fn live_frame(&mut self) {
        match self.hw.camera.grab() {
            Ok(f) => {
                let (overlay, _) = self.analyse(&f.image, f.frame_id, None);
                self.publish(f.image, overlay);
            }
            Err(e) => {
                self.shared
                    .update(|s| s.live_error = Some(format!("camera: {e}")));
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }

    fn publish(&mut self, image: GreyImage, overlay: Overlay) {
        //= spec/console.md#live-view
        //# A page that reads the live view slowly, or not at all, MUST NOT make a measurement wait.
        // `send_replace` never waits: it swaps the newest frame in, whoever has read it.
        let seq = overlay.seq;
        self.shared.frames.send_replace(Some(Arc::new(LiveFrame {
            image: Arc::new(image),
            overlay,
        })));
        self.shared.update(|s| {
            s.frames = seq;
            s.live_error = None;
        });
    }

    /// Detects what the view shows: the board's holes with their ids, or the reference hole
    /// with its deviation from the camera TCP (eq. 3 through the calibration).
    fn analyse(
        &mut self,
        image: &GreyImage,
        frame_id: u64,
        iteration: Option<usize>,
    ) -> (Overlay, Option<Result<HoleDetection, DetectError>>) {
        self.seq += 1;
        let (w, h) = (image.width(), image.height());
        let centre = crate::units::PixelPoint::image_centre(w, h);
        let mut o = Overlay {
            seq: self.seq,
            frame_id,
            captured_unix_ms: unix_ms(),
            view: self.view,
            width: w,
            height: h,
            tcp_px: [centre.u, centre.v],
            ellipses: vec![],
            deviation_mm: None,
            error: None,
            iteration,
        };
        match self.view {
            View::Board => {
                let cfg = ImageCalibrationConfig::default();
                match detect_board_detections(image, &cfg) {
                    Ok(dets) => {
                        let centres: Vec<_> = dets.iter().map(|d| d.center).collect();
                        let ordered = order_grid(&centres).ok();
                        o.ellipses = dets
                            .iter()
                            .map(|d| {
                                let mut e = EllipseView::from(d);
                                e.id = ordered.as_ref().and_then(|g| {
                                    g.iter().position(|p| *p == d.center).map(|i| i + 1)
                                });
                                e
                            })
                            .collect();
                        if ordered.is_none() {
                            o.error = Some(format!(
                                "{} holes found; the board's 3x3 grid is not recognised",
                                dets.len()
                            ));
                        }
                    }
                    Err(e) => o.error = Some(e.to_string()),
                }
                (o, None)
            }
            View::Workpiece => {
                let r = detect::detect(image, detect::Method::default(), &self.detector);
                match &r {
                    Ok(d) => {
                        o.ellipses.push(EllipseView::from(d));
                        if let Some(cal) = &self.cal {
                            if (w, h) == (cal.image_width, cal.image_height) {
                                let dev = cal.pixel_to_tcp(d.center);
                                o.deviation_mm = Some([dev.x, dev.y]);
                            }
                        }
                    }
                    Err(e) => o.error = Some(e.to_string()),
                }
                (o, Some(r))
            }
        }
    }

    fn calibrate(&mut self) -> Result<String, String> {
        if self.view != View::Board {
            self.set_view(View::Board);
        }
        self.progress(0.1, "grabbing a frame of the board");
        if self.shared.cancel.load(Ordering::SeqCst) {
            return Err(CANCELLED.into());
        }
        let frame = self.hw.camera.grab().map_err(|e| format!("camera: {e}"))?;
        let (overlay, _) = self.analyse(&frame.image, frame.frame_id, None);
        let image = frame.image;
        self.progress(0.4, "detecting the nine holes and fitting");
        let label = format!("console frame {}", frame.frame_id);
        let r = calibrate_image(
            &image,
            &self.board,
            &ImageCalibrationConfig::default(),
            image_identity(&label, &image),
        );
        // Keep the board image beside the calibration (its SHA-256 is in the file).
        let dir = self.path(&self.cell.files.data_dir.clone());
        let _ = std::fs::create_dir_all(&dir);
        let _ = image.save_png(dir.join("board.png"));
        self.publish(image, overlay);
        let cal = r.map_err(|e| format!("calibration: {e}"))?;
        let msg = format!(
            "k_x {:.7} mm/px, k_y {:.7} mm/px, residual {:.4} px RMS",
            cal.kx_mm_per_px, cal.ky_mm_per_px, cal.residual_rms_px
        );
        let v = calibration_view(&cal);
        self.cal = Some(cal);
        self.reference = None;
        self.shared.update(|s| {
            s.calibration = Some(v);
            s.calibration_saved = false;
            s.approached_hole = None;
        });
        Ok(msg)
    }

    fn approach(&mut self) -> Result<String, String> {
        let cal = self.cal.clone().ok_or("no calibration")?;
        let hole = self.selected_hole().ok_or("no reference hole selected")?;
        let t_d_t = hand_eye_pose(&cal)?;
        let t_w_b = self.cell.frames.robot_base_in_world.pose();
        let now = self.hw.robot.pose().map_err(|e| e.to_string())?;
        // Keep the tool orientation; put the calibrated camera TCP on the nominal centre.
        let t_w_d = t_w_b * now;
        let r = Pose::from_rotation_vector(t_w_d.rotation_vector(), SpacePoint::default());
        let [x, y, z] = hole.nominal_mm;
        let t_w_tcp = Pose::from_translation(SpacePoint::new(x, y, z)) * r;
        let target = t_w_b.inverse() * t_w_tcp * t_d_t.inverse();
        let dist = (now.inverse() * target).translation_part().norm().0;
        let limit = self.cell.measurement.max_approach_mm;
        //= spec/console.md#robot-motion
        //# An approach move longer than the cell's `max_approach_mm` MUST NOT be commanded.
        if dist.is_nan() || dist > limit {
            return Err(format!(
                "approach of {dist:.1} mm exceeds measurement.max_approach_mm = {limit} mm; \
                 not commanded (move the robot closer with the pendant)"
            ));
        }
        self.progress(0.5, format!("moving {dist:.1} mm to hole {}", hole.name));
        let mut robot = JobRobot {
            inner: self.hw.robot.as_mut(),
            cancel: &self.shared.cancel,
        };
        robot.move_to(&target).map_err(|e| e.to_string())?;
        self.reference = Some((hole.id, target));
        self.shared.update(|s| s.approached_hole = Some(hole.id));
        if self.view != View::Workpiece {
            self.set_view(View::Workpiece);
        }
        Ok(format!(
            "camera TCP at the nominal position of hole {} ({dist:.1} mm move)",
            hole.name
        ))
    }

    /// Runs `f` with the job's camera, robot and a locator that detects, publishes each image
    /// with its overlay, and records each image's deviation as a step of the job.
    fn with_locator<T>(
        &mut self,
        f: impl FnOnce(
            &mut dyn Camera,
            &mut dyn Robot,
            &Calibration,
            &mut Locate<'_>,
        ) -> Result<T, MeasureError>,
    ) -> Result<T, MeasureError> {
        if self.view != View::Workpiece {
            self.set_view(View::Workpiece);
        }
        let cal = self
            .cal
            .clone()
            .ok_or(MeasureError::Detection("no calibration".into()))?;
        let shared = self.shared.clone();
        let total = self.cell.measurement.max_iterations.max(1);
        // The locator needs `self` for the overlay and the publication, while the camera and
        // the robot are borrowed from the hardware: take them out for the time of the job.
        let mut camera = std::mem::replace(&mut self.hw.camera, Box::new(NoCamera));
        let mut robot = std::mem::replace(&mut self.hw.robot, Box::new(NoRobot));
        let mut images = 0usize;
        let result = {
            let mut jc = JobCamera {
                inner: camera.as_mut(),
                cancel: &shared.cancel,
            };
            let mut jr = JobRobot {
                inner: robot.as_mut(),
                cancel: &shared.cancel,
            };
            let mut locate = |img: &GreyImage| -> Result<Option<Located>, String> {
                if shared.cancel.load(Ordering::SeqCst) {
                    return Err(CANCELLED.into());
                }
                images += 1;
                let (overlay, det) = self.analyse(img, 0, Some(images));
                let dev = overlay.deviation_mm;
                self.publish(img.clone(), overlay);
                shared.update(|s| {
                    if let Some(j) = s.job.as_mut() {
                        if let Some(d) = dev {
                            j.steps.push(StepView {
                                image: images,
                                deviation_mm: d,
                                norm_mm: d[0].hypot(d[1]),
                            });
                        }
                        j.progress = (images as f64 / total as f64).min(0.95);
                        j.message = match dev {
                            Some(d) => {
                                format!("image {images}: deviation ({:+.4}, {:+.4}) mm", d[0], d[1])
                            }
                            None => format!("image {images}: no hole in view"),
                        };
                    }
                });
                match det {
                    Some(Ok(d)) => Ok(Some(Located {
                        centre: d.center,
                        rms_px: d.rms_px.value(),
                    })),
                    Some(Err(DetectError::NoHole { .. }))
                    | Some(Err(DetectError::CutByBorder { .. })) => Ok(None),
                    Some(Err(e)) => Err(e.to_string()),
                    None => Ok(None),
                }
            };
            f(&mut jc, &mut jr, &cal, &mut locate)
        };
        self.hw.camera = camera;
        self.hw.robot = robot;
        result
    }

    fn search(&mut self) -> Result<String, String> {
        let cfg = self.cell.measurement.search();
        let r = self
            .with_locator(|cam, robot, cal, locate| feature_search(cam, robot, cal, &cfg, locate))
            .map_err(|e| e.to_string())?;
        Ok(format!(
            "hole found after {} images, {:+.2}, {:+.2} mm from the start",
            r.images, r.offset_mm[0], r.offset_mm[1]
        ))
    }

    fn measure(&mut self, iterative: bool, record: bool) -> Result<String, String> {
        let hole = self.selected_hole().ok_or("no reference hole selected")?;
        let t_w_b = self.cell.frames.robot_base_in_world.pose();
        let cfg = self.cell.measurement.iterative();
        // The reference pose: the approach pose of this hole, else the current pose.
        let reference = match self.reference {
            Some((id, p)) if id == hole.id => p,
            _ => self.hw.robot.pose().map_err(|e| e.to_string())?,
        };
        let m: Measurement = self
            .with_locator(|cam, robot, cal, locate| {
                if iterative {
                    measure_iterative(cam, robot, cal, &t_w_b, &reference, &cfg, locate)
                } else {
                    measure_once(cam, &*robot, cal, &t_w_b, locate)
                }
            })
            .map_err(|e| e.to_string())?;
        let cal = self.cal.as_ref().ok_or("no calibration")?;
        let rec = Record::from_measurement(&m, hole.id, &hole.name, hole.nominal_mm, cal);
        let mut v = serde_json::to_value(MeasurementView::of(&m)).unwrap_or(Value::Null);
        v["hole_id"] = json!(hole.id);
        v["hole_name"] = json!(hole.name);
        v["nominal_mm"] = json!(hole.nominal_mm);
        v["deviation_from_nominal_world_mm"] = json!(rec.deviation_world.to_array());
        v["recorded"] = json!(false);
        let mut msg = format!(
            "{} of {}: deviation ({:+.4}, {:+.4}) mm at the camera TCP, {} images",
            m.mode.name(),
            hole.name,
            m.deviation_tcp.x,
            m.deviation_tcp.y,
            m.iterations
        );
        if record {
            let path = self.path(&self.cell.files.records.clone());
            if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
            }
            let r = append_with_timeout(&path, rec, crate::atomic_file::LOCK_TIMEOUT);
            if let Err(e) = r {
                self.shared.update(|s| s.measurement = Some(v));
                return Err(format!("measured, but not recorded: {e}"));
            }
            v["recorded"] = json!(true);
            msg.push_str("; recorded");
            self.reload_records();
        }
        self.shared.update(|s| s.measurement = Some(v));
        Ok(msg)
    }

    fn compensate(&mut self, model: TransformModel, outlier_mm: f64) -> Result<Value, ActionError> {
        if !(outlier_mm.is_finite() && outlier_mm > 0.0) {
            return Err(ActionError::Invalid(
                "outlier_mm must be a positive number of mm".into(),
            ));
        }
        let path = self.path(&self.cell.files.records.clone());
        let recs = Records::load(&path).map_err(|e| ActionError::Failed(e.to_string()))?;
        let drill: Vec<crate::measure::compensate::HoleRow> = match &self.cell.files.drill_positions
        {
            Some(p) => {
                let p = self.path(p);
                let text = crate::input_file::read_text_bounded(&p, crate::input_file::DATA_LIMIT)
                    .map_err(|e| ActionError::Failed(format!("{}: {e}", p.display())))?;
                crate::measure::compensate::parse_holes_csv(&text)
                    .map_err(|e| ActionError::Failed(format!("{}:{e}", p.display())))?
            }
            None => self
                .holes
                .iter()
                .map(|h| crate::measure::compensate::HoleRow {
                    id: h.id.to_string(),
                    name: h.name.clone(),
                    p: h.nominal_mm,
                })
                .collect(),
        };
        let r = compensate_records(&recs, &drill, model, outlier_mm)
            .map_err(|e| ActionError::Failed(e.to_string()))?;
        let dir = self.path(&self.cell.files.data_dir.clone());
        std::fs::create_dir_all(&dir)
            .map_err(|e| ActionError::Failed(format!("{}: {e}", dir.display())))?;
        let out = dir.join("corrected.csv");
        crate::atomic_file::write(&out, r.to_csv().as_bytes())
            .map_err(|e| ActionError::Failed(format!("{}: {e}", out.display())))?;
        let mut v = r.to_json();
        v["written"] = json!(out.display().to_string());
        self.shared.update(|s| s.compensation = Some(v.clone()));
        Ok(v)
    }

    fn start_budget(&mut self, trials: u64) {
        let shared = self.shared.clone();
        let path = self.cell.files.budget.as_ref().map(|p| self.path(p));
        let dir = self.path(&self.cell.files.data_dir.clone()).join("budget");
        std::thread::spawn(move || {
            let r = run_budget(&shared, path.as_deref(), &dir, trials);
            let cancelled = shared.cancel.swap(false, Ordering::SeqCst);
            shared.update(|s| {
                if let Some(j) = s.job.as_mut() {
                    match r {
                        Ok(v) => {
                            j.state = "done".into();
                            j.progress = 1.0;
                            j.message = format!("{trials} trials per calibration method");
                            s.budget = Some(v);
                        }
                        Err(e) => {
                            j.state = if cancelled { "cancelled" } else { "failed" }.into();
                            j.message = e.clone();
                            j.error = Some(e);
                        }
                    }
                }
            });
            shared.busy.store(false, Ordering::SeqCst);
        });
    }
}

/// The shipped budget (`data/budgets/paper.toml`), used when the cell names none.
const PAPER_BUDGET: &str = include_str!("../../data/budgets/paper.toml");

/// The budget in blocks of trials (progress, cancel between blocks), then the library's
/// evaluation and report. The engine's reproducibility contract makes the blocks' samples
/// those of one run of the same trials.
fn run_budget(
    shared: &Shared,
    path: Option<&Path>,
    dir: &Path,
    trials: u64,
) -> Result<Value, String> {
    use crate::uncertainty::montecarlo::MonteCarlo;
    use crate::uncertainty::report::{from_samples, simulate_both, text_report, write_report};
    use crate::uncertainty::vision::Budget;
    let (budget, bytes, label) = match path {
        Some(p) => {
            let label = p.display().to_string();
            let (b, bytes) = Budget::load(&label).map_err(|e| e.to_string())?;
            (b, bytes, label)
        }
        None => (
            Budget::from_toml_str(PAPER_BUDGET, "data/budgets/paper.toml")
                .map_err(|e| e.to_string())?,
            PAPER_BUDGET.as_bytes().to_vec(),
            "data/budgets/paper.toml (shipped)".to_string(),
        ),
    };
    let seed = 1;
    let mc = MonteCarlo::new(seed);
    let block = 50_000u64;
    let mut all = crate::uncertainty::Samples {
        outputs: 8,
        first_trial: 0,
        values: Vec::new(),
    };
    let mut done = 0u64;
    let started = Instant::now();
    while done < trials {
        //= spec/console.md#long-operations
        //# A cancelled budget MUST stop before its next block of trials and report no result.
        if shared.cancel.load(Ordering::SeqCst) {
            return Err(CANCELLED.into());
        }
        let end = (done + block).min(trials);
        let s = simulate_both(&budget, &mc, done..end, &|_| {}).map_err(|e| e.to_string())?;
        all.values.extend_from_slice(&s.values);
        done = end;
        shared.update(|st| {
            if let Some(j) = st.job.as_mut() {
                j.progress = done as f64 / trials as f64 * 0.9;
                j.message = format!("{done} of {trials} trials");
            }
        });
    }
    let e = from_samples(&budget, &label, &bytes, seed, &all).map_err(|e| e.to_string())?;
    write_report(dir, &e, &all, &budget).map_err(|e| e.to_string())?;
    Ok(json!({
        "budget": label,
        "trials": trials,
        "seconds": started.elapsed().as_secs_f64(),
        "text": text_report(&e),
        "report_dir": dir.display().to_string(),
        "files": std::fs::read_dir(dir).map(|d| d.filter_map(|f| f.ok()).map(|f| f.file_name().to_string_lossy().into_owned()).collect::<Vec<_>>()).unwrap_or_default(),
    }))
}

/// The hand-eye `T_D_T` of a calibration as a pose.
fn hand_eye_pose(c: &Calibration) -> Result<Pose, String> {
    Pose::from_matrix(&crate::pose::HomogeneousMatrix::from_rows(c.hand_eye))
        .map_err(|e| format!("calibrated hand-eye: {e}"))
}

/// The Calibration page's view of a calibration.
fn calibration_view(c: &Calibration) -> Value {
    json!({
        "kx_mm_per_px": c.kx_mm_per_px,
        "ky_mm_per_px": c.ky_mm_per_px,
        "alpha_rad": c.alpha_rad,
        "x0_mm": c.x0_mm,
        "y0_mm": c.y0_mm,
        "hand_eye": c.hand_eye,
        "residual_rms_px": c.residual_rms_px,
        "holes": c.holes,
        "method": c.method.name(),
        "identity": c.identity(),
        "image_width": c.image_width,
        "image_height": c.image_height,
    })
}

/// A measurement as the Measurement page shows it.
#[derive(Serialize)]
struct MeasurementView {
    mode: &'static str,
    deviation_tcp_mm: [f64; 2],
    hole_drill_mm: [f64; 2],
    hole_world_mm: [f64; 3],
    deviation_world_mm: [f64; 3],
    iterations: usize,
    residual_mm: f64,
    history_mm: Vec<[f64; 2]>,
    detector_rms_px: f64,
}

impl MeasurementView {
    fn of(m: &Measurement) -> Self {
        Self {
            mode: m.mode.name(),
            deviation_tcp_mm: [m.deviation_tcp.x, m.deviation_tcp.y],
            hole_drill_mm: [m.hole_drill.x, m.hole_drill.y],
            hole_world_mm: m.hole_world,
            deviation_world_mm: m.deviation_world,
            iterations: m.iterations,
            residual_mm: m.residual_mm,
            history_mm: m.history.iter().map(|p| [p.x, p.y]).collect(),
            detector_rms_px: m.detector_rms_px,
        }
    }
}

/// Stands in for the camera while a job holds it.
struct NoCamera;

impl Camera for NoCamera {
    fn grab(&mut self) -> Result<Frame, CameraError> {
        Err(CameraError::Driver("the camera is in use".into()))
    }
    fn set_exposure_us(&mut self, _: f64) -> Result<f64, CameraError> {
        Err(CameraError::Driver("the camera is in use".into()))
    }
    fn exposure_us(&self) -> Result<f64, CameraError> {
        Err(CameraError::Driver("the camera is in use".into()))
    }
    fn set_gain_db(&mut self, _: f64) -> Result<f64, CameraError> {
        Err(CameraError::Driver("the camera is in use".into()))
    }
    fn gain_db(&self) -> Result<f64, CameraError> {
        Err(CameraError::Driver("the camera is in use".into()))
    }
}

/// Stands in for the robot while a job holds it.
struct NoRobot;

impl Robot for NoRobot {
    fn pose(&self) -> Result<Pose, RobotError> {
        Err(RobotError::Controller("the robot is in use".into()))
    }
    fn move_to(&mut self, _: &Pose) -> Result<(), RobotError> {
        Err(RobotError::Controller("the robot is in use".into()))
    }
}
