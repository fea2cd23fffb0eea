//! `drillvision budget what-if` (spec/budget-evidence.md, "What-if"), checked against closed
//! forms: a budget whose only nonzero inputs are the robot's shift is a bivariate normal of
//! known σ (P(r <= R) = 1 - exp(-R²/2σ²), Rayleigh; 2Φ(R/σ) - 1 when one axis is degenerate),
//! and on the shipped budget the GUF variance of e_x moves by exactly the change of u² of an
//! input of sensitivity 1.

use drillvision::uncertainty::montecarlo::MonteCarlo;
use drillvision::uncertainty::whatif::{linspace, what_if, Target};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_drillvision");
const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");

/// The shipped budget with every input a constant 0 except robot_shift_x/y (normal, sd given).
fn shift_only(sx: f64, sy: f64) -> String {
    let mut t: toml::Table = toml::from_str(&std::fs::read_to_string(PAPER).unwrap()).unwrap();
    t.remove("correlation");
    for i in t["input"].as_array_mut().unwrap() {
        let i = i.as_table_mut().unwrap();
        let name = i["name"].as_str().unwrap().to_string();
        for k in ["a", "b", "d", "scale", "dof", "mean", "sd"] {
            i.remove(k);
        }
        i.insert("distribution".into(), "normal".into());
        i.insert("mean".into(), 0.0.into());
        let sd = match name.as_str() {
            "robot_shift_x" => sx,
            "robot_shift_y" => sy,
            _ => 0.0,
        };
        i.insert("sd".into(), sd.into());
    }
    toml::to_string(&t).unwrap()
}

#[test]
fn rayleigh_and_degenerate_closed_forms() {
    //= spec/budget-evidence.md#what-if
    //= type=test
    //# At each value the what-if MUST evaluate the budget with only the varied input or parameter
    //# changed, on the same seed and number of trials, and give the GUF standard uncertainties, the
    //# coverage circle's radius and the probability of conformity from Monte Carlo and from the GUF.
    let mc = MonteCarlo::new(7).with_threads(2);
    let m = 100_000u64;
    // Isotropic σ = 0.2 mm: p_c = 1 - exp(-0.25/0.08) = 0.956063; r95 = 2.4477 σ = 0.48954 mm.
    let text = shift_only(0.05, 0.2);
    let w = what_if(
        &text,
        "t.toml",
        &Target::InputUncertainty("robot_shift_x".into()),
        &[0.2],
        m,
        &mc,
        0.05,
    )
    .unwrap();
    let r = &w.rows[0];
    assert_eq!(w.budget_value, 0.05);
    let want = 1.0 - (-3.125f64).exp();
    assert!(
        (r.probability_guf - want).abs() < 1e-6,
        "{}",
        r.probability_guf
    );
    let se = (want * (1.0 - want) / m as f64).sqrt();
    assert!(
        (r.probability_mc - want).abs() < 4.0 * se,
        "{} vs {want}",
        r.probability_mc
    );
    assert!((r.guf_u_mm[0] - 0.2).abs() < 1e-12 && (r.guf_u_mm[1] - 0.2).abs() < 1e-12);
    assert!(
        (r.circle_radius_mm - 0.48954).abs() < 0.006,
        "{}",
        r.circle_radius_mm
    );
    // 1 - p_c = 0.0439 <= 0.05: conforms (the MC value is within 0.003 of it).
    assert!(r.conforms);
    // One axis degenerate (u(robot_shift_y) = 0), σx = 0.25: p_c = 2 Φ(2) - 1 = 0.954500.
    let text = shift_only(0.05, 0.0);
    let w = what_if(
        &text,
        "t.toml",
        &Target::InputUncertainty("robot_shift_x".into()),
        &linspace(0.25, 0.25, 1),
        m,
        &mc,
        0.05,
    )
    .unwrap();
    let r = &w.rows[0];
    assert!(
        (r.probability_guf - 0.954500).abs() < 1e-6,
        "{}",
        r.probability_guf
    );
    let se = (0.9545f64 * 0.0455 / m as f64).sqrt();
    assert!(
        (r.probability_mc - 0.9545).abs() < 4.0 * se,
        "{}",
        r.probability_mc
    );
}

#[test]
fn shipped_budget_input_and_parameter() {
    let text = std::fs::read_to_string(PAPER).unwrap();
    let mc = MonteCarlo::new(1).with_threads(2);
    // robot_shift_x enters e_x with sensitivity 1 (spec/uncertainty.md, "Sensitivities"):
    // u_c²(e_x) moves by the change of its u², u_c(e_y) does not move.
    let w = what_if(
        &text,
        PAPER,
        &Target::InputUncertainty("robot_shift_x".into()),
        &[0.01, 0.25],
        10_000,
        &mc,
        0.05,
    )
    .unwrap();
    let (a, b) = (&w.rows[0], &w.rows[1]);
    let d = b.guf_u_mm[0].powi(2) - a.guf_u_mm[0].powi(2);
    assert!((d - (0.0625 - 0.0001)).abs() < 1e-12, "{d}");
    assert_eq!(a.guf_u_mm[1], b.guf_u_mm[1]);
    assert!(a.probability_guf > b.probability_guf && a.circle_radius_mm < b.circle_radius_mm);
    // README: at u(robot_shift_x) = 0.25 mm, u_c(e_x) = 0.2551 mm and the GUF's 1 - p_c = 0.0516.
    assert!((b.guf_u_mm[0] - 0.2551).abs() < 5e-5, "{}", b.guf_u_mm[0]);
    assert!(
        (b.nonconformity_guf - 0.0516).abs() < 5e-5,
        "{}",
        b.nonconformity_guf
    );
    // L = mandril_offset_mm: the tool-axis terms (robot_eps_z_tool, tcp_axes_psi, 0.5 mrad
    // each) act with the lever L in X: u_c²(e_x) grows by 2 (0.0005 L)² between L values.
    let w = what_if(
        &text,
        PAPER,
        &Target::Parameter("mandril_offset_mm".into()),
        &[30.0, 120.0],
        10_000,
        &mc,
        0.05,
    )
    .unwrap();
    let d = w.rows[1].guf_u_mm[0].powi(2) - w.rows[0].guf_u_mm[0].powi(2);
    let want = 2.0 * ((0.0005f64 * 120.0).powi(2) - (0.0005f64 * 30.0).powi(2));
    assert!((d - want).abs() < 1e-9, "{d} vs {want}");
    assert_eq!(w.budget_value, 60.0);
}

#[test]
fn cli_formats_and_errors() {
    let out = Command::new(BIN)
        .args([
            "budget",
            "what-if",
            PAPER,
            "--input",
            "robot_shift_y",
            "--from",
            "0.02",
            "--to",
            "0.08",
            "--steps",
            "3",
            "--trials",
            "10000",
            "--format",
            "csv",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(lines[0].starts_with("value,guf_u_x_mm,guf_u_y_mm"));
    assert!(lines[2].starts_with("0.05,"), "{}", lines[2]);
    for (args, code, want) in [
        (
            vec!["--input", "nope", "--from", "0", "--to", "1"],
            1,
            "no input `nope`",
        ),
        (
            vec!["--param", "title", "--from", "0", "--to", "1"],
            1,
            "no key `title`",
        ),
        (
            vec!["--param", "iterations", "--from", "1.5", "--to", "2"],
            1,
            "integer",
        ),
        (
            vec!["--input", "robot_shift_x", "--from", "-1", "--to", "1"],
            1,
            "negative",
        ),
        (
            vec![
                "--input",
                "robot_shift_x",
                "--from",
                "0",
                "--to",
                "1",
                "--steps",
                "0",
            ],
            2,
            "--steps",
        ),
    ] {
        let mut a = vec!["budget", "what-if", PAPER, "--trials", "10000"];
        a.extend(args);
        let out = Command::new(BIN).args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{a:?}: {err}");
        assert!(
            err.contains(want) && (code == 2 || err.contains("paper.toml")),
            "{a:?}: {err}"
        );
    }
}
