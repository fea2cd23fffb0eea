//! The `drillvision detect` command-line contract (issue 3, "CLI contract").

mod detect_common;

use detect_common::disc;
use drillvision::detect::Ellipse;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_drillvision"))
}

fn write_images(
    dir: &std::path::Path,
) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let truth = Ellipse::new(200.3, 150.6, 60.0, 55.0, 0.25).unwrap();
    let good = dir.join("hole.png");
    disc(400, 300, &truth, 30.0, 200.0, 4.0)
        .save_png(&good)
        .unwrap();
    let black = dir.join("black.png");
    drillvision::image::GreyImage::filled(64, 48, drillvision::image::BitDepth::Eight, 0)
        .unwrap()
        .save_png(&black)
        .unwrap();
    let junk = dir.join("junk.png");
    std::fs::write(&junk, b"not an image at all").unwrap();
    (good, black, junk)
}

//= spec/detector.md#cli
//= type=test
//# With `--format json`, `drillvision detect` MUST print, for each image, one line holding a JSON
//# object with exactly the keys `image`, `method`, `center_px`, `semi_axes_px`, `angle_rad`,
//# `rms_px`, `center_cov_px2`, `rim_visible_fraction`, `outer_edge`, `elapsed_ms`, or exactly
//# the keys `image` and `error`.
//= spec/detector.md#cli
//= type=test
//# When any image fails, `drillvision detect` MUST exit with a non-zero status after processing
//# all images.
#[test]
fn json_lines_follow_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let (good, black, junk) = write_images(dir.path());
    let out = bin()
        .args(["detect", "--format", "json"])
        .arg(&black)
        .arg(&good)
        .arg(&junk)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "{text}");
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&lines[0]), ["error", "image"]);
    assert!(lines[0]["error"].as_str().unwrap().contains("empty"));
    assert_eq!(
        keys(&lines[1]),
        [
            "angle_rad",
            "center_cov_px2",
            "center_px",
            "elapsed_ms",
            "image",
            "method",
            "outer_edge",
            "rim_visible_fraction",
            "rms_px",
            "semi_axes_px"
        ]
    );
    assert_eq!(lines[1]["method"], "saliency-snake-subpixel");
    let c = &lines[1]["center_px"];
    assert!(
        (c[0].as_f64().unwrap() - 200.3).abs() < 0.02
            && (c[1].as_f64().unwrap() - 150.6).abs() < 0.02
    );
    assert!(lines[1]["elapsed_ms"].as_f64().unwrap() > 0.0);
    assert_eq!(keys(&lines[2]), ["error", "image"]);
    assert!(
        lines[2]["error"].as_str().unwrap().contains("decode"),
        "{}",
        lines[2]
    );

    // The stable part of a success line, as a snapshot (timing and temp path removed).
    let mut snap = lines[1].clone();
    snap["elapsed_ms"] = serde_json::json!("<elapsed>");
    snap["image"] = serde_json::json!("hole.png");
    for k in ["center_px", "semi_axes_px"] {
        for i in 0..2 {
            let x = snap[k][i].as_f64().unwrap();
            snap[k][i] = serde_json::json!((x * 1e3).round() / 1e3);
        }
    }
    for k in ["angle_rad", "rms_px", "rim_visible_fraction"] {
        let x = snap[k].as_f64().unwrap();
        snap[k] = serde_json::json!((x * 1e3).round() / 1e3);
    }
    // The covariance to 3 significant digits (px^2).
    for i in 0..2 {
        for j in 0..2 {
            let x = snap["center_cov_px2"][i][j].as_f64().unwrap();
            snap["center_cov_px2"][i][j] = serde_json::json!(format!("{x:.2e}"));
        }
    }
    insta::assert_json_snapshot!("detect_json_line", snap);
}

#[test]
fn every_method_name_is_accepted_and_others_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (good, _, _) = write_images(dir.path());
    for m in [
        "saliency-snake",
        "saliency-snake-subpixel",
        "least-squares",
        "hough",
    ] {
        let out = bin()
            .args(["detect", "--format", "json", "--method", m])
            .arg(&good)
            .output()
            .unwrap();
        assert!(out.status.success(), "{m}: {out:?}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["method"], m);
    }
    let out = bin()
        .args(["detect", "--method", "canny"])
        .arg(&good)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown detection method"));
}

#[test]
fn text_output_and_overlay() {
    let dir = tempfile::tempdir().unwrap();
    let (good, black, _) = write_images(dir.path());
    let overlay = dir.path().join("overlay.png");
    let out = bin()
        .args(["detect", "--overlay"])
        .arg(&overlay)
        .arg(&good)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let u: f64 = text
        .split("centre (")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    assert!((u - 200.3).abs() < 0.02, "{text}");
    let img = image::open(&overlay).unwrap().into_rgb8();
    assert_eq!(img.dimensions(), (400, 300));
    // The centre cross is green, a point of the ellipse red.
    assert_eq!(img.get_pixel(200, 151).0, [0, 255, 0]);
    let reds = img.pixels().filter(|p| p.0 == [255, 0, 0]).count();
    assert!(reds > 300, "{reds}");
    // Several images: one overlay per image, named after it; a failure goes to stderr.
    let out = bin()
        .args(["detect", "--overlay"])
        .arg(&overlay)
        .arg(&good)
        .arg(&black)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(dir.path().join("overlay-hole.png").exists());
    assert!(String::from_utf8_lossy(&out.stderr).contains("black.png"));
}

/// Two dark holes of different sizes: without a selection the error lists both and the
/// overlay draws them numbered; `--radius-px` or `--near` chooses one.
//= spec/detector.md#cli
//= type=test
//# When detection fails with candidates, `drillvision detect --overlay` MUST draw each
//# candidate's ellipse, yellow when kept and blue when rejected, with its number in the error
//# message beside it.
#[test]
fn candidates_are_listed_drawn_and_chosen_by_radius_or_position() {
    use detect_common::discs;
    let dir = tempfile::tempdir().unwrap();
    let a = Ellipse::new(150.3, 150.6, 60.0, 58.0, 0.0).unwrap();
    let b = Ellipse::new(450.2, 160.4, 40.0, 40.0, 0.0).unwrap();
    let path = dir.path().join("two.png");
    discs(640, 320, &[a, b], 30.0, 200.0, 3.0)
        .save_png(&path)
        .unwrap();
    let overlay = dir.path().join("cands.png");
    let out = bin()
        .args(["detect", "--overlay"])
        .arg(&overlay)
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("2 hole candidates") && err.contains("[2] centre (450."),
        "{err}"
    );
    let img = image::open(&overlay).unwrap().into_rgb8();
    let yellow = img.pixels().filter(|p| p.0 == [255, 255, 0]).count();
    assert!(yellow > 400, "{yellow}");
    // The label "1" above the first hole: its 3x-scaled strokes are yellow near (150, 72).
    let label = (60..96)
        .flat_map(|v| (136..164).map(move |u| (u, v)))
        .filter(|&(u, v)| img.get_pixel(u, v).0 == [255, 255, 0])
        .count();
    assert!(label >= 9 * 5, "{label}");
    for (args, truth) in [
        (vec!["--radius-px", "30,45"], b),
        (vec!["--near", "150,150", "--near-radius", "50"], a),
    ] {
        let out = bin().arg("detect").args(&args).arg(&path).output().unwrap();
        assert!(out.status.success(), "{args:?} {out:?}");
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        let u: f64 = text
            .split("centre (")
            .nth(1)
            .and_then(|r| r.split(',').next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("{text}"));
        assert!((u - truth.cu).abs() < 0.05, "{args:?}: {text}");
    }
    let out = bin()
        .args(["detect", "--radius-px", "30"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
}
