//! Concurrent writers against every file the command line appends to or replaces (issue 16):
//! real processes of the built program, started together. Appends to the XML records keep
//! every record (N writers x M appends = N x M new records); a replaced file is always one
//! writer's complete output, and no temporary file is left. (`experiment --out` writes its
//! four files through the same `atomic_file::write`; racing it is left out because one run
//! takes minutes in a debug build.)

mod cli_fixture;

use cli_fixture::{exe, stderr, temporaries, Fixture};
use drillvision::measure::records::Records;
use std::path::Path;

/// Runs `writers` threads, each starting `each` processes one after another with `make(w, k)`,
/// and asserts every process succeeded.
fn race(writers: usize, each: usize, make: impl Fn(usize, usize) -> std::process::Output + Sync) {
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..writers)
            .map(|w| {
                let make = &make;
                s.spawn(move || {
                    for k in 0..each {
                        let o = make(w, k);
                        assert!(o.status.success(), "writer {w} run {k}: {}", stderr(&o));
                    }
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
    });
}

//= spec/xml-record.md#writing
//= type=test
//# Concurrent appends MUST be serialised by an exclusive lock on the sidecar file
//# `<records file>.lock`, held from the read of the old file to the rename of the new one,
//# so that N writers of M records each leave exactly N times M new records.
#[test]
fn concurrent_measure_appends_keep_every_record() {
    let fx = Fixture::new();
    let records = fx.path("records.xml");
    // A file that already holds 12 records, as in the failing case of the issue.
    for id in 0..12 {
        let o = fx.measure_append(&records, 1000 + id);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (writers, appends) = (4, 10);
    race(writers, appends, |w, k| {
        fx.measure_append(&records, (w * 100 + k) as u32)
    });
    let all = Records::load(&records).unwrap();
    assert_eq!(
        all.records.len(),
        12 + writers * appends,
        "records lost or duplicated"
    );
    let mut ids: Vec<u32> = all.records.iter().map(|r| r.hole_id).collect();
    ids.sort_unstable();
    let mut want: Vec<u32> = (1000..1012)
        .chain((0..writers).flat_map(|w| (0..appends).map(move |k| (w * 100 + k) as u32)))
        .collect();
    want.sort_unstable();
    assert_eq!(ids, want);
    assert!(temporaries(fx.dir.path()).is_empty());
}

fn assert_one_complete_version(path: &Path, versions: &[Vec<u8>]) {
    let got = std::fs::read(path).unwrap();
    assert!(
        versions.contains(&got),
        "{} is not one writer's complete output ({} bytes)",
        path.display(),
        got.len()
    );
    assert!(temporaries(path.parent().unwrap()).is_empty());
}

#[test]
fn concurrent_calibrate_outputs_are_one_complete_file() {
    let fx = Fixture::new();
    let out = fx.path("shared-calibration.json");
    race(4, 3, |_, _| {
        exe()
            .arg("calibrate")
            .arg("--board")
            .arg(&fx.board_toml)
            .arg(&fx.board_png)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap()
    });
    // Each run stamps its creation time, so the versions differ only there: the file must load.
    drillvision::calib::Calibration::load(&out).expect("a complete calibration");
    assert!(temporaries(fx.dir.path()).is_empty());
}

//= spec/sim.md#the-render-command
//= type=test
//# `render` MUST write the frame and the truth each atomically, and MUST NOT write anything
//# when an argument is refused.
#[test]
fn concurrent_render_outputs_are_one_complete_file() {
    let fx = Fixture::new();
    let (png, truth) = (fx.path("frame.png"), fx.path("truth.json"));
    let render = |w: usize, png: &Path, truth: &Path| {
        exe()
            .args(["render", "hole", "--size", "96x80", "--seed"])
            .arg(w.to_string())
            .arg("-o")
            .arg(png)
            .arg("--truth")
            .arg(truth)
            .output()
            .unwrap()
    };
    // Each writer's own output, made alone first.
    let versions: Vec<(Vec<u8>, Vec<u8>)> = (0..4)
        .map(|w| {
            let (p, t) = (
                fx.path(&format!("alone-{w}.png")),
                fx.path(&format!("alone-{w}.json")),
            );
            let o = render(w, &p, &t);
            assert!(o.status.success(), "{}", stderr(&o));
            (std::fs::read(&p).unwrap(), std::fs::read(&t).unwrap())
        })
        .collect();
    race(4, 3, |w, _| render(w, &png, &truth));
    let frames: Vec<Vec<u8>> = versions.iter().map(|v| v.0.clone()).collect();
    let truths: Vec<Vec<u8>> = versions.iter().map(|v| v.1.clone()).collect();
    assert_one_complete_version(&png, &frames);
    assert_one_complete_version(&truth, &truths);
}

#[test]
fn concurrent_compensate_and_detect_outputs_are_one_complete_file() {
    let fx = Fixture::new();
    let records = fx.path("records.xml");
    std::fs::write(
        &records,
        drillvision::measure::records::Records {
            records: (1..=3)
                .map(|i| {
                    let mut r = sample_record(i);
                    r.nominal.x_mm = 100.0 * f64::from(i);
                    r.nominal.y_mm = if i == 2 { 50.0 } else { 0.0 };
                    r
                })
                .collect(),
            ..Default::default()
        }
        .to_xml()
        .unwrap(),
    )
    .unwrap();
    let holes = fx.path("holes.csv");
    std::fs::write(&holes, "id,name,x,y,z\n1,A,10,20,0\n2,B,30,40,0\n").unwrap();
    let corrected = fx.path("corrected.csv");
    let compensate = || {
        exe()
            .arg("compensate")
            .arg(&records)
            .arg(&holes)
            .arg("-o")
            .arg(&corrected)
            .output()
            .unwrap()
    };
    let o = compensate();
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = std::fs::read(&corrected).unwrap();
    race(4, 3, |_, _| compensate());
    assert_one_complete_version(&corrected, &[expected]);

    let overlay = fx.path("overlay.png");
    let detect = || {
        exe()
            .arg("detect")
            .arg("--overlay")
            .arg(&overlay)
            .arg(&fx.hole_png)
            .output()
            .unwrap()
    };
    let o = detect();
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = std::fs::read(&overlay).unwrap();
    race(4, 2, |_, _| detect());
    assert_one_complete_version(&overlay, &[expected]);
}

#[test]
fn concurrent_budget_shards_and_reports_are_complete() {
    let dir = tempfile::tempdir().unwrap();
    let budget = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");
    let shard = dir.path().join("s1.shard");
    let run_shard = || {
        exe()
            .args([
                "budget", budget, "--trials", "20000", "--shard", "1/2", "--out",
            ])
            .arg(&shard)
            .args(["--threads", "1"])
            .output()
            .unwrap()
    };
    let o = run_shard();
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = std::fs::read(&shard).unwrap();
    race(3, 1, |_, _| run_shard());
    assert_one_complete_version(&shard, &[expected]);

    let report = dir.path().join("report");
    race(3, 1, |_, _| {
        exe()
            .args([
                "budget",
                budget,
                "--trials",
                "10000",
                "--threads",
                "1",
                "--report",
            ])
            .arg(&report)
            .output()
            .unwrap()
    });
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["trials"], 10000);
    assert!(std::fs::read_to_string(report.join("report.md"))
        .unwrap()
        .contains("Uncertainty report"));
    assert!(temporaries(&report).is_empty());
}

fn sample_record(id: u32) -> drillvision::measure::records::Record {
    use drillvision::measure::records::{Record, Xy, Xyz};
    Record {
        hole_id: id,
        name: format!("R{id}"),
        nominal: Xyz::from_array([0.0, 0.0, 0.0]),
        deviation_tcp: Xy {
            x_mm: 0.1,
            y_mm: -0.05,
        },
        deviation_world: Xyz::from_array([0.1, -0.05, 0.0]),
        method: "iterative".into(),
        iterations: 3,
        residual_mm: 0.001,
        calibration: "least-squares sha256:0123456789abcdef 2026-12-13T16:00:00Z".into(),
        timestamp: "2026-12-13T16:05:00Z".into(),
        software_version: "drillvision 0.1.0".into(),
    }
}
