//! The XML measurement records (paper Section 2.2: "this deviation information is recorded in an
//! XML file and used to modify the nominal robotic drilling positions by error compensation").
//! The schema is in `spec/xml-record.md`. Appending rewrites the whole file through a temporary
//! file and a rename, so a crash leaves the old complete file or the new complete file, and
//! holds a lock on the sidecar file `records.xml.lock` from the read to the rename, so that
//! concurrent writers keep every record. A file that is not well-formed XML 1.0 with one
//! `<measurements>` root is refused whole (and left untouched), never read in part.

use crate::input_file::ContentError;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Duration;

/// The format tag of a records file (attribute `format` of the root element).
pub const RECORDS_FORMAT: &str = "drillvision-records/1";

/// What went wrong with a records file.
#[non_exhaustive]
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
    /// The record of a measurement of the hole `hole_id` (`name`, nominal centre `nominal`
    /// in world mm) made with `calibration`, stamped now: the deviation in the world frame is
    /// the measured world position minus the nominal one.
    pub fn from_measurement(
        m: &super::Measurement,
        hole_id: u32,
        name: &str,
        nominal: [f64; 3],
        calibration: &crate::calib::Calibration,
    ) -> Self {
        Record {
            hole_id,
            name: name.to_string(),
            nominal: Xyz::from_array(nominal),
            deviation_tcp: Xy {
                x_mm: m.deviation_tcp.x,
                y_mm: m.deviation_tcp.y,
            },
            deviation_world: Xyz::from_array([
                m.hole_world[0] - nominal[0],
                m.hole_world[1] - nominal[1],
                m.hole_world[2] - nominal[2],
            ]),
            method: m.mode.name().to_string(),
            iterations: m.iterations as u32,
            residual_mm: m.residual_mm,
            calibration: calibration.identity(),
            timestamp: crate::calib::file::utc_now_rfc3339(),
            software_version: crate::SOFTWARE_VERSION.to_string(),
        }
    }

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
        //= spec/xml-record.md#content
        //# A record whose text fields hold a control character MUST be refused before anything
        //# is written.
        for (field, text) in [
            ("name", &self.name),
            ("method", &self.method),
            ("calibration", &self.calibration),
            ("timestamp", &self.timestamp),
            ("software_version", &self.software_version),
        ] {
            if let Some(c) = text.chars().find(|c| c.is_control() || !is_xml_char(*c)) {
                return Err(RecordsError::InvalidRecord(format!(
                    "hole {}: {field} {text:?} holds the control character U+{:04X}, which a \
                     records file does not hold",
                    self.hole_id, c as u32
                )));
            }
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
    pub fn from_xml(text: &str) -> Result<Self, ContentError> {
        Ok(Self::from_xml_text(text)?)
    }

    fn from_xml_text(text: &str) -> Result<Self, String> {
        well_formed(text)?;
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
        let text = crate::input_file::read_text_bounded(path, crate::input_file::DATA_LIMIT)
            .map_err(|e| RecordsError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        Self::from_xml(&text).map_err(|e| RecordsError::Invalid {
            path: path.display().to_string(),
            message: e.to_string(),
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

/// True for the characters XML 1.0 can hold (production `Char` of the XML 1.0 recommendation,
/// section 2.2): tab, line feed, carriage return, U+0020-U+D7FF, U+E000-U+FFFD, U+10000 and up.
pub fn is_xml_char(c: char) -> bool {
    matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{D7FF}' | '\u{E000}'..='\u{FFFD}' | '\u{10000}'..)
}

fn line_at(text: &str, offset: usize) -> usize {
    let end = text
        .char_indices()
        .map(|(i, _)| i)
        .take_while(|i| *i <= offset)
        .last()
        .unwrap_or(0);
    text[..end].matches('\n').count() + 1
}

/// Checks that `text` is one well-formed XML 1.0 document: only characters XML 1.0 can hold
/// (also through character references), matching tags, well-formed attributes, exactly one
/// root element, and nothing but comments, processing instructions and white space outside
/// it. The error names the line.
//= spec/xml-record.md#reading
//# A file that is not one well-formed XML 1.0 document (content after the root's end tag,
//# several roots, a character XML 1.0 cannot hold, directly or as a character reference)
//# MUST be refused whole, never read in part.
pub fn check_well_formed(text: &str) -> Result<(), ContentError> {
    Ok(well_formed(text)?)
}

fn well_formed(text: &str) -> Result<(), String> {
    use quick_xml::events::Event;
    if let Some((i, c)) = text.char_indices().find(|(_, c)| !is_xml_char(*c)) {
        return Err(format!(
            "line {}: the character U+{:04X} is not allowed in XML 1.0",
            line_at(text, i),
            c as u32
        ));
    }
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().enable_all_checks(true);
    let mut depth = 0usize;
    let mut roots = 0usize;
    let at = |r: &quick_xml::Reader<&[u8]>| line_at(text, r.buffer_position() as usize);
    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("line {}: {e}", at(&reader)))?;
        let outside = depth == 0;
        match &event {
            Event::Start(e) | Event::Empty(e) => {
                if outside {
                    roots += 1;
                    if roots > 1 {
                        return Err(format!(
                            "line {}: a second root element <{}> (the file holds one \
                             <measurements> element; two files concatenated?)",
                            at(&reader),
                            e.name().as_ref()
                        ));
                    }
                }
                for a in e.attributes().with_checks(true) {
                    let a = a.map_err(|err| format!("line {}: {err}", at(&reader)))?;
                    check_references(&a.value).map_err(|m| format!("line {}: {m}", at(&reader)))?;
                }
                if matches!(event, Event::Start(_)) {
                    depth += 1;
                }
            }
            Event::End(_) => depth = depth.saturating_sub(1),
            Event::Text(t) if outside && !t.as_ref().chars().all(|c| c.is_ascii_whitespace()) => {
                return Err(format!(
                    "line {}: text outside the root element",
                    at(&reader)
                ));
            }
            Event::CData(_) | Event::GeneralRef(_) if outside => {
                return Err(format!(
                    "line {}: content outside the root element",
                    at(&reader)
                ));
            }
            Event::GeneralRef(r) => {
                check_references(&format!("&{};", r.as_ref()))
                    .map_err(|m| format!("line {}: {m}", at(&reader)))?;
            }
            Event::DocType(_) => {
                return Err(format!(
                    "line {}: a document type declaration (records files have none)",
                    at(&reader)
                ))
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if depth > 0 {
        return Err(format!(
            "the file ends inside an element (truncated? {depth} element(s) not closed)"
        ));
    }
    if roots == 0 {
        return Err("no root element".into());
    }
    Ok(())
}

/// Checks the character references (`&#N;`, `&#xH;`) of `s` for characters XML 1.0 can hold.
fn check_references(s: &str) -> Result<(), String> {
    let mut rest = s;
    while let Some(i) = rest.find("&#") {
        let tail = &rest[i + 2..];
        let end = tail.find(';').unwrap_or(tail.len());
        let digits = &tail[..end];
        let value = match digits.strip_prefix('x') {
            Some(h) => u32::from_str_radix(h, 16),
            None => digits.parse::<u32>(),
        };
        match value.ok().and_then(char::from_u32) {
            Some(c) if is_xml_char(c) => {}
            _ => {
                return Err(format!(
                    "the character reference &#{digits}; is not a character XML 1.0 allows"
                ))
            }
        }
        rest = &tail[end..];
    }
    Ok(())
}

/// Appends one record to the file at `path` (created when absent), waiting at most
/// [`crate::atomic_file::LOCK_TIMEOUT`] for another writer; see [`append_with_timeout`].
pub fn append(path: impl AsRef<Path>, record: Record) -> Result<(), RecordsError> {
    append_with_timeout(path, record, crate::atomic_file::LOCK_TIMEOUT)
}

/// Appends one record to the file at `path` (created when absent).
///
/// The lock `<path>.lock` is taken first (waiting at most `timeout` for another writer, then
/// failing with an error naming the lock file) and held until the new file has been renamed
/// into place. The existing file is read and checked; if it is not a valid records file it is
/// left untouched and the call fails. The new file is written to a temporary file in the same
/// folder and renamed over the old one.
pub fn append_with_timeout(
    path: impl AsRef<Path>,
    record: Record,
    timeout: Duration,
) -> Result<(), RecordsError> {
    let path = path.as_ref();
    record.check()?;
    //= spec/xml-record.md#writing
    //# Concurrent appends MUST be serialised by an exclusive lock on the sidecar file
    //# `<records file>.lock`, held from the read of the old file to the rename of the new one,
    //# so that N writers of M records each leave exactly N times M new records.
    //= spec/xml-record.md#writing
    //# A writer that cannot take the lock within its bounded wait MUST fail with an error
    //# naming the lock file, leaving the records file untouched.
    let _lock = crate::atomic_file::lock(path, timeout).map_err(|e| RecordsError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    //= spec/xml-record.md#writing
    //# An existing file that is not a valid records file MUST be left untouched and the append
    //# MUST fail with an error naming the file.
    // (`load` refuses it whole, naming the path, before anything is written.)
    let mut all = if path.exists() {
        Records::load(path)?
    } else {
        Records::default()
    };
    all.records.push(record);
    //= spec/xml-record.md#writing
    //# Appending a record MUST write the complete new file to a temporary file in the same
    //# folder and rename it over the old one, so that the file is never half-written.
    all.save(path)
}
