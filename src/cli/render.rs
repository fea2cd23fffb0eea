//! `drillvision render`: simulator frames with their exact truth, to try `detect`, `calibrate`
//! and `measure` on without a camera (issue 14, "The simulator as a command"; spec/sim.md,
//! "The render command").
//!
//! ```text
//! drillvision render hole [--category NAME] [--seed S] [--size WxH] -o FRAME.png [--truth T.json]
//! drillvision render board [--board BOARD.toml] [--seed S] [--size WxH] -o FRAME.png [--truth T.json]
//! drillvision render measurement --pose X,Y,Z,RX,RY,RZ [--hole X,Y,Z] [--diameter D]
//!                                [--board BOARD.toml] [--seed S] [--size WxH] -o FRAME.png [--truth T.json]
//! ```
//!
//! - `hole`: the seeded reference case of a category (`drillvision::sim::reference_case_spec`,
//!   the frames of the accuracy sweep), 16-bit for `sensor-5mp`, 8-bit otherwise. `--size`
//!   renders a frame of another size with the hole at the same offset from the image centre.
//! - `board`: the calibration board on the spindle as the simulated cell's true camera sees it
//!   (the camera of `experiment` and of the console's simulated cell), for `calibrate`.
//! - `measurement`: a workpiece hole (world centre `--hole`, on a surface normal to the tool Z
//!   axis) seen by the same true camera with the drill TCP at `--pose` (`T_W_D`, as `measure
//!   --pose` takes it), with the true deviation of the hole from the camera TCP.
//!
//! Every frame is written as PNG, the truth as JSON, each atomically; pixel coordinates follow
//! DESIGN.md ((0, 0) is the centre of the top-left pixel, u right, v down).

use super::CliError;
use drillvision::calib::Board;
use drillvision::camera::Camera as _;
use drillvision::image::{BitDepth, GreyImage};
use drillvision::measure::experiment::ExperimentConfig;
use drillvision::pose::{Pose, SpacePoint};
use drillvision::robot::{SimCamera, SimLight, SimRobot, SimRobotConfig, SimScene, TrueCamera};
use drillvision::sim::{
    reference_case_spec, rim_visible_fraction, visibility, Category, ImagingConfig, TrueEllipse,
    Visibility,
};
use drillvision::units::PixelPoint;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `drillvision render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// What to render.
    #[command(subcommand)]
    pub what: What,
}

/// The frames `render` makes.
#[derive(clap::Subcommand, Debug)]
pub enum What {
    /// A reference-hole frame of one category, with the exact ellipse as truth.
    Hole(HoleArgs),
    /// The calibration board as the simulated cell's true camera sees it (for `calibrate`).
    Board(BoardArgs),
    /// A workpiece hole seen from a drill TCP pose (for `measure --pose`).
    Measurement(MeasurementArgs),
}

/// The options every form takes.
#[derive(clap::Args, Debug)]
pub struct Common {
    /// Seed of every random choice (case parameters, texture, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Frame size, px (default: the camera's, 1296x966 for the paper's camera).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(usize, usize)>,
    /// The PNG to write (atomically).
    #[arg(short = 'o', long = "output", value_name = "FRAME.png")]
    pub output: PathBuf,
    /// Also write the truth as JSON here (atomically).
    #[arg(long, value_name = "TRUTH.json")]
    pub truth: Option<PathBuf>,
}

/// Arguments of `render hole`.
#[derive(clap::Args, Debug)]
pub struct HoleArgs {
    /// The category of the case: clean, burrs, dust, heavy-noise, under-exposed, over-exposed,
    /// tilted, ring-light, chamfer, occluded, defocus, cfrp, pilot or sensor-5mp (16-bit).
    #[arg(long, default_value = "clean", value_parser = parse_category)]
    pub category: Category,
    /// Seed, size and outputs.
    #[command(flatten)]
    pub common: Common,
}

/// Arguments of `render board`.
#[derive(clap::Args, Debug)]
pub struct BoardArgs {
    /// Board description (TOML, see data/board.toml); default the paper's board, which is
    /// data/board.toml.
    #[arg(long, value_name = "BOARD.toml")]
    pub board: Option<PathBuf>,
    /// Seed, size and outputs.
    #[command(flatten)]
    pub common: Common,
}

/// Arguments of `render measurement`.
#[derive(clap::Args, Debug)]
pub struct MeasurementArgs {
    /// Drill TCP pose T_W_D at the image: X,Y,Z (mm),RX,RY,RZ (rotation vector, rad), the
    /// value `measure --pose` takes.
    #[arg(long, value_name = "X,Y,Z,RX,RY,RZ", allow_hyphen_values = true)]
    pub pose: String,
    /// Centre of the workpiece hole in the world, mm.
    #[arg(
        long,
        value_name = "X,Y,Z",
        allow_hyphen_values = true,
        default_value = "0,0,0"
    )]
    pub hole: String,
    /// Diameter of the hole's visible edge, mm.
    #[arg(long, value_name = "MM", default_value_t = 5.0)]
    pub diameter: f64,
    /// The board the camera was mounted for (its lever L; see `render board`).
    #[arg(long, value_name = "BOARD.toml")]
    pub board: Option<PathBuf>,
    /// Seed, size and outputs.
    #[command(flatten)]
    pub common: Common,
}

/// The command-line name of a category (kebab-case).
pub fn category_name(c: Category) -> &'static str {
    match c {
        Category::Clean => "clean",
        Category::Burrs => "burrs",
        Category::Dust => "dust",
        Category::HeavyNoise => "heavy-noise",
        Category::UnderExposed => "under-exposed",
        Category::OverExposed => "over-exposed",
        Category::Tilted => "tilted",
        Category::RingLight => "ring-light",
        Category::Chamfer => "chamfer",
        Category::Occluded => "occluded",
        Category::Defocus => "defocus",
        Category::Cfrp => "cfrp",
        Category::Pilot => "pilot",
        Category::Sensor5Mp => "sensor-5mp",
    }
}

/// Every category: `Category::ALL`, then `Category::REAL_SURFACES`.
fn categories() -> impl Iterator<Item = Category> {
    Category::ALL.into_iter().chain(Category::REAL_SURFACES)
}

//= spec/sim.md#the-render-command
//# `render hole` MUST accept every category by its kebab-case name and MUST refuse any other
//# name with an error that lists the valid ones.
fn parse_category(s: &str) -> Result<Category, String> {
    categories()
        .find(|c| category_name(*c) == s)
        .ok_or_else(|| {
            let names: Vec<&str> = categories().map(category_name).collect();
            format!(
                "unknown category {s:?}; the categories are {}",
                names.join(", ")
            )
        })
}

/// `WxH` with both sides in 16..=16384 px.
fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("size must be WIDTHxHEIGHT in px, each in 16..=16384, got {s:?}");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |t: &str| {
        t.trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (16..=16384).contains(n))
            .ok_or_else(bad)
    };
    Ok((side(w)?, side(h)?))
}

/// Runs `render`.
pub fn run(args: RenderArgs) -> Result<ExitCode, CliError> {
    let (common, frame, truth) = match args.what {
        What::Hole(a) => {
            let (frame, truth) = hole(&a)?;
            (a.common, frame, truth)
        }
        What::Board(a) => {
            let (frame, truth) = board(&a)?;
            (a.common, frame, truth)
        }
        What::Measurement(a) => {
            let (frame, truth) = measurement(&a)?;
            (a.common, frame, truth)
        }
    };
    for (k, h) in truth["holes"].as_array().into_iter().flatten().enumerate() {
        let id = h["id"].as_u64().unwrap_or(k as u64);
        let (w, ht) = (frame.width(), frame.height());
        if h["visibility"] == json!(Visibility::Partial) {
            eprintln!("warning: hole {id} is cut by the border of the {w}x{ht} px frame");
        } else if h["visibility"] == json!(Visibility::Outside) {
            eprintln!("warning: hole {id} is outside the {w}x{ht} px frame (not drawn)");
        }
    }
    //= spec/sim.md#the-render-command
    //# `render` MUST write the frame and the truth each atomically, and MUST NOT write anything
    //# when an argument is refused.
    let png = frame.encode_png().map_err(CliError::failed)?;
    let text = serde_json::to_string_pretty(&truth).map_err(CliError::failed)? + "\n";
    write(&common.output, &png)?;
    if let Some(t) = &common.truth {
        write(t, text.as_bytes())?;
    }
    outln!(
        "{}: {}x{} px, {}-bit{}",
        common.output.display(),
        frame.width(),
        frame.height(),
        match frame.bit_depth() {
            BitDepth::Eight => 8,
            BitDepth::Sixteen => 16,
        },
        match &common.truth {
            Some(t) => format!("; truth in {}", t.display()),
            None => String::new(),
        }
    );
    Ok(ExitCode::SUCCESS)
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    drillvision::atomic_file::write(path, bytes)
        .map_err(|e| CliError::failed(format!("cannot write {}: {e}", path.display())))
}

/// The pixel convention of every truth file.
const PIXEL_CONVENTION: &str =
    "(0, 0) is the centre of the top-left pixel, u to the right, v down (DESIGN.md)";

fn image_json(w: usize, h: usize, depth: BitDepth) -> Value {
    json!({
        "width": w,
        "height": h,
        "bit_depth": match depth { BitDepth::Eight => 8, BitDepth::Sixteen => 16 },
        "pixel_convention": PIXEL_CONVENTION,
    })
}

fn ellipse_json(id: usize, e: &TrueEllipse, vis: Visibility) -> Value {
    json!({
        "id": id,
        "centre_px": [e.centre.u, e.centre.v],
        "semi_axes_px": [e.semi_major.0, e.semi_minor.0],
        "angle_rad": e.angle.0,
        "visibility": vis,
    })
}

//= spec/sim.md#the-render-command
//# `render hole` MUST render the reference case of the category and seed, and its truth MUST
//# give the exact ellipse, the category, the seed, the image size and the camera's k_x and k_y.
fn hole(a: &HoleArgs) -> Result<(GreyImage, Value), CliError> {
    let mut spec = reference_case_spec(a.category, a.common.seed);
    if let Some((w, h)) = a.common.size {
        let old = PixelPoint::image_centre(spec.imaging.width, spec.imaging.height);
        spec.imaging.width = w;
        spec.imaging.height = h;
        let new = PixelPoint::image_centre(w, h);
        spec.hole.centre = PixelPoint::new(
            new.u + (spec.hole.centre.u - old.u),
            new.v + (spec.hole.centre.v - old.v),
        );
    }
    let r = spec.render().map_err(CliError::failed)?;
    let t = r
        .holes
        .first()
        .ok_or_else(|| CliError::failed("the simulator drew no hole"))?;
    let e = t.ellipse;
    let chamfer = spec.disturbances.surface.chamfer.map(|c| {
        json!({
            "outer_scale": c.outer_scale,
            "outer_semi_axes_px": [e.semi_major.0 * c.outer_scale, e.semi_minor.0 * c.outer_scale],
            "level": c.level,
        })
    });
    let mut h = ellipse_json(0, &e, t.visibility);
    h["rim_visible_fraction"] = json!(rim_visible_fraction(&e, &r.disturbances.overlays));
    h["chamfer"] = json!(chamfer);
    let truth = json!({
        "kind": "hole",
        "category": category_name(a.category),
        "seed": a.common.seed,
        "image": image_json(r.image.width(), r.image.height(), r.image.bit_depth()),
        "camera": {
            "k_x_mm_per_px": spec.hole.k_x.0,
            "k_y_mm_per_px": spec.hole.k_y.0,
            "model": "weak perspective (eq. 3): u = (W-1)/2 + x / k_x, v = (H-1)/2 + y / k_y",
        },
        "hole_diameter_mm": spec.hole.diameter.0,
        "tilt_rad": spec.hole.tilt.0,
        "tilt_axis_rad": spec.hole.tilt_axis.0,
        "holes": [h],
        "case": spec,
        "disturbances": r.disturbances,
    });
    Ok((r.image, truth))
}

fn load_board(path: &Option<PathBuf>) -> Result<Board, CliError> {
    match path {
        Some(p) => Board::load(p).map_err(CliError::failed),
        None => Ok(Board::paper()),
    }
}

/// The true camera for `board`, resized to `size` (the principal point stays at the centre).
fn true_camera(board: &Board, size: Option<(usize, usize)>) -> TrueCamera {
    let mut cam = ExperimentConfig::true_camera_for(board);
    if let Some((w, h)) = size {
        cam.width = w;
        cam.height = h;
    }
    cam
}

fn camera_json(cam: &TrueCamera, board: &Board) -> Value {
    let l = board.mandril_offset;
    let t_t_i = cam.t_t_i(l).translation_part();
    json!({
        "k_x_mm_per_px": cam.kx,
        "k_y_mm_per_px": cam.ky,
        "object_distance_mm": cam.z0,
        "alpha_rad": cam.alpha(l),
        "x0_mm": t_t_i.x,
        "y0_mm": t_t_i.y,
        "hand_eye": cam.t_d_t.matrix().rows,
        "model": "pinhole with the scales k_x, k_y at the object distance (src/robot/cell.rs); \
                  hand_eye is T_D_T, the camera TCP in the drill TCP frame, 4x4 row-major; \
                  alpha, x0, y0 are eq. (7)'s T_T_I for the board's lever",
    })
}

fn board_json(board: &Board) -> Value {
    json!({
        "hole_diameter_mm": board.hole_diameter.value(),
        "pitch_x_mm": board.pitch_x.value(),
        "pitch_y_mm": board.pitch_y.value(),
        "mandril_offset_mm": board.mandril_offset.value(),
        "holes_mm": board.holes.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
    })
}

/// The simulated camera of the cell with an error-free robot standing at `t_w_d`, and the
/// robot's actual pose (equal to `t_w_d`: the robot has no error).
fn sim_camera(
    cam: TrueCamera,
    scene: SimScene,
    t_w_d: Pose,
    seed: u64,
) -> Result<(SimCamera, Pose), CliError> {
    let exact = SimRobotConfig {
        delta_sigma_mm: 0.0,
        eps_sigma_rad: 0.0,
        tool_eps_z_sigma_rad: 0.0,
        repeatability_mm: 0.0,
        small_move_fraction: 0.0,
        ..SimRobotConfig::default()
    };
    let robot = SimRobot::new(exact, t_w_d).map_err(CliError::failed)?;
    let actual = robot.actual_pose();
    let sim = SimCamera::new(
        cam,
        scene,
        ImagingConfig::default(),
        Pose::identity(),
        robot,
        SimLight::default(),
        seed,
    );
    Ok((sim, actual))
}

fn truth_holes(cam: &SimCamera) -> Result<Vec<TrueEllipse>, CliError> {
    cam.truth()
        .into_iter()
        .map(|e| e.ok_or_else(|| CliError::failed("a hole is behind the camera")))
        .collect()
}

//= spec/sim.md#the-render-command
//# `render board` MUST render the board as the simulated cell's true camera sees it, and its
//# truth MUST give that camera's k_x, k_y, alpha, x0, y0 and hand-eye.
fn board(a: &BoardArgs) -> Result<(GreyImage, Value), CliError> {
    let board = load_board(&a.board)?;
    let cam = true_camera(&board, a.common.size);
    let (mut sim, _) = sim_camera(
        cam,
        SimScene::Board(board.clone()),
        Pose::identity(),
        a.common.seed,
    )?;
    let holes = truth_holes(&sim)?;
    let image = sim.grab().map_err(CliError::failed)?.image;
    let (w, h) = (image.width(), image.height());
    let truth = json!({
        "kind": "board",
        "seed": a.common.seed,
        "image": image_json(w, h, image.bit_depth()),
        "camera": camera_json(&cam, &board),
        "board": board_json(&board),
        "holes": holes
            .iter()
            .enumerate()
            .map(|(k, e)| ellipse_json(k + 1, e, visibility(e, w, h)))
            .collect::<Vec<_>>(),
    });
    Ok((image, truth))
}

//= spec/sim.md#the-render-command
//# `render measurement` MUST render the hole as the same true camera sees it with the drill TCP
//# at the given pose, and its truth MUST give the hole's deviation from the true camera TCP in mm.
fn measurement(a: &MeasurementArgs) -> Result<(GreyImage, Value), CliError> {
    let p = super::numbers("--pose", &a.pose, 6)?;
    let t_w_d = super::measure::pose_of("--pose", &a.pose)?;
    let hole = super::numbers("--hole", &a.hole, 3)?;
    if !(a.diameter.is_finite() && a.diameter > 0.0 && a.diameter <= 1e3) {
        return Err(CliError::usage(format!(
            "--diameter must be a positive number of mm up to 1000, got {}",
            a.diameter
        )));
    }
    let board = load_board(&a.board)?;
    let cam = true_camera(&board, a.common.size);
    let scene = SimScene::Workpiece(vec![([hole[0], hole[1], hole[2]], a.diameter)]);
    let (mut sim, t_w_d) = sim_camera(cam, scene, t_w_d, a.common.seed)?;
    let e = *truth_holes(&sim)?
        .first()
        .ok_or_else(|| CliError::failed("the simulator drew no hole"))?;
    let image = sim.grab().map_err(CliError::failed)?.image;
    let (w, h) = (image.width(), image.height());
    let p_w = SpacePoint::new(hole[0], hole[1], hole[2]);
    let p_d = t_w_d.inverse().transform_point(p_w);
    let p_t = (t_w_d * cam.t_d_t).inverse().transform_point(p_w);
    let mut hj = ellipse_json(1, &e, visibility(&e, w, h));
    hj["deviation_tcp_mm"] = json!([p_t.x, p_t.y]);
    let truth = json!({
        "kind": "measurement",
        "seed": a.common.seed,
        "image": image_json(w, h, image.bit_depth()),
        "camera": camera_json(&cam, &board),
        "pose_t_w_d": p,
        "hole_world_mm": hole,
        "hole_diameter_mm": a.diameter,
        "deviation_tcp_mm": [p_t.x, p_t.y],
        "hole_tcp_mm": [p_t.x, p_t.y, p_t.z],
        "hole_drill_mm": [p_d.x, p_d.y, p_d.z],
        "holes": [hj],
    });
    Ok((image, truth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_category_has_a_distinct_name_that_parses_back() {
        let names: Vec<&str> = categories().map(category_name).collect();
        assert_eq!(names.len(), 14);
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        for c in categories() {
            assert_eq!(parse_category(category_name(c)), Ok(c));
        }
        let e = parse_category("ringlight").unwrap_err();
        assert!(e.contains("ring-light") && e.contains("sensor-5mp"), "{e}");
    }

    #[test]
    fn sizes_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        for s in [
            "640",
            "0x480",
            "640x",
            "x",
            "15x100",
            "100x16385",
            "-1x5",
            "axb",
        ] {
            assert!(parse_size(s).is_err(), "{s}");
        }
    }
}
