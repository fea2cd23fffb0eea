//! `drillvision measure`: non-iterative measurement of one reference-hole image (Section 2.2).
//!
//! ```text
//! drillvision measure --calibration FILE IMAGE [--format text|json]
//!                     [--records FILE --hole-id N --name S --nominal X,Y,Z --pose X,Y,Z,RX,RY,RZ]
//!                     [--robot HOST:PORT [--base X,Y,Z,RX,RY,RZ]]
//! ```
//!
//! JSON: `{"image", "center_px": [u, v], "rms_px", "deviation_tcp_mm": [x, y],
//! "hole_drill_mm": [x, y], "calibration"}` and, with `--pose` (the drill TCP pose `T_W_D` when
//! the image was taken: position in mm, rotation vector in rad), `"hole_world_mm": [x, y, z]`.
//! `--robot` reads the pose from a KUKA controller instead (`$POS_ACT` over KUKAVARPROXY,
//! spec/robot-link.md), composed with the robot base `--base` (`T_W_B`).
//! With `--records`, the measurement is appended to the XML records file (atomically).

use super::CliError;
use drillvision::calib::Calibration;
use drillvision::detect::{self, DetectorConfig};
use drillvision::image::GreyImage;
use drillvision::measure::records::{append_with_timeout, Record, Xy, Xyz};
use drillvision::pose::{Pose, SpacePoint};
use drillvision::units::Radians;
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A readable line.
    Text,
    /// One JSON object.
    Json,
}

/// Arguments of `drillvision measure`.
#[derive(clap::Args, Debug)]
pub struct MeasureArgs {
    /// Calibration file written by `calibrate`.
    #[arg(long, value_name = "FILE")]
    pub calibration: PathBuf,
    /// Image of the reference hole.
    #[arg(value_name = "IMAGE")]
    pub image: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Append the measurement to this XML records file (needs --hole-id, --name, --nominal, --pose).
    #[arg(long, value_name = "records.xml")]
    pub records: Option<PathBuf>,
    /// Hole id for the record (with --records).
    #[arg(long, requires = "records")]
    pub hole_id: Option<u32>,
    /// Hole name for the record (with --records).
    #[arg(long, requires = "records")]
    pub name: Option<String>,
    /// Nominal hole position, world mm: X,Y,Z (with --records).
    #[arg(
        long,
        value_name = "X,Y,Z",
        allow_hyphen_values = true,
        requires = "records"
    )]
    pub nominal: Option<String>,
    /// Drill TCP pose T_W_D at the image: X,Y,Z (mm),RX,RY,RZ (rotation vector, rad).
    #[arg(
        long,
        value_name = "X,Y,Z,RX,RY,RZ",
        allow_hyphen_values = true,
        conflicts_with = "robot"
    )]
    pub pose: Option<String>,
    /// Read the drill TCP pose T_B_D from a KUKA controller's $POS_ACT over KUKAVARPROXY
    /// (host:port) instead of --pose; the image must have been taken at the robot's pose.
    #[arg(long, value_name = "HOST:PORT")]
    pub robot: Option<String>,
    /// With --robot: the robot base in the world, T_W_B: X,Y,Z (mm),RX,RY,RZ (rotation vector,
    /// rad); default the identity (world = robot base).
    #[arg(
        long,
        value_name = "X,Y,Z,RX,RY,RZ",
        allow_hyphen_values = true,
        requires = "robot"
    )]
    pub base: Option<String>,
}

/// A pose from six numbers: position in mm, rotation vector in rad.
pub fn pose_of(what: &str, text: &str) -> Result<Pose, CliError> {
    let v = super::numbers(what, text, 6)?;
    Ok(Pose::from_rotation_vector(
        [v[3], v[4], v[5]].map(Radians),
        SpacePoint::new(v[0], v[1], v[2]),
    ))
}

/// The drill TCP pose `T_W_D` at the image: `--pose`, or `--base` times the robot's `$POS_ACT`.
fn image_pose(args: &MeasureArgs) -> Result<Option<Pose>, CliError> {
    if let Some(p) = &args.pose {
        return pose_of("--pose", p).map(Some);
    }
    let Some(address) = &args.robot else {
        return Ok(None);
    };
    let t_w_b = match &args.base {
        Some(b) => pose_of("--base", b)?,
        None => Pose::identity(),
    };
    use drillvision::robot::kuka::{KukaRobot, LinkConfig};
    use drillvision::robot::Robot;
    let robot = KukaRobot::connect(LinkConfig::new(address.clone())).map_err(CliError::failed)?;
    let t_b_d = robot.pose().map_err(CliError::failed)?;
    Ok(Some(t_w_b * t_b_d))
}

/// Runs `measure`.
pub fn run(args: MeasureArgs) -> Result<ExitCode, CliError> {
    let cal = Calibration::load(&args.calibration)?;
    let timeout = super::lock_timeout()?;
    // The record's numbers are checked before the image is decoded.
    let nominal = args
        .nominal
        .as_deref()
        .map(|n| super::numbers("--nominal", n, 3))
        .transpose()?;
    if args.records.is_some()
        && (args.hole_id.is_none()
            || args.name.is_none()
            || nominal.is_none()
            || (args.pose.is_none() && args.robot.is_none()))
    {
        return Err(CliError::usage(
            "--records needs --hole-id, --name, --nominal and --pose (or --robot)",
        ));
    }
    let pose = image_pose(&args)?;
    //= spec/inputs.md#image-decoding
    //# `measure` MUST compare the image size in the file's header with the calibration's
    //# before decoding any pixel.
    let image = GreyImage::load_sized(
        &args.image,
        &super::decode_limits()?,
        cal.image_width,
        cal.image_height,
    )
    .map_err(|e| {
        CliError::failed(format!(
            "{e}; the calibration {} is for {}x{} px images",
            args.calibration.display(),
            cal.image_width,
            cal.image_height
        ))
    })?;
    let d = detect::detect(
        &image,
        detect::Method::default(),
        &DetectorConfig::default(),
    )
    .map_err(|e| CliError::failed(format!("{}: {e}", args.image.display())))?;
    let dev = cal.pixel_to_tcp(d.center);
    let drill = cal.tcp_to_drill(dev);
    let world = pose.map(|t| t.transform_point(SpacePoint::on_plane(drill)));
    if let Some(path) = &args.records {
        let (Some(id), Some(name), Some(nom), Some(w)) =
            (args.hole_id, args.name.clone(), nominal, world)
        else {
            return Err(CliError::usage(
                "--records needs --hole-id, --name, --nominal and --pose (or --robot)",
            ));
        };
        append_with_timeout(
            path,
            Record {
                hole_id: id,
                name,
                nominal: Xyz::from_array([nom[0], nom[1], nom[2]]),
                deviation_tcp: Xy {
                    x_mm: dev.x,
                    y_mm: dev.y,
                },
                deviation_world: Xyz::from_array([w.x - nom[0], w.y - nom[1], w.z - nom[2]]),
                method: "non-iterative".into(),
                iterations: 1,
                residual_mm: dev.norm().value(),
                calibration: cal.identity(),
                timestamp: drillvision::calib::file::utc_now_rfc3339(),
                software_version: drillvision::SOFTWARE_VERSION.into(),
            },
            timeout,
        )?;
    }
    match args.format {
        Format::Json => {
            let mut o = serde_json::json!({
                "image": args.image.display().to_string(),
                "center_px": [d.center.u, d.center.v],
                "rms_px": d.rms_px.value(),
                "deviation_tcp_mm": [dev.x, dev.y],
                "hole_drill_mm": [drill.x, drill.y],
                "calibration": cal.identity(),
            });
            if let Some(w) = world {
                o["hole_world_mm"] = serde_json::json!([w.x, w.y, w.z]);
            }
            outln!("{o}");
        }
        Format::Text => {
            outln!(
                "{}: hole at ({:.3}, {:.3}) px (rms {:.3} px); deviation from the camera TCP \
                 ({:+.4}, {:+.4}) mm; in the drill TCP frame ({:+.4}, {:+.4}) mm",
                args.image.display(),
                d.center.u,
                d.center.v,
                d.rms_px.value(),
                dev.x,
                dev.y,
                drill.x,
                drill.y
            );
            if let Some(w) = world {
                outln!("  world: ({:.4}, {:.4}, {:.4}) mm", w.x, w.y, w.z);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
