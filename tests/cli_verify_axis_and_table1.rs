//! The `verify-axis` and `table1` commands: JSON output as specified (snapshots) and clear
//! errors with a non-zero exit status on bad input (spec/verify-axis.md#the-command-line).

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_drillvision"))
}

fn data(name: &str) -> String {
    format!("{}/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Points on Table 1's axis of hole 1, written to a temporary CSV.
fn axis_csv(dir: &tempfile::TempDir, body: &str) -> std::path::PathBuf {
    // One file per content, so that several can coexist in one directory.
    let name: u64 = body.bytes().fold(1469598103934665603, |h, b| {
        (h ^ b as u64).wrapping_mul(1099511628211)
    });
    let p = dir.path().join(format!("axis-{name:x}.csv"));
    std::fs::write(&p, body).unwrap();
    p
}

fn hole1_axis() -> String {
    // a + t d for t = -1, 0, 1, 2 with Table 1's hole 1 line (d as printed).
    let a = [-2377.472, 1393.026, 971.694];
    let d = [12.699, 23.868, 0.039];
    let mut s = String::from("x,y,z\n");
    for t in [-1.0, 0.0, 1.0, 2.0] {
        s += &format!(
            "{},{},{}\n",
            a[0] + t * d[0],
            a[1] + t * d[1],
            a[2] + t * d[2]
        );
    }
    s
}

#[test]
fn verify_axis_json_reproduces_table1_hole_1() {
    let dir = tempfile::tempdir().unwrap();
    let csv = axis_csv(&dir, &hole1_axis());
    let out = bin()
        .args([
            "verify-axis",
            csv.to_str().unwrap(),
            "--target",
            "-2366.422,1413.671,971.788",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let d = v["distance_mm"].as_f64().unwrap();
    assert!((d - 0.0837).abs() < 1e-4, "{d}");
    assert_eq!(v["points"], 4);
    assert!(v["fit_rms_mm"].as_f64().unwrap() < 1e-9);
    // Round for a stable snapshot of the shape and values.
    let round = |x: &serde_json::Value| (x.as_f64().unwrap() * 1e6).round() / 1e6;
    let shape = serde_json::json!({
        "distance_mm": round(&v["distance_mm"]),
        "axis_direction": v["axis_direction"].as_array().unwrap().iter().map(round).collect::<Vec<_>>(),
        "axis_point": v["axis_point"].as_array().unwrap().iter().map(round).collect::<Vec<_>>(),
        "fit_rms_mm": round(&v["fit_rms_mm"]),
        "points": v["points"],
    });
    insta::assert_json_snapshot!("verify_axis_hole1", shape);
}

//= spec/verify-axis.md#the-command-line
//= type=test
//# The verify-axis command MUST report an unreadable file, a malformed line, a non-finite value or
//# fewer than two distinct points as an error on stderr with a non-zero exit status.
#[test]
fn verify_axis_bad_inputs_fail_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(String, &str, &str)> = vec![
        (
            dir.path().join("missing.csv").display().to_string(),
            "1,2,3",
            "cannot read",
        ),
        (
            axis_csv(&dir, "1,2,3\n").display().to_string(),
            "1,2,3",
            "two distinct points",
        ),
        (
            axis_csv(&dir, "1,2,3\n1,2,3\n").display().to_string(),
            "1,2,3",
            "two distinct points",
        ),
        (
            axis_csv(&dir, "1,2,3\n4,NaN,6\n").display().to_string(),
            "1,2,3",
            "non-finite",
        ),
        (
            axis_csv(&dir, "1,2,3\n4,5\n").display().to_string(),
            "1,2,3",
            "line 2",
        ),
    ];
    for (path, target, msg) in cases {
        let out = bin()
            .args(["verify-axis", &path, "--target", target])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{path}: succeeded");
        assert!(err.contains(msg), "{path}: stderr {err:?} lacks {msg:?}");
    }
    // A bad target is a usage error (exit 2).
    let csv = axis_csv(&dir, &hole1_axis());
    for target in ["1,2", "1,x,3", "1,2,inf"] {
        let out = bin()
            .args(["verify-axis", csv.to_str().unwrap(), "--target", target])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "target {target}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--target"));
    }
}

//= spec/verify-axis.md#table-1
//= type=test
//# The table1 command MUST exit with a non-zero status when a row differs from its printed
//# distance by more than its rounding bound.
#[test]
fn table1_command_prints_the_six_rows_and_fails_on_disagreement() {
    let out = bin()
        .args(["table1", &data("table1.csv"), "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 6);
    assert_eq!(v["all_within_rounding"], true);
    assert!(v["max_abs_difference_mm"].as_f64().unwrap() < 0.001);
    let text = bin()
        .args(["table1", &data("table1.csv")])
        .output()
        .unwrap();
    assert!(text.status.success());
    let s = String::from_utf8_lossy(&text.stdout);
    assert!(s.contains("0.0837") && s.contains("0.141"), "{s}");
    // A table whose printed distance is off by 0.01 mm fails.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.csv");
    std::fs::write(&p, "hole,...\n1,-2366.422,1413.671,971.788,12.699,23.868,0.039,-2377.472,1393.026,971.694,0.094\n").unwrap();
    let bad = bin()
        .args(["table1", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stdout).contains("NO"));
    let missing = bin()
        .args(["table1", "/nonexistent/table.csv"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read"));
}

#[test]
fn table1_json_snapshot() {
    let out = bin()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["table1", "data/table1.csv", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Round the floats to 1e-6 mm so the snapshot does not depend on the last bits.
    fn round(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) if n.is_f64() => {
                *v = serde_json::json!((n.as_f64().unwrap() * 1e6).round() / 1e6)
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(round),
            serde_json::Value::Object(o) => o.values_mut().for_each(round),
            _ => {}
        }
    }
    round(&mut v);
    insta::assert_json_snapshot!("table1_json", v);
}
