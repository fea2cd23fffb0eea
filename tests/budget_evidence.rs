//! Type A inputs from a team's own data (spec/budget-evidence.md, "The team's own evidence"):
//! hand-made files with hand-computed results, simulated data of known σ (the estimate within
//! its sampling uncertainty), the entries pasted into the shipped budget, and bad files.

use drillvision::measure::records::{Record, Records, Xy, Xyz};
use drillvision::uncertainty::distributions::Distribution as Dist;
use drillvision::uncertainty::evidence::{
    from_centres, from_iso9283, from_records, simulated_frames, type_a, Evidence,
};
use drillvision::uncertainty::vision::Budget;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use sha2::{Digest, Sha256};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_drillvision");
const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");

fn hex(b: &[u8]) -> String {
    Sha256::digest(b)
        .iter()
        .map(|x| format!("{x:02x}"))
        .collect()
}

/// The shipped budget with the `[[input]]` block of `name` replaced by `entry`.
fn paste(name: &str, entry: &str) -> String {
    let text = std::fs::read_to_string(PAPER).unwrap();
    let key = format!("[[input]]\nname = \"{name}\"");
    let a = text.find(&key).unwrap();
    let b = a + 1 + text[a + 1..].find("\n[[input]]").unwrap();
    format!("{}{}\n{}", &text[..a], entry, &text[b..])
}

#[test]
fn type_a_of_hand_computed_data() {
    //= spec/budget-evidence.md#the-team-s-own-evidence
    //= type=test
    //# Each Type A evaluation MUST give the number of observations n, their mean, their
    //# experimental standard deviation s (denominator n - 1), the degrees of freedom n - 1, and
    //# a budget entry with the t distribution of one further observation (scale s √(1 + 1/n),
    //# n - 1 degrees of freedom) whose source holds the SHA-256 of the data.
    // 1..5: mean 3, Σ(x - 3)² = 10, s = √(10/4) = 1.581139, s/√5 = 0.707107,
    // scale = s √(6/5) = 1.732051 (= √3).
    let t = type_a("robot_repeatability_x", "mm", &[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
    assert_eq!((t.n, t.dof), (5, 4));
    assert!((t.mean - 3.0).abs() < 1e-15);
    assert!((t.sd - 1.581139).abs() < 1e-6);
    assert!((t.u_mean - 0.5f64.sqrt()).abs() < 1e-12);
    assert!((t.scale - 3f64.sqrt()).abs() < 1e-12);
    let entry = t.toml_entry("Type A: test, data sha256 abc");
    let b = Budget::from_toml_str(&paste("robot_repeatability_x", &entry), "pasted.toml").unwrap();
    let i = b
        .inputs
        .iter()
        .find(|i| i.name == "robot_repeatability_x")
        .unwrap();
    match i.distribution {
        Dist::StudentT { mean, scale, dof } => {
            assert_eq!((mean, dof), (0.0, 4.0));
            assert!((scale - 3f64.sqrt()).abs() < 1e-6);
        }
        ref d => panic!("{d:?}"),
    }
    assert!(i.source.contains("sha256 abc"));
    assert!(
        type_a("x", "mm", &[1.0, 2.0, 3.0]).is_err(),
        "3 observations: ν = 2"
    );
}

#[test]
fn iso9283_hand_made_table() {
    //= spec/budget-evidence.md#the-team-s-own-evidence
    //= type=test
    //# The ISO 9283 evaluation MUST give the pose accuracy AP as the distance of the barycentre of
    //# the attained positions from the commanded position, and the pose repeatability as
    //# RP = l̄ + 3 S_l, where l_j are the distances of the attained positions from their barycentre.
    // Barycentre (0, 0, 0); command (0.1, -0.2, 0.2): AP = √(0.01 + 0.04 + 0.04) = 0.3.
    // l = 1, 1, 1, 1, 0: l̄ = 0.8, S_l = √((4·0.04 + 0.64)/4) = √0.2, RP = 0.8 + 3√0.2 = 2.141641.
    // s_x = √(2/4) = 0.707107.
    let csv =
        "# ISO 9283 7.2, one pose, 5 cycles\nx_mm,y_mm,z_mm\n1,0,0\n-1,0,0\n0,1,0\n0,-1,0\n0,0,0\n";
    let e = from_iso9283("hand.csv", csv.as_bytes(), [0.1, -0.2, 0.2]).unwrap();
    let fig = |k: &str| e.figures.iter().find(|f| f.0 == k).unwrap().1;
    assert!((fig("AP / mm") - 0.3).abs() < 1e-12);
    assert!((fig("AP_x / mm") + 0.1).abs() < 1e-12);
    assert!((fig("RP / mm") - 2.141641).abs() < 1e-6);
    assert!((fig("S_l / mm") - 0.2f64.sqrt()).abs() < 1e-12);
    assert!((e.evaluations[0].sd - 0.5f64.sqrt()).abs() < 1e-12);
    assert_eq!(e.data_sha256, hex(csv.as_bytes()));
    assert!(e.toml.contains(&hex(csv.as_bytes())));
    // Column order from the header.
    let csv2 = "z_mm,x_mm,y_mm\n0,1,0\n0,-1,0\n0,0,1\n0,0,-1\n0,0,0\n";
    let e2 = from_iso9283("h2.csv", csv2.as_bytes(), [0.1, -0.2, 0.2]).unwrap();
    assert!((e2.figures[6].1 - 0.3).abs() < 1e-12);
    // The entries paste into the shipped budget.
    let block: String = e.toml.split("\n# AP").next().unwrap().to_string();
    let (rx, ry) = block.split_at(block.find("\n[[input]]").unwrap());
    let t = paste("robot_repeatability_x", rx);
    let t = {
        let key = "[[input]]\nname = \"robot_repeatability_y\"";
        let a = t.find(key).unwrap();
        let b = a + 1 + t[a + 1..].find("\n[[input]]").unwrap();
        format!("{}{}\n{}", &t[..a], ry.trim_start(), &t[b..])
    };
    Budget::from_toml_str(&t, "pasted.toml").unwrap();
}

#[test]
fn simulated_data_of_known_sigma() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    // ISO 9283: 200 cycles, σ = 0.02 mm per axis about (1000.05, 0.03, 500): s within 4 of its
    // standard error σ/√(2(n-1)) = 0.001 mm; the barycentre within 4 σ/√n of the offset.
    let n01 = Normal::new(0.0, 0.02).unwrap();
    let mut csv = String::from("x_mm,y_mm,z_mm\n");
    for _ in 0..200 {
        csv.push_str(&format!(
            "{},{},{}\n",
            1000.05 + n01.sample(&mut rng),
            0.03 + n01.sample(&mut rng),
            500.0 + n01.sample(&mut rng)
        ));
    }
    let e = from_iso9283("sim.csv", csv.as_bytes(), [1000.0, 0.0, 500.0]).unwrap();
    let se = 0.02 / (2.0f64 * 199.0).sqrt();
    for t in &e.evaluations {
        assert!((t.sd - 0.02).abs() < 4.0 * se, "{t:?}");
    }
    let fig = |k: &str| e.figures.iter().find(|f| f.0 == k).unwrap().1;
    let sm = 4.0 * 0.02 / 200f64.sqrt();
    assert!((fig("AP_x / mm") - 0.05).abs() < sm && (fig("AP_y / mm") - 0.03).abs() < sm);
    // RP of a 3-D isotropic normal: l is Maxwell with mean 2σ√(2/π) = 0.031915 and sd
    // σ√(3 - 8/π) = 0.013479, so RP ≈ 0.072353 mm (within 10 %).
    assert!(
        (fig("RP / mm") - 0.072353).abs() < 0.0072,
        "{}",
        fig("RP / mm")
    );

    // Records: 40 repeated measurements of hole 7, σ = 0.004 / 0.006 mm.
    let nx = Normal::new(0.0, 0.004).unwrap();
    let ny = Normal::new(0.0, 0.006).unwrap();
    let mut recs = Records::default();
    for k in 0..40 {
        let (dx, dy) = (0.2 + nx.sample(&mut rng), -0.1 + ny.sample(&mut rng));
        recs.records.push(Record {
            hole_id: 7,
            name: "R7".into(),
            nominal: Xyz::from_array([100.0, 200.0, 0.0]),
            deviation_tcp: Xy { x_mm: dx, y_mm: dy },
            deviation_world: Xyz::from_array([dx, dy, 0.0]),
            method: "iterative".into(),
            iterations: 3,
            residual_mm: 0.001,
            calibration: "test".into(),
            timestamp: format!("2026-12-15T10:{:02}:00Z", k),
            software_version: "test".into(),
        });
    }
    let xml = recs.to_xml().unwrap();
    let e: Evidence = from_records("r.xml", xml.as_bytes(), None, [0.0216, 0.0218]).unwrap();
    let se = |s: f64| s / (2.0f64 * 39.0).sqrt();
    assert!(
        (e.evaluations[0].sd - 0.004).abs() < 4.0 * se(0.004),
        "{:?}",
        e.evaluations[0]
    );
    assert!((e.evaluations[1].sd - 0.006).abs() < 4.0 * se(0.006));
    // In px: s / k.
    assert!((e.evaluations[2].sd - e.evaluations[0].sd / 0.0216).abs() < 1e-12);
    assert!((e.evaluations[3].sd - e.evaluations[1].sd / 0.0218).abs() < 1e-12);
    assert_eq!(e.evaluations[2].quantity, "detector_noise_u");
    assert!(e.toml.contains(&hex(xml.as_bytes())));
    // Two holes: the hole must be chosen.
    let mut two = recs.clone();
    two.records[0].hole_id = 8;
    let xml2 = two.to_xml().unwrap();
    let err = from_records("two.xml", xml2.as_bytes(), None, [0.0216; 2]).unwrap_err();
    assert!(
        err.to_string().contains("two.xml") && err.to_string().contains("--hole"),
        "{err}"
    );
    assert_eq!(
        from_records("two.xml", xml2.as_bytes(), Some(7), [0.0216; 2])
            .unwrap()
            .evaluations[0]
            .n,
        39
    );
}

#[test]
fn simulated_frames_of_a_static_hole() {
    // 6 frames, 3 DN noise: the detector's centre spread is small (the detector study measured
    // at most 0.009 px on whole cases; a static hole with sensor noise only is below 0.05 px)
    // and the mean centre is within 0.05 px of the truth.
    let (frames, truth) = simulated_frames(6, 2, 3.0).unwrap();
    let centres = drillvision::uncertainty::evidence::detect_centres(&frames).unwrap();
    let e = from_centres(&centres, Some([0.0216, 0.0218]), vec![], "h".into(), "sim").unwrap();
    for (t, c) in e.evaluations.iter().take(2).zip(truth) {
        assert!(t.sd > 0.0 && t.sd < 0.05, "{t:?}");
        assert!((t.mean - c).abs() < 0.05, "{t:?} vs truth {c}");
    }
    assert!((e.evaluations[2].sd - e.evaluations[0].sd * 0.0216).abs() < 1e-15);
    // Without noise the frames are identical: s = 0.
    let (f0, _) = simulated_frames(4, 2, 0.0).unwrap();
    assert!(f0.windows(2).all(|w| w[0].1 == w[1].1));
}

#[test]
fn cli_on_png_files_and_bad_files() {
    //= spec/budget-evidence.md#the-team-s-own-evidence
    //= type=test
    //# A data file that cannot be used MUST be refused with an error naming the file, and for a
    //# text table the line.
    let dir = tempfile::tempdir().unwrap();
    let (frames, _) = simulated_frames(4, 5, 2.0).unwrap();
    let mut paths = Vec::new();
    let mut listing = String::new();
    for (name, png) in &frames {
        let p = dir.path().join(name);
        std::fs::write(&p, png).unwrap();
        listing.push_str(&format!("{}  {}\n", hex(png), p.display()));
        paths.push(p.display().to_string());
    }
    let mut args = vec!["budget", "evidence", "frames", "--format", "toml"];
    args.extend(paths.iter().map(|s| s.as_str()));
    let out = Command::new(BIN).args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let toml = String::from_utf8(out.stdout).unwrap();
    // The source holds the sha256 of the `sha256sum` listing of the files.
    assert!(toml.contains(&hex(listing.as_bytes())), "{toml}");
    Budget::from_toml_str(
        &paste(
            "detector_noise_u",
            toml.split("\n[[input]]").next().unwrap(),
        ),
        "p.toml",
    )
    .unwrap();
    // Bad files.
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "x_mm,y_mm,z_mm\n1,2,3\n1,abc,3\n").unwrap();
    let no_header = dir.path().join("nh.csv");
    std::fs::write(&no_header, "1,2,3\n").unwrap();
    let short = dir.path().join("short.csv");
    std::fs::write(&short, "x_mm,y_mm,z_mm\n1,2,3\n1,2\n").unwrap();
    let not_png = dir.path().join("frame.png");
    std::fs::write(&not_png, "not an image").unwrap();
    let bad_xml = dir.path().join("r.xml");
    std::fs::write(&bad_xml, "<measurements format=\"other\"/>").unwrap();
    let s = |p: &std::path::Path| p.display().to_string();
    for (args, want) in [
        (
            vec![
                "iso9283".to_string(),
                s(&bad_csv),
                "--command".into(),
                "0,0,0".into(),
            ],
            "line 3: `abc` is not a number",
        ),
        (
            vec![
                "iso9283".to_string(),
                s(&no_header),
                "--command".into(),
                "0,0,0".into(),
            ],
            "line 1: header",
        ),
        (
            vec![
                "iso9283".to_string(),
                s(&short),
                "--command".into(),
                "0,0,0".into(),
            ],
            "line 3:",
        ),
        (
            vec![
                "frames".to_string(),
                s(&not_png),
                paths[0].clone(),
                paths[1].clone(),
                paths[2].clone(),
            ],
            "not an image",
        ),
        (
            vec!["records".to_string(), s(&bad_xml)],
            "not a records file",
        ),
    ] {
        let mut a = vec!["budget".to_string(), "evidence".to_string()];
        a.extend(args.clone());
        let out = Command::new(BIN).args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{a:?}: {err}");
        let file = args[1].clone();
        assert!(err.contains(&file) && err.contains(want), "{a:?}: {err}");
    }
}
