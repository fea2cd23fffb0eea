//! The XML measurement records (paper Section 2.2: "this deviation information is recorded in an
//! XML file and used to modify the nominal robotic drilling positions by error compensation").
//! The schema is in `spec/xml-record.md`. Appending rewrites the whole file through a temporary
//! file and a rename, so a crash leaves the old complete file or the new complete file.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format tag of a records file (attribute `format` of the root element).
pub const RECORDS_FORMAT: &str = "drillvision-records/1";

/// What went wrong with a records file.
#[derive(Debug, thiserror::Error)]
pub enum RecordsError {
    /// The file could not be read or written.
    #[error("records file {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The file is not a records file of this format (it is left untouched).
    #[error("records file {path} is not valid: {message} (left untouched)")]
    Invalid {
        /// The path.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A record holds a non-finite number or an empty field.
    #[error("invalid record: {0}")]
    InvalidRecord(String),
}

/// A point or displacement in 3-D, mm.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Xyz {
    /// X, mm.
    #[serde(rename = "@x_mm")]
    pub x_mm: f64,
    /// Y, mm.
    #[serde(rename = "@y_mm")]
    pub y_mm: f64,
    /// Z, mm.
    #[serde(rename = "@z_mm")]
    pub z_mm: f64,
}

impl Xyz {
    /// From an array.
    pub fn from_array(p: [f64; 3]) -> Self {
        Self {
            x_mm: p[0],
            y_mm: p[1],
            z_mm: p[2],
        }
    }

    /// As an array.
    pub fn to_array(self) -> [f64; 3] {
        [self.x_mm, self.y_mm, self.z_mm]
    }
}

/// A displacement in a plane (the camera TCP XY plane), mm.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Xy {
    /// X, mm.
    #[serde(rename = "@x_mm")]
    pub x_mm: f64,
    /// Y, mm.
    #[serde(rename = "@y_mm")]
    pub y_mm: f64,
}

/// One measurement of one reference hole.
//= spec/xml-record.md#content
//# Every record MUST hold the hole id, name, nominal position, the deviation at the camera TCP and
//# in the world frame, the method, the number of iterations, the residual, the calibration
//# identity, the timestamp and the software version.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Hole identity (number in the drilling program).
    #[serde(rename = "@id")]
    pub hole_id: u32,
    /// Hole name.
    #[serde(rename = "@name")]
    pub name: String,
    /// Nominal position of the hole, world frame.
    pub nominal: Xyz,
    /// Measured deviation of the hole from the nominal position, in the camera TCP frame at
    /// the measurement start pose.
    pub deviation_tcp: Xy,
    /// The same deviation in the world frame.
    pub deviation_world: Xyz,
    /// `non-iterative` or `iterative`.
    pub method: String,
    /// Images used (1 for non-iterative).
    pub iterations: u32,
    /// Deviation still seen at the camera TCP in the last image, mm (the loop's residual;
    /// for non-iterative measurement the measured deviation itself).
    pub residual_mm: f64,
    /// Identity of the calibration used (method, board-image hash, time).
    pub calibration: String,
    /// Time of the measurement, UTC, RFC 3339.
    pub timestamp: String,
    /// Software that made the measurement.
    pub software_version: String,
}

impl Record {
    /// The measured (actual) position of the hole, world frame: nominal + deviation.
    pub fn measured_world(&self) -> [f64; 3] {
        [
            self.nominal.x_mm + self.deviation_world.x_mm,
            self.nominal.y_mm + self.deviation_world.y_mm,
            self.nominal.z_mm + self.deviation_world.z_mm,
        ]
    }

    fn check(&self) -> Result<(), RecordsError> {
        let nums = [
            self.nominal.x_mm,
            self.nominal.y_mm,
            self.nominal.z_mm,
            self.deviation_tcp.x_mm,
            self.deviation_tcp.y_mm,
            self.deviation_world.x_mm,
            self.deviation_world.y_mm,
            self.deviation_world.z_mm,
            self.residual_mm,
        ];
        //= spec/xml-record.md#content
        //# A record with a non-finite number MUST be refused before anything is written.
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(RecordsError::InvalidRecord(format!(
                "hole {} ({}) has a non-finite number",
                self.hole_id, self.name
            )));
        }
        if self.method != "iterative" && self.method != "non-iterative" {
            return Err(RecordsError::InvalidRecord(format!(
                "hole {}: method {:?} is neither iterative nor non-iterative",
                self.hole_id, self.method
            )));
        }
        Ok(())
    }
}

/// A records file: all measurements, in the order they were made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "measurements")]
pub struct Records {
    /// Always [`RECORDS_FORMAT`].
    #[serde(rename = "@format")]
    pub format: String,
    /// The measurements.
    #[serde(rename = "measurement", default)]
    pub records: Vec<Record>,
}

impl Default for Records {
    fn default() -> Self {
        Self {
            format: RECORDS_FORMAT.to_string(),
            records: vec![],
        }
    }
}

impl Records {
    /// The XML text (UTF-8, two-space indentation).
    pub fn to_xml(&self) -> Result<String, RecordsError> {
        for r in &self.records {
            r.check()?;
        }
        let mut body = String::new();
        let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some("measurements"))
            .map_err(|e| RecordsError::InvalidRecord(e.to_string()))?;
        ser.indent(' ', 2);
        self.serialize(ser)
            .map_err(|e| RecordsError::InvalidRecord(e.to_string()))?;
        Ok(format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
        ))
    }

    /// Parses a records file's text.
    //= spec/xml-record.md#content
    //# Reading a file that was written MUST give back the same records.
    pub fn from_xml(text: &str) -> Result<Self, String> {
        let r: Records = quick_xml::de::from_str(text).map_err(|e| e.to_string())?;
        if r.format != RECORDS_FORMAT {
            return Err(format!(
                "format is {:?}, expected {RECORDS_FORMAT:?}",
                r.format
            ));
        }
        for rec in &r.records {
            rec.check().map_err(|e| e.to_string())?;
        }
        Ok(r)
    }

    /// Reads a records file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RecordsError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RecordsError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_xml(&text).map_err(|message| RecordsError::Invalid {
            path: path.display().to_string(),
            message,
        })
    }

    /// Writes the whole file atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), RecordsError> {
        let path = path.as_ref();
        let xml = self.to_xml()?;
        crate::atomic_file::write(path, xml.as_bytes()).map_err(|e| RecordsError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}

/// Appends one record to the file at `path` (created when absent).
///
/// The existing file is read and checked first; if it is not a valid records file it is left
/// untouched and the call fails. The new file is written to a temporary file in the same folder
/// and renamed over the old one.
pub fn append(path: impl AsRef<Path>, record: Record) -> Result<(), RecordsError> {
    let path = path.as_ref();
    record.check()?;
    let mut all = if path.exists() {
        Records::load(path)?
    } else {
        Records::default()
    };
    all.records.push(record);
    //= spec/xml-record.md#writing
    //# Appending a record MUST write the complete new file to a temporary file in the same
    //# folder and rename it over the old one, so that the file is never half-written.
    //= spec/xml-record.md#writing
    //# An existing file that is not a valid records file MUST be left untouched and the append
    //# MUST fail with an error naming the file.
    all.save(path)
}
