//! The cell file of the console's Configuration page (paper Section 2.2, Fig. 6: "system
//! configuration manages various coordinate frames of the robotic drilling system (world frame,
//! robot base frame, drill TCP, etc.) as well as the setting of names and paths of data files").
//!
//! TOML, every key checked (`deny_unknown_fields`), every value validated with an error that
//! names its key; saved atomically (`atomic_file`). Relative paths are relative to the folder
//! of the cell file (the current directory for the built-in default cell).

use crate::calib::Board;
use crate::input_file::ContentError;
use crate::measure::{IterativeConfig, SearchConfig};
use crate::pose::{Pose, SpacePoint};
use crate::units::Radians;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The format tag of a cell file.
pub const CELL_FORMAT: &str = "drillvision-cell/1";

/// A pose in a cell file: position in mm and rotation vector in rad.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseEntry {
    /// Translation, mm.
    pub position_mm: [f64; 3],
    /// Rotation vector (axis times angle), rad.
    pub rotation_rad: [f64; 3],
}

impl PoseEntry {
    /// The identity pose.
    pub const IDENTITY: PoseEntry = PoseEntry {
        position_mm: [0.0; 3],
        rotation_rad: [0.0; 3],
    };

    /// The pose it describes.
    pub fn pose(&self) -> Pose {
        let [x, y, z] = self.position_mm;
        Pose::from_rotation_vector(self.rotation_rad.map(Radians), SpacePoint::new(x, y, z))
    }

    fn check(&self, key: &str) -> Result<(), CellError> {
        if let Some(v) = self.position_mm.iter().find(|v| !v.is_finite()) {
            return Err(CellError::field(
                format!("{key}.position_mm"),
                format!("{v} is not a finite number of mm"),
            ));
        }
        if let Some(v) = self.rotation_rad.iter().find(|v| !v.is_finite()) {
            return Err(CellError::field(
                format!("{key}.rotation_rad"),
                format!("{v} is not a finite angle"),
            ));
        }
        let angle = self.rotation_rad.iter().map(|v| v * v).sum::<f64>().sqrt();
        if angle > std::f64::consts::PI + 1e-9 {
            return Err(CellError::field(
                format!("{key}.rotation_rad"),
                format!("rotation of {angle:.4} rad exceeds pi (write the shorter rotation)"),
            ));
        }
        Ok(())
    }
}

/// The frames of the cell.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frames {
    /// `T_W_B`: the robot base B in the world W.
    pub robot_base_in_world: PoseEntry,
    /// `T_F_D`: the drill TCP D on the robot flange F (the tool frame the controller is set
    /// to; the robot reports `T_B_D` through it). Informational for the simulated robot.
    pub drill_tcp_in_flange: PoseEntry,
}

/// Names and paths of the data files (relative to the cell file's folder).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Files {
    /// The board description (TOML); absent: the paper's board (`data/board.toml`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub board: Option<PathBuf>,
    /// The calibration file (JSON) the console loads at start and saves to.
    pub calibration: PathBuf,
    /// The XML records the measurements are appended to.
    pub records: PathBuf,
    /// The reference holes: `id,name,x,y,z` (world mm); absent: the paper's Table 1 targets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_holes: Option<PathBuf>,
    /// The positions to drill, corrected by the compensation (`id,name,x,y,z`); absent: the
    /// reference holes themselves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drill_positions: Option<PathBuf>,
    /// The uncertainty budget (TOML); absent: the shipped `data/budgets/paper.toml`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget: Option<PathBuf>,
    /// Folder for board images, budget reports and corrected positions.
    pub data_dir: PathBuf,
}

/// Settings of the measurement actions.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSettings {
    /// Fraction of the deviation commanded per step (0 < gain <= 1.5).
    pub gain: f64,
    /// Convergence tolerance at the camera TCP, mm.
    pub tolerance_mm: f64,
    /// Largest number of images of an iterative measurement.
    pub max_iterations: usize,
    /// Largest single servo move and accumulated servo motion, mm.
    pub safety_limit_mm: f64,
    /// Feature search step, mm.
    pub search_step_mm: f64,
    /// Feature search rings (1 ring = 8 positions).
    pub search_rings: usize,
    /// Longest approach move to a nominal hole the console commands, mm.
    pub max_approach_mm: f64,
}

impl Default for MeasurementSettings {
    fn default() -> Self {
        let it = IterativeConfig::default();
        Self {
            gain: it.gain,
            tolerance_mm: it.tolerance_mm,
            max_iterations: it.max_iterations,
            safety_limit_mm: it.safety_limit_mm,
            search_step_mm: 10.0,
            search_rings: 2,
            max_approach_mm: 300.0,
        }
    }
}

impl MeasurementSettings {
    /// The servo loop's settings.
    pub fn iterative(&self) -> IterativeConfig {
        IterativeConfig {
            gain: self.gain,
            tolerance_mm: self.tolerance_mm,
            max_iterations: self.max_iterations,
            safety_limit_mm: self.safety_limit_mm,
        }
    }

    /// The feature search's settings.
    pub fn search(&self) -> SearchConfig {
        SearchConfig {
            step_mm: self.search_step_mm,
            rings: self.search_rings,
        }
    }
}

/// The robot the console drives.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RobotSettings {
    /// The simulated robot of the simulated cell (`robot::SimRobot`), called directly.
    Simulated {
        /// Seed of the robot's errors, the workpiece's and the camera's noise.
        seed: u64,
    },
    /// The simulated cell with its robot reached over KUKAVARPROXY: a simulated controller
    /// (`robot::kuka::SimController`) on loopback serves the simulated robot, and the console
    /// drives it through the KUKA link (`robot::kuka::KukaRobot`), as it would a real KRC.
    SimulatedKukavarproxy {
        /// Seed of the robot's errors, the workpiece's and the camera's noise.
        seed: u64,
    },
}

/// The simulated cell's imaging.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SimImaging {
    /// Noise, blur, texture and falloff of `sim::ImagingConfig::default()`.
    Realistic,
    /// `sim::ImagingConfig::ideal()`: faster to render.
    Ideal,
}

/// A cell file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFile {
    /// Always [`CELL_FORMAT`].
    pub format: String,
    /// Name of the cell, shown on the pages.
    pub name: String,
    /// The cell's frames.
    pub frames: Frames,
    /// The data files.
    pub files: Files,
    /// The measurement settings.
    #[serde(default)]
    pub measurement: MeasurementSettings,
    /// The robot.
    pub robot: RobotSettings,
    /// Imaging of the simulated camera.
    #[serde(default = "default_imaging")]
    pub imaging: SimImaging,
}

fn default_imaging() -> SimImaging {
    SimImaging::Realistic
}

/// What is wrong with a cell file.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum CellError {
    /// A value out of range; `field` is its key (dotted path).
    #[error("{field}: {reason}")]
    Field {
        /// The key, e.g. `measurement.gain`.
        field: String,
        /// Why it is refused.
        reason: String,
    },
    /// Not a TOML cell file (syntax, unknown or missing key: the message names it).
    #[error("{0}")]
    Content(#[from] ContentError),
    /// The file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

impl CellError {
    fn field(field: impl Into<String>, reason: impl Into<String>) -> Self {
        CellError::Field {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The key a validation error names (None for syntax and I/O errors).
    pub fn field_name(&self) -> Option<&str> {
        match self {
            CellError::Field { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl Default for CellFile {
    /// The built-in simulated cell: the robot base at the world origin, the drill TCP 250 mm
    /// from the flange, the paper's board, budget and Table 1 holes, outputs in `console-data/`.
    fn default() -> Self {
        Self {
            format: CELL_FORMAT.into(),
            name: "simulated cell".into(),
            frames: Frames {
                robot_base_in_world: PoseEntry::IDENTITY,
                drill_tcp_in_flange: PoseEntry {
                    position_mm: [0.0, 0.0, 250.0],
                    rotation_rad: [0.0; 3],
                },
            },
            files: Files {
                board: None,
                calibration: "console-data/calibration.json".into(),
                records: "console-data/records.xml".into(),
                nominal_holes: None,
                drill_positions: None,
                budget: None,
                data_dir: "console-data".into(),
            },
            measurement: MeasurementSettings::default(),
            robot: RobotSettings::Simulated { seed: 1 },
            imaging: SimImaging::Realistic,
        }
    }
}

impl CellFile {
    /// Parses and validates a cell file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, CellError> {
        let c: CellFile =
            toml::from_str(text).map_err(|e| ContentError::from(format!("cell file: {e}")))?;
        c.validate()?;
        Ok(c)
    }

    /// The TOML text.
    pub fn to_toml(&self) -> String {
        format!(
            "# drillvision cell file: frames of the cell, data files, measurement settings.\n\
             # Poses: position in mm, rotation vector in rad. Relative paths are relative to\n\
             # this file's folder.\n{}",
            toml::to_string(self).unwrap_or_default()
        )
    }

    /// Reads a cell file (bounded read).
    pub fn load(path: &Path) -> Result<Self, CellError> {
        let text = crate::input_file::read_text_bounded(path, crate::input_file::SETTINGS_LIMIT)
            .map_err(|e| CellError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            CellError::Content(c) => CellError::Io {
                path: path.display().to_string(),
                message: c.to_string(),
            },
            other => other,
        })
    }

    /// Validates, then writes the file atomically.
    pub fn save(&self, path: &Path) -> Result<(), CellError> {
        self.validate()?;
        crate::atomic_file::write(path, self.to_toml().as_bytes()).map_err(|e| CellError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Checks every value; the error names the key.
    pub fn validate(&self) -> Result<(), CellError> {
        if self.format != CELL_FORMAT {
            return Err(CellError::field(
                "format",
                format!("is {:?}, expected {CELL_FORMAT:?}", self.format),
            ));
        }
        if self.name.trim().is_empty() {
            return Err(CellError::field("name", "must not be empty"));
        }
        self.frames
            .robot_base_in_world
            .check("frames.robot_base_in_world")?;
        self.frames
            .drill_tcp_in_flange
            .check("frames.drill_tcp_in_flange")?;
        for (key, p) in [
            ("files.calibration", Some(&self.files.calibration)),
            ("files.records", Some(&self.files.records)),
            ("files.data_dir", Some(&self.files.data_dir)),
            ("files.board", self.files.board.as_ref()),
            ("files.nominal_holes", self.files.nominal_holes.as_ref()),
            ("files.drill_positions", self.files.drill_positions.as_ref()),
            ("files.budget", self.files.budget.as_ref()),
        ] {
            if let Some(p) = p {
                if p.as_os_str().is_empty() {
                    return Err(CellError::field(key, "must not be empty"));
                }
            }
        }
        let m = &self.measurement;
        m.iterative().validate().map_err(|e| match e {
            crate::measure::MeasureError::InvalidConfig { field, reason, .. } => {
                CellError::field(format!("measurement.{field}"), reason)
            }
            other => CellError::field("measurement", other.to_string()),
        })?;
        if !(m.search_step_mm.is_finite() && m.search_step_mm > 0.0) {
            return Err(CellError::field(
                "measurement.search_step_mm",
                "must be a positive number of mm",
            ));
        }
        if m.search_rings > 10 {
            return Err(CellError::field(
                "measurement.search_rings",
                "at most 10 rings (441 positions)",
            ));
        }
        if !(m.max_approach_mm.is_finite() && m.max_approach_mm > 0.0) {
            return Err(CellError::field(
                "measurement.max_approach_mm",
                "must be a positive number of mm",
            ));
        }
        Ok(())
    }

    /// A path of the cell resolved against `base` (the cell file's folder).
    pub fn resolve(base: &Path, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    }

    /// The board: the file's, or the paper's.
    pub fn board(&self, base: &Path) -> Result<Board, CellError> {
        match &self.files.board {
            Some(p) => {
                let path = Self::resolve(base, p);
                Board::load(&path).map_err(|e| CellError::field("files.board", e.to_string()))
            }
            None => Ok(Board::paper()),
        }
    }
}

/// A reference hole of the cell: identity, name and nominal position (world mm).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NominalHole {
    /// Hole id (number in the drilling program).
    pub id: u32,
    /// Name.
    pub name: String,
    /// Nominal centre, world mm.
    pub nominal_mm: [f64; 3],
}

/// The reference holes of the cell: the `files.nominal_holes` file, or the paper's Table 1
/// target centres named R1..R6.
pub fn nominal_holes(cell: &CellFile, base: &Path) -> Result<Vec<NominalHole>, CellError> {
    let Some(p) = &cell.files.nominal_holes else {
        return Ok(crate::measure::experiment::TABLE1_TARGETS
            .iter()
            .enumerate()
            .map(|(i, p)| NominalHole {
                id: i as u32 + 1,
                name: format!("R{}", i + 1),
                nominal_mm: *p,
            })
            .collect());
    };
    let path = CellFile::resolve(base, p);
    let bad = |m: String| CellError::field("files.nominal_holes", m);
    let text = crate::input_file::read_text_bounded(&path, crate::input_file::DATA_LIMIT)
        .map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let rows = crate::measure::compensate::parse_holes_csv(&text)
        .map_err(|e| bad(format!("{}:{e}", path.display())))?;
    rows.into_iter()
        .map(|r| {
            let id = r.id.trim().parse::<u32>().map_err(|_| {
                bad(format!(
                    "{}: hole id {:?} is not a whole number",
                    path.display(),
                    r.id
                ))
            })?;
            Ok(NominalHole {
                id,
                name: r.name,
                nominal_mm: r.p,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_cell_round_trips_and_validates() {
        let c = CellFile::default();
        c.validate().unwrap();
        assert_eq!(CellFile::from_toml_str(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn errors_name_the_key() {
        let mut c = CellFile::default();
        c.measurement.gain = 2.0;
        assert_eq!(
            c.validate().unwrap_err().field_name(),
            Some("measurement.gain")
        );
        let mut c = CellFile::default();
        c.frames.robot_base_in_world.position_mm[1] = f64::NAN;
        assert_eq!(
            c.validate().unwrap_err().field_name(),
            Some("frames.robot_base_in_world.position_mm")
        );
        let text = CellFile::default()
            .to_toml()
            .replace("[files]", "[files]\nbogus = 1");
        let e = CellFile::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("bogus"), "{e}");
    }
}
