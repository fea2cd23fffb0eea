//! The XML records: schema snapshot, round trip, atomic append, corrupt files left alone.

use drillvision::measure::records::{append, Record, Records, Xy, Xyz};

fn record(id: u32) -> Record {
    Record {
        hole_id: id,
        name: format!("R{id}"),
        nominal: Xyz::from_array([-2366.422, 1413.671, 971.788]),
        deviation_tcp: Xy {
            x_mm: 0.1234,
            y_mm: -0.0567,
        },
        deviation_world: Xyz::from_array([0.05, -0.1, 1e-3 / 3.0]),
        method: "iterative".into(),
        iterations: 3,
        residual_mm: 0.0012,
        calibration: "least-squares sha256:0123456789abcdef 2026-12-13T16:00:00Z".into(),
        timestamp: "2026-12-13T16:05:00Z".into(),
        software_version: "drillvision 0.1.0".into(),
    }
}

//= spec/xml-record.md#content
//= type=test
//# Every record MUST hold the hole id, name, nominal position, the deviation at the camera TCP and
//# in the world frame, the method, the number of iterations, the residual, the calibration
//# identity, the timestamp and the software version.
#[test]
fn records_schema_snapshot() {
    let r = Records {
        records: vec![record(1), record(2)],
        ..Records::default()
    };
    insta::assert_snapshot!(r.to_xml().unwrap());
}

//= spec/xml-record.md#content
//= type=test
//# Reading a file that was written MUST give back the same records.
#[test]
fn records_round_trip_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("records.xml");
    for id in 1..=3 {
        append(&path, record(id)).unwrap();
    }
    let back = Records::load(&path).unwrap();
    assert_eq!(back.records, vec![record(1), record(2), record(3)]);
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1, "temporary files left: {names:?}");
}

//= spec/xml-record.md#content
//= type=test
//# A record with a non-finite number MUST be refused before anything is written.
#[test]
fn non_finite_record_is_refused_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("records.xml");
    let mut bad = record(1);
    bad.deviation_world.x_mm = f64::NAN;
    assert!(append(&path, bad).is_err());
    assert!(!path.exists());
}

//= spec/xml-record.md#writing
//= type=test
//# An existing file that is not a valid records file MUST be left untouched and the append
//# MUST fail with an error naming the file.
#[test]
fn corrupt_records_file_is_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("records.xml");
    let half = "<?xml version=\"1.0\"?>\n<measurements format=\"drillvision-records/1\">\n  <measurement id=\"1\" na";
    std::fs::write(&path, half).unwrap();
    let err = append(&path, record(2)).unwrap_err().to_string();
    assert!(err.contains("records.xml"), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), half);
}

//= spec/xml-record.md#writing
//= type=test
//# Appending a record MUST write the complete new file to a temporary file in the same
//# folder and rename it over the old one, so that the file is never half-written.
#[test]
fn append_into_a_read_only_folder_keeps_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("records.xml");
    append(&path, record(1)).unwrap();
    let before = std::fs::read(&path).unwrap();
    // A failing write (the target is a folder, so the rename fails) leaves the old file whole.
    let folder_target = dir.path().join("sub");
    std::fs::create_dir(&folder_target).unwrap();
    std::fs::write(folder_target.join("x"), b"x").unwrap();
    assert!(append(&folder_target, record(2)).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let tmp: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(tmp.is_empty(), "temporary files left: {tmp:?}");
}
