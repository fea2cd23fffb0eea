//! The hardware the console drives, behind the library's traits: a [`Robot`], a
//! [`LightSource`] and a [`Camera`]. The simulated cell builds all three over one simulated
//! robot, called directly or through the KUKA link and a simulated controller on loopback
//! (`robot.kind = "simulated-kukavarproxy"`); a real controller with a real camera takes the
//! same place without any change of the console.
//!
//! None of these traits asks for `Send`: the hardware is built and used on the console's one
//! cell thread ([`super::worker`]), from a factory that is `Send`.

use super::cell::{CellFile, RobotSettings, SimImaging};
use crate::calib::Board;
use crate::camera::{Camera, CameraError, Frame};
use crate::measure::experiment::{drilling_pose, ExperimentConfig};
use crate::pose::SpacePoint;
use crate::robot::{
    LightSource, Robot, SimCamera, SimLight, SimRobot, SimRobotConfig, SimScene, TrueCamera,
};
use crate::sim::ImagingConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::path::Path;
use std::rc::Rc;

/// What the camera is looking at, so that the live view detects the right thing: the board
/// (calibration, nine holes with their ids) or a workpiece (one reference hole).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum View {
    /// The calibration board on the spindle.
    Board,
    /// The workpiece with its reference holes.
    #[default]
    Workpiece,
}

/// The hardware of a cell.
pub struct Hardware {
    /// The robot carrying the end-effector.
    pub robot: Box<dyn Robot>,
    /// The annular light.
    pub light: Box<dyn LightSource>,
    /// The camera.
    pub camera: Box<dyn Camera>,
    /// The simulated cell only: puts the board or the workpiece in front of the camera (on a
    /// real cell the operator mounts the board).
    pub set_view: Option<Box<dyn FnMut(View)>>,
    /// A line describing the hardware, shown on the pages.
    pub description: String,
    /// The simulated cell only: the simulated robot the camera renders from.
    pub sim_robot: Option<SimRobot>,
    /// What must live as long as the hardware (a simulated controller).
    pub keep_alive: Option<Box<dyn std::any::Any>>,
}

/// Builds the hardware of a cell on the cell thread.
/// Builds the hardware of a cell on the cell thread from the cell file, the folder its relative
/// paths resolve against, and the board.
pub type HardwareFactory =
    Box<dyn FnOnce(&CellFile, &Path, &Board) -> Result<Hardware, String> + Send + 'static>;

/// The factory of the hardware named by the cell file: the simulated cell, its robot called
/// directly or over KUKAVARPROXY.
pub fn from_cell_file() -> HardwareFactory {
    Box::new(
        |cell: &CellFile, base: &Path, board: &Board| match &cell.robot {
            RobotSettings::Simulated { seed } => simulated(cell, base, board, *seed),
            RobotSettings::SimulatedKukavarproxy { seed } => {
                simulated_over_kukavarproxy(cell, base, board, *seed)
            }
        },
    )
}

/// The simulated cell with its robot behind a simulated controller on loopback, driven over
/// KUKAVARPROXY by the KUKA link.
pub fn simulated_over_kukavarproxy(
    cell: &CellFile,
    base: &Path,
    board: &Board,
    seed: u64,
) -> Result<Hardware, String> {
    use crate::robot::kuka::controller::ControllerConfig;
    use crate::robot::kuka::{KukaRobot, LinkConfig, SimController};
    let mut hw = simulated(cell, base, board, seed)?;
    let robot = hw
        .sim_robot
        .clone()
        .ok_or("the simulated cell has no simulated robot")?;
    // The KRL program's own limit on one move: the console's longest move.
    let config = ControllerConfig {
        max_move_mm: cell.measurement.max_approach_mm,
        ..ControllerConfig::default()
    };
    let controller = SimController::start(robot, "127.0.0.1:0", config)
        .map_err(|e| format!("simulated controller: {e}"))?;
    let link = KukaRobot::connect(LinkConfig::new(controller.address().to_string()))
        .map_err(|e| format!("robot link to {}: {e}", controller.address()))?;
    hw.description = format!(
        "{}; the robot over KUKAVARPROXY at {} (simulated controller)",
        hw.description,
        controller.address()
    );
    hw.robot = Box::new(link);
    hw.keep_alive = Some(Box::new(controller));
    Ok(hw)
}

/// The simulated camera of the simulated cell: the board or the workpiece in front of one
/// true camera on one simulated robot; exposure and gain act on both.
struct SimCellCamera {
    board: SimCamera,
    work: SimCamera,
    view: Rc<Cell<View>>,
}

impl Camera for SimCellCamera {
    fn grab(&mut self) -> Result<Frame, CameraError> {
        match self.view.get() {
            View::Board => self.board.grab(),
            View::Workpiece => self.work.grab(),
        }
    }
    fn set_exposure_us(&mut self, exposure_us: f64) -> Result<f64, CameraError> {
        self.board.set_exposure_us(exposure_us)?;
        self.work.set_exposure_us(exposure_us)
    }
    fn exposure_us(&self) -> Result<f64, CameraError> {
        self.work.exposure_us()
    }
    fn set_gain_db(&mut self, gain_db: f64) -> Result<f64, CameraError> {
        self.board.set_gain_db(gain_db)?;
        self.work.set_gain_db(gain_db)
    }
    fn gain_db(&self) -> Result<f64, CameraError> {
        self.work.gain_db()
    }
}

/// The true camera of the simulated cell (the experiment's, with the board's lever L).
pub fn sim_true_camera(board: &Board) -> TrueCamera {
    ExperimentConfig::true_camera_for(board)
}

/// The simulated cell: the experiment's true camera, robot error model and workpiece
/// (the nominal holes moved by a seeded installation error of 0.5 mm per axis and 0.01 mm per
/// hole), the robot starting with the true camera TCP over the first nominal hole.
pub fn simulated(
    cell: &CellFile,
    base: &Path,
    board: &Board,
    seed: u64,
) -> Result<Hardware, String> {
    let exp = ExperimentConfig::default();
    let cam = sim_true_camera(board);
    let imaging = match cell.imaging {
        SimImaging::Realistic => ImagingConfig::default(),
        SimImaging::Ideal => {
            ImagingConfig::ideal(cam.width, cam.height, crate::image::BitDepth::Eight)
        }
    };
    let holes = super::cell::nominal_holes(cell, base).map_err(|e| e.to_string())?;
    let first = holes
        .first()
        .ok_or_else(|| "files.nominal_holes: no reference hole".to_string())?
        .nominal_mm;
    let t_w_b = cell.frames.robot_base_in_world.pose();
    // Installation error in the drilling plane of the first hole.
    let r_w_d = drilling_pose(SpacePoint::default());
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5E_4E_C0_45);
    let n = |s: f64| Normal::new(0.0, s).expect("positive sigma");
    let (ns, nh) = (n(exp.install_shift_sigma_mm), n(exp.hole_position_sigma_mm));
    let ex = r_w_d.rotate_vector(SpacePoint::new(1.0, 0.0, 0.0));
    let ey = r_w_d.rotate_vector(SpacePoint::new(0.0, 1.0, 0.0));
    let (sx, sy) = (ns.sample(&mut rng), ns.sample(&mut rng));
    let scene = SimScene::Workpiece(
        holes
            .iter()
            .map(|h| {
                let (hx, hy) = (sx + nh.sample(&mut rng), sy + nh.sample(&mut rng));
                let p = h.nominal_mm;
                (
                    [
                        p[0] + hx * ex.x + hy * ey.x,
                        p[1] + hx * ex.y + hy * ey.y,
                        p[2] + hx * ex.z + hy * ey.z,
                    ],
                    exp.hole_diameter_mm,
                )
            })
            .collect(),
    );
    // Start: the true camera TCP over the first nominal hole, drilling orientation.
    let t_w_h = drilling_pose(SpacePoint::new(first[0], first[1], first[2]));
    let start = t_w_b.inverse() * t_w_h * cam.t_d_t.inverse();
    let robot = SimRobot::new(
        SimRobotConfig {
            seed,
            ..exp.robot.clone()
        },
        start,
    )
    .map_err(|e| e.to_string())?;
    let light = SimLight::default();
    let view = Rc::new(Cell::new(View::Workpiece));
    let camera = SimCellCamera {
        board: SimCamera::new(
            cam,
            SimScene::Board(board.clone()),
            imaging,
            t_w_b,
            robot.clone(),
            light.clone(),
            seed ^ 0xB0A2D,
        ),
        work: SimCamera::new(
            cam,
            scene,
            imaging,
            t_w_b,
            robot.clone(),
            light.clone(),
            seed ^ 0x3011,
        ),
        view: view.clone(),
    };
    Ok(Hardware {
        robot: Box::new(robot.clone()),
        light: Box::new(light),
        camera: Box::new(camera),
        set_view: Some(Box::new(move |v| view.set(v))),
        description: format!(
            "simulated cell (seed {seed}): simulated robot, light and {}x{} px camera",
            cam.width, cam.height
        ),
        sim_robot: Some(robot),
        keep_alive: None,
    })
}
