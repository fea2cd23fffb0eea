//! `drillvision render` (spec/sim.md, "The render command") and the sample frames of
//! data/samples/ it made: the samples are rendered again from the commands their README states
//! and compared pixel for pixel, `detect` finds their truth centres, `calibrate` and `measure`
//! recover the truth of the board and measurement frames, and the README's walk-through
//! states what the commands print.

use drillvision::image::{BitDepth, GreyImage};
use drillvision::sim::{reference_case, Category};
use nalgebra::{Matrix4, Rotation3, Vector3, Vector4};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod readme_common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn exe() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_drillvision"));
    c.current_dir(ROOT);
    c
}

fn run(args: &[&str]) -> Output {
    exe().args(args).output().expect("drillvision runs")
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "drillvision {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

fn sample(name: &str) -> PathBuf {
    Path::new(ROOT).join("data/samples").join(name)
}

fn json_file(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn pair(v: &Value) -> [f64; 2] {
    [num(&v[0]), num(&v[1])]
}

/// The command lines of data/samples/README.md (the lines of its sh block that start with
/// `drillvision`), each split into its arguments.
fn sample_commands() -> Vec<Vec<String>> {
    let readme = std::fs::read_to_string(sample("README.md")).expect("data/samples/README.md");
    let cmds: Vec<Vec<String>> = readme
        .lines()
        .filter_map(|l| l.strip_prefix("drillvision "))
        .map(|l| l.split_whitespace().map(str::to_string).collect())
        .collect();
    assert!(cmds.len() >= 6, "data/samples/README.md lists its commands");
    cmds
}

/// The value after `flag` in `args`.
fn value_of<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == flag)
        .map(|i| args[i + 1].as_str())
}

/// `args` with every output (`-o`, `--truth`) moved into `dir`.
fn redirected(args: &[String], dir: &Path) -> Vec<String> {
    let mut out = args.to_vec();
    for i in 1..out.len() {
        if out[i - 1] == "-o" || out[i - 1] == "--truth" {
            let name = Path::new(&out[i]).file_name().unwrap().to_owned();
            out[i] = dir.join(name).display().to_string();
        }
    }
    out
}

fn same_pixels(a: &Path, b: &Path) {
    let (x, y) = (GreyImage::load(a).unwrap(), GreyImage::load(b).unwrap());
    assert_eq!(
        (x.width(), x.height(), x.bit_depth()),
        (y.width(), y.height(), y.bit_depth()),
        "{} and {}",
        a.display(),
        b.display()
    );
    assert!(
        x.pixels() == y.pixels(),
        "{} differs from {} rendered again",
        a.display(),
        b.display()
    );
}

//= spec/sim.md#determinism
//= type=test
//# The same inputs and seed MUST give the same image bit for bit.
/// Every sample comes out of its README command again: the frames pixel for pixel, the truth
/// files byte for byte, and the calibration with the same figures (to the detector's
/// precision: the detector may change, the rendering may not).
#[test]
fn the_samples_are_what_their_commands_render() {
    let dir = tempfile::tempdir().unwrap();
    let mut seen = Vec::new();
    for args in sample_commands() {
        let shipped_out = PathBuf::from(ROOT).join(value_of(&args, "-o").expect("-o"));
        let new = redirected(&args, dir.path());
        let new_refs: Vec<&str> = new.iter().map(String::as_str).collect();
        ok(&new_refs);
        let fresh_out = PathBuf::from(value_of(&new, "-o").unwrap());
        match args[0].as_str() {
            "render" => {
                same_pixels(&shipped_out, &fresh_out);
                let truth = value_of(&args, "--truth").expect("every sample has its truth");
                let fresh = PathBuf::from(value_of(&new, "--truth").unwrap());
                assert!(
                    std::fs::read(Path::new(ROOT).join(truth)).unwrap()
                        == std::fs::read(&fresh).unwrap(),
                    "{truth} differs from the truth rendered again"
                );
            }
            "calibrate" => {
                let (a, b) = (json_file(&shipped_out), json_file(&fresh_out));
                // The same image (by its SHA-256), so the same board frame was calibrated.
                assert_eq!(a["image"]["sha256"], b["image"]["sha256"]);
                for (key, tol) in [
                    ("kx_mm_per_px", 1e-8),
                    ("ky_mm_per_px", 1e-8),
                    ("alpha_rad", 1e-6),
                    ("x0_mm", 1e-4),
                    ("y0_mm", 1e-4),
                ] {
                    let (x, y) = (num(&a[key]), num(&b[key]));
                    assert!((x - y).abs() <= tol, "{key}: shipped {x}, now {y}");
                }
            }
            other => panic!("unexpected command {other} in data/samples/README.md"),
        }
        seen.push(
            shipped_out
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned(),
        );
    }
    // Every frame and file of data/samples/ is made by a command of its README.
    let mut shipped: Vec<String> = std::fs::read_dir(sample(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png") || n == "calibration.json")
        .collect();
    shipped.sort();
    seen.sort();
    assert_eq!(shipped, seen);
    // Small enough to ship.
    let total: u64 = std::fs::read_dir(sample(""))
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    assert!(total < 3_000_000, "data/samples/ holds {total} bytes");
}

//= spec/sim.md#the-render-command
//= type=test
//# `render hole` MUST render the reference case of the category and seed, and its truth MUST
//# give the exact ellipse, the category, the seed, the image size and the camera's k_x and k_y.
/// `render hole` without `--size` writes the library's reference case bit for bit, with its
/// truth; with `--size` the hole keeps its offset from the image centre; the 5 MP category is
/// 16-bit.
#[test]
fn render_hole_writes_the_reference_case_and_its_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (png, truth) = (dir.path().join("h.png"), dir.path().join("h.json"));
    let (p, t) = (png.to_str().unwrap(), truth.to_str().unwrap());
    ok(&[
        "render",
        "hole",
        "--category",
        "tilted",
        "--seed",
        "3",
        "-o",
        p,
        "--truth",
        t,
    ]);
    let want = reference_case(Category::Tilted, 3).unwrap();
    let got = GreyImage::load(&png).unwrap();
    assert_eq!((got.width(), got.height()), (1296, 966));
    assert_eq!(got.bit_depth(), BitDepth::Eight);
    assert!(got.pixels() == want.image.pixels());
    let j = json_file(&truth);
    let e = want.holes[0].ellipse;
    // Exact up to the JSON reader (serde_json's default parser may be 1 ulp off).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    let full = [e.centre.u, e.centre.v];
    let c = pair(&j["holes"][0]["centre_px"]);
    assert!(close(c[0], full[0]) && close(c[1], full[1]), "{c:?}");
    let ab = pair(&j["holes"][0]["semi_axes_px"]);
    assert!(
        close(ab[0], e.semi_major.0) && close(ab[1], e.semi_minor.0),
        "{ab:?}"
    );
    assert!(close(num(&j["holes"][0]["angle_rad"]), e.angle.0));
    assert_eq!(j["category"], "tilted");
    assert_eq!(j["seed"], 3);
    assert_eq!(
        (j["image"]["width"].clone(), j["image"]["height"].clone()),
        (1296.into(), 966.into())
    );
    // The presets' scales (spec/sim.md, "Presets": 0.0216 and 0.0218 mm/px).
    assert_eq!(num(&j["camera"]["k_x_mm_per_px"]), 0.0216);
    assert_eq!(num(&j["camera"]["k_y_mm_per_px"]), 0.0218);
    assert!(num(&j["tilt_rad"]) >= 0.1 && num(&j["tilt_rad"]) <= 0.35);

    // --size: a 400x360 frame, the hole at the same offset from the image centre
    // ((W-1)/2, (H-1)/2 of each frame).
    ok(&[
        "render",
        "hole",
        "--category",
        "tilted",
        "--seed",
        "3",
        "--size",
        "400x360",
        "-o",
        p,
        "--truth",
        t,
    ]);
    let j = json_file(&truth);
    let c = pair(&j["holes"][0]["centre_px"]);
    assert!((c[0] - 199.5 - (full[0] - 647.5)).abs() < 1e-9);
    assert!((c[1] - 179.5 - (full[1] - 482.5)).abs() < 1e-9);
    let small = GreyImage::load(&png).unwrap();
    assert_eq!((small.width(), small.height()), (400, 360));

    // The 5 MP category: 16-bit, the scales of its preset.
    ok(&[
        "render",
        "hole",
        "--category",
        "sensor-5mp",
        "--seed",
        "2",
        "--size",
        "320x240",
        "-o",
        p,
        "--truth",
        t,
    ]);
    assert_eq!(
        GreyImage::load(&png).unwrap().bit_depth(),
        BitDepth::Sixteen
    );
    let j = json_file(&truth);
    assert_eq!(j["image"]["bit_depth"], 16);
    assert_eq!(num(&j["camera"]["k_x_mm_per_px"]), 0.0108);
}

//= spec/sim.md#the-render-command
//= type=test
//# `render hole` MUST accept every category by its kebab-case name and MUST refuse any other
//# name with an error that lists the valid ones.
#[test]
fn every_category_renders_and_an_unknown_one_is_refused_with_the_list() {
    let dir = tempfile::tempdir().unwrap();
    let names = [
        "clean",
        "burrs",
        "dust",
        "heavy-noise",
        "under-exposed",
        "over-exposed",
        "tilted",
        "ring-light",
        "chamfer",
        "occluded",
        "defocus",
        "cfrp",
        "pilot",
        "sensor-5mp",
    ];
    assert_eq!(
        names.len(),
        Category::ALL.len() + Category::REAL_SURFACES.len()
    );
    for name in names {
        let png = dir.path().join(format!("{name}.png"));
        let truth = dir.path().join(format!("{name}.json"));
        ok(&[
            "render",
            "hole",
            "--category",
            name,
            "--size",
            "64x48",
            "-o",
            png.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ]);
        assert_eq!(json_file(&truth)["category"], name);
    }
    let png = dir.path().join("x.png");
    let out = run(&[
        "render",
        "hole",
        "--category",
        "ringlight",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for name in names {
        assert!(err.contains(name), "the error lists {name}: {err}");
    }
    assert!(!png.exists());
}

//= spec/sim.md#the-render-command
//= type=test
//# `render` MUST write the frame and the truth each atomically, and MUST NOT write anything
//# when an argument is refused.
/// Bad arguments are errors with a message (never a panic) and leave existing outputs as they
/// were; a good run replaces them whole and leaves no temporary file.
#[test]
fn bad_arguments_are_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("frame.png");
    let truth = dir.path().join("truth.json");
    std::fs::write(&png, b"old frame").unwrap();
    std::fs::write(&truth, b"old truth").unwrap();
    let (p, t) = (png.to_str().unwrap(), truth.to_str().unwrap());
    let cases: [&[&str]; 9] = [
        &["render", "hole", "--size", "0x480"],
        &["render", "hole", "--size", "640"],
        &["render", "hole", "--seed", "-1"],
        &["render", "board", "--board", "no/such/board.toml"],
        &["render", "board", "--board", "data/table1.csv"],
        &["render", "measurement", "--pose", "1,2,3,4,5"],
        &["render", "measurement", "--pose", "0,60,0,0,0,nan"],
        &[
            "render",
            "measurement",
            "--pose",
            "0,60,0,0,0,0",
            "--hole",
            "0,0",
        ],
        &[
            "render",
            "measurement",
            "--pose",
            "0,60,0,0,0,0",
            "--diameter",
            "-5",
        ],
    ];
    for args in cases {
        let mut all = args.to_vec();
        all.extend(["-o", p, "--truth", t]);
        let out = run(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(1 | 2)),
            "{args:?}: exit {:?}, {err}",
            out.status
        );
        assert!(err.contains("error"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(std::fs::read(&png).unwrap(), b"old frame", "{args:?}");
        assert_eq!(std::fs::read(&truth).unwrap(), b"old truth", "{args:?}");
    }
    ok(&["render", "hole", "--size", "64x64", "-o", p, "--truth", t]);
    assert_eq!(GreyImage::load(&png).unwrap().width(), 64);
    assert_eq!(json_file(&truth)["kind"], "hole");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "no temporary file is left: {names:?}");
}

/// The centre `detect` finds in a frame.
fn detected_centre(image: &Path) -> [f64; 2] {
    let out = ok(&["detect", "--format", "json", image.to_str().unwrap()]);
    let d: Value = serde_json::from_str(out.trim()).expect("one JSON line");
    pair(&d["center_px"])
}

/// `detect` finds the truth centre of every shipped hole sample within the sweep's bounds for
/// its category (README, "Accuracy against the simulator's truth" and "Accuracy on
/// real-surface frames": max 0.016 px clean, 0.007 px chamfered, 0.080 px ring light, on the
/// 1296x966 frames of the same cases; this ring-light sample's reflection starts at 1.12 bore radii, far from the
/// rim, where the README's bound is 0.016 px).
#[test]
fn detect_finds_the_truth_centres_of_the_hole_samples() {
    for (name, tol) in [
        ("hole-clean", 0.05),
        ("hole-chamfer", 0.05),
        ("hole-ring-light", 0.05),
    ] {
        let truth = json_file(&sample(&format!("{name}.json")));
        let want = pair(&truth["holes"][0]["centre_px"]);
        let got = detected_centre(&sample(&format!("{name}.png")));
        let err = (got[0] - want[0]).hypot(got[1] - want[1]);
        assert!(
            err <= tol,
            "{name}: detected {got:?}, truth {want:?}: {err} px"
        );
    }
}

fn matrix(v: &Value) -> Matrix4<f64> {
    Matrix4::from_fn(|r, c| num(&v[r][c]))
}

//= spec/sim.md#the-render-command
//= type=test
//# `render board` MUST render the board as the simulated cell's true camera sees it, and its
//# truth MUST give that camera's k_x, k_y, alpha, x0, y0 and hand-eye.
/// The board truth is the paper's camera (Optics: 0.0216 and 0.02174 mm/px), its hole 5 (the
/// origin of frame I) is imaged at `centre + (x0 / k_x, y0 / k_y)` and its +X neighbour, hole
/// 6, in the direction alpha (eq. 7); `calibrate` on the shipped board frame recovers them.
#[test]
fn the_board_truth_is_the_true_camera_and_calibrate_recovers_it() {
    let t = json_file(&sample("board.json"));
    let cam = &t["camera"];
    let (kx, ky) = (num(&cam["k_x_mm_per_px"]), num(&cam["k_y_mm_per_px"]));
    assert_eq!((kx, ky), (0.0216, 0.02174));
    assert_eq!(
        (t["image"]["width"].clone(), t["image"]["height"].clone()),
        (1296.into(), 966.into())
    );
    let (alpha, x0, y0) = (
        num(&cam["alpha_rad"]),
        num(&cam["x0_mm"]),
        num(&cam["y0_mm"]),
    );
    let h5 = pair(&t["holes"][4]["centre_px"]);
    let h6 = pair(&t["holes"][5]["centre_px"]);
    assert_eq!(t["holes"][4]["id"], 5);
    // The pinhole differs from weak perspective by the camera's 0.5 mrad tilts over 7 mm.
    assert!((h5[0] - (647.5 + x0 / kx)).abs() < 2e-3, "{h5:?}");
    assert!((h5[1] - (482.5 + y0 / ky)).abs() < 2e-3, "{h5:?}");
    let seen = ((h6[1] - h5[1]) * ky).atan2((h6[0] - h5[0]) * kx);
    assert!((seen - alpha).abs() < 2e-5, "{seen} vs {alpha}");
    // The hand-eye is rigid, and moves the camera TCP to the board's lever: the array centre
    // (0, -L) of the drill TCP frame is (x0, y0) of the camera TCP.
    let he = matrix(&cam["hand_eye"]);
    let r = he.fixed_view::<3, 3>(0, 0).into_owned();
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-12);
    let lever = num(&t["board"]["mandril_offset_mm"]);
    let p_t = he.try_inverse().unwrap() * Vector4::new(0.0, -lever, 0.0, 1.0);
    assert!((p_t.x - x0).abs() < 1e-9 && (p_t.y - y0).abs() < 1e-9);

    let c = json_file(&sample("calibration.json"));
    assert!((num(&c["kx_mm_per_px"]) / kx - 1.0).abs() < 2e-5);
    assert!((num(&c["ky_mm_per_px"]) / ky - 1.0).abs() < 2e-5);
    assert!((num(&c["alpha_rad"]) - alpha).abs() < 1e-5);
    assert!((num(&c["x0_mm"]) - x0).abs() < 2e-3);
    assert!((num(&c["y0_mm"]) - y0).abs() < 2e-3);
}

//= spec/sim.md#the-render-command
//= type=test
//# `render measurement` MUST render the hole as the same true camera sees it with the drill TCP
//# at the given pose, and its truth MUST give the hole's deviation from the true camera TCP in mm.
/// The measurement truth is the hole in the true camera TCP, `(T_W_D T_D_T)^-1 p_W` (computed
/// here from the pose's rotation vector with nalgebra, not by the program's pose code), and
/// `measure` with the shipped calibration and the same pose recovers it and the hole's world
/// position.
#[test]
fn measure_recovers_the_measurement_truth() {
    let t = json_file(&sample("measurement.json"));
    let pose: Vec<f64> = t["pose_t_w_d"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    let rot = Rotation3::from_scaled_axis(Vector3::new(pose[3], pose[4], pose[5]));
    let mut t_w_d = Matrix4::identity();
    t_w_d.fixed_view_mut::<3, 3>(0, 0).copy_from(rot.matrix());
    t_w_d[(0, 3)] = pose[0];
    t_w_d[(1, 3)] = pose[1];
    t_w_d[(2, 3)] = pose[2];
    let board = json_file(&sample("board.json"));
    // The same true camera as the board's.
    assert_eq!(t["camera"], board["camera"]);
    let t_d_t = matrix(&t["camera"]["hand_eye"]);
    let hw = &t["hole_world_mm"];
    let p_w = Vector4::new(num(&hw[0]), num(&hw[1]), num(&hw[2]), 1.0);
    let p_t = (t_w_d * t_d_t).try_inverse().unwrap() * p_w;
    let dev = pair(&t["deviation_tcp_mm"]);
    assert!((dev[0] - p_t.x).abs() < 1e-9 && (dev[1] - p_t.y).abs() < 1e-9);
    // On the camera TCP plane the pinhole is the weak-perspective camera (eq. 3).
    let (kx, ky) = (
        num(&t["camera"]["k_x_mm_per_px"]),
        num(&t["camera"]["k_y_mm_per_px"]),
    );
    let c = pair(&t["holes"][0]["centre_px"]);
    assert!((c[0] - (647.5 + dev[0] / kx)).abs() < 1e-3);
    assert!((c[1] - (482.5 + dev[1] / ky)).abs() < 1e-3);

    let m = measure_json();
    let got = pair(&m["deviation_tcp_mm"]);
    assert!((got[0] - dev[0]).abs() < 2e-3 && (got[1] - dev[1]).abs() < 2e-3);
    let w = &m["hole_world_mm"];
    for k in 0..3 {
        assert!((num(&w[k]) - num(&hw[k])).abs() < 2e-3, "world {w}");
    }
}

fn measure_json() -> Value {
    let cal = sample("calibration.json");
    let m = sample("measurement.png");
    let t = json_file(&sample("measurement.json"));
    let pose: Vec<String> = t["pose_t_w_d"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| format!("{}", num(v)))
        .collect();
    let out = ok(&[
        "measure",
        "--calibration",
        cal.to_str().unwrap(),
        "--pose",
        &pose.join(","),
        "--format",
        "json",
        m.to_str().unwrap(),
    ]);
    serde_json::from_str(out.trim()).expect("one JSON object")
}

/// README.md's walk-through ("Trying the chain on simulated frames") states what `detect`,
/// `calibrate` and `measure` give on the shipped samples, and their truth, at the digits the
/// README prints; its commands are the samples' own.
#[test]
fn the_readme_walk_through_states_what_the_commands_give() {
    let readme = readme_common::readme();
    for line in [
        "drillvision detect data/samples/hole-clean.png",
        "drillvision calibrate --board data/board.toml data/samples/board.png -o calibration.json",
        "drillvision measure --calibration calibration.json --pose 0.5,60.2,0,0,0,0.005 data/samples/measurement.png",
    ] {
        assert!(readme.contains(line), "README.md shows `{line}`");
    }
    let hole = json_file(&sample("hole-clean.json"));
    let truth = pair(&hole["holes"][0]["centre_px"]);
    let got = detected_centre(&sample("hole-clean.png"));
    let board = json_file(&sample("board.json"));
    let cal = json_file(&sample("calibration.json"));
    let meas = json_file(&sample("measurement.json"));
    let dev_true = pair(&meas["deviation_tcp_mm"]);
    let m = measure_json();
    let dev = pair(&m["deviation_tcp_mm"]);
    let w = &m["hole_world_mm"];
    let sentence = format!(
        "On the shipped frames `detect` finds the clean hole at ({:.2}, {:.2}) px, the truth \
         being ({:.3}, {:.3}) px (`hole-clean.json`); `calibrate` gives k_x = {:.6} and k_y = \
         {:.6} mm/px, the true camera's being {} and {} (`board.json`); and `measure` gives a \
         deviation of ({:+.4}, {:+.4}) mm from the camera TCP, the truth being ({:+.4}, {:+.4}) \
         mm (`measurement.json`), and the hole at ({:.4}, {:.4}, {:.4}) mm in the world, where \
         it is at (0, 0, 0).",
        got[0],
        got[1],
        truth[0],
        truth[1],
        num(&cal["kx_mm_per_px"]),
        num(&cal["ky_mm_per_px"]),
        num(&board["camera"]["k_x_mm_per_px"]),
        num(&board["camera"]["k_y_mm_per_px"]),
        dev[0],
        dev[1],
        dev_true[0],
        dev_true[1],
        num(&w[0]),
        num(&w[1]),
        num(&w[2]),
    );
    assert_eq!(meas["hole_world_mm"], serde_json::json!([0.0, 0.0, 0.0]));
    readme_common::assert_readme_states("the walk-through's results", &sentence);
}
