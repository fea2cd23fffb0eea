//! One implementation of each equation: the "Called by" lists of `spec/eqNN.md` are true (each
//! named file calls the named item of the verified core), and no known inline form of an
//! equation appears in the application's sources (`src/`), where the verified module must be
//! called instead (issue 11).

use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file below `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The source without comment lines (`//`, `//!`, `///`), so that docs may name a formula.
fn code_of(path: &Path) -> String {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The `- \`file\`: \`item\` ...` entries of a spec file's "## Called by" section: the first
/// backticked span is the file, every further backticked span before the first `(` an item.
fn called_by(spec: &str) -> Vec<(String, Vec<String>)> {
    let Some(start) = spec.find("## Called by") else {
        return Vec::new();
    };
    let section = &spec[start..];
    let end = section[3..].find("\n## ").map_or(section.len(), |i| i + 3);
    section[..end]
        .lines()
        .filter(|l| l.starts_with("- `"))
        .map(|l| {
            let head = l.split(" (").next().unwrap();
            let spans: Vec<String> = head
                .split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect();
            (spans[0].clone(), spans[1..].to_vec())
        })
        .collect()
}

#[test]
fn every_called_by_entry_names_a_file_that_calls_the_item() {
    let mut checked = 0;
    for n in 1..=13 {
        let spec_path = root().join(format!("spec/eq{n:02}.md"));
        let spec = fs::read_to_string(&spec_path).unwrap();
        assert!(
            spec.contains("## Called by"),
            "{} has no \"Called by\" section",
            spec_path.display()
        );
        for (file, items) in called_by(&spec) {
            let code = code_of(&root().join(&file));
            assert!(!items.is_empty(), "eq{n:02}: {file} names no item");
            for item in items {
                // `module::item` is called as written or through a `use` of the module path.
                let last = item.rsplit("::").next().unwrap();
                assert!(
                    code.contains(&item) || code.contains(last),
                    "spec/eq{n:02}.md: {file} does not call `{item}`"
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "only {checked} call sites listed");
}

/// Inline forms of the equations, with what each computes. Each pattern is a plain substring
/// of normalised code (spaces removed).
const INLINE_FORMS: &[(&str, &str)] = &[
    (
        "[0][0]*p.x+m[0][1]*p.y+m[0][3]",
        "eq. (8): the hand-eye's 2x4 block product (call eq08_hand_eye)",
    ),
    (
        "kx_mm_per_px*(p.u",
        "eq. (3): pixel offset times k_x (call eq03_weak_perspective::WeakPerspective)",
    ),
    (
        "-(x0*c+y0*s)",
        "eq. (8): the printed translation (call eq08_hand_eye)",
    ),
    (
        "-l-(y0*c-x0*s)",
        "eq. (8): the printed translation (call eq08_hand_eye)",
    ),
    (
        "/self.k_x.0",
        "eq. (3): mm to pixels by k_x (call eq03_weak_perspective::WeakPerspective)",
    ),
    (
        "/self.kx)",
        "eq. (3): mm to pixels by k_x (call eq03_weak_perspective)",
    ),
    (
        "z0*e_conv.eps",
        "eq. (4): the Abbe term (call eq04_camera_cs_calibration_error::abbe_terms)",
    ),
    (
        "x0*sa-y0*ca",
        "eq. (8): the derivative of the translation by alpha (call eq08_hand_eye::planar_sensitivities)",
    ),
    (
        "-sa*d0[0]+ca*d0[1]",
        "eq. (8): the derivative of the rotation block by alpha (call eq08_hand_eye::planar_sensitivities)",
    ),
    (
        "Pose::translation(0.0,0.0,cam.z0)",
        "eq. (4): camera CS offset by z (call eq04_camera_cs_calibration_error::estimated_tcp_exact)",
    ),
];

#[test]
fn no_equation_is_computed_inline_in_the_application() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    assert!(files.len() > 50, "only {} source files found", files.len());
    let mut found = Vec::new();
    for f in &files {
        let code: String = code_of(f).chars().filter(|c| !c.is_whitespace()).collect();
        for (pattern, what) in INLINE_FORMS {
            let p: String = pattern.chars().filter(|c| !c.is_whitespace()).collect();
            if code.contains(&p) {
                found.push(format!("{}: {what}", f.display()));
            }
        }
    }
    assert!(found.is_empty(), "inline equations:\n{}", found.join("\n"));
}

#[test]
fn the_inline_form_check_sees_the_forms_it_looks_for() {
    // The check itself can fail: the first version of `Calibration::tcp_to_drill`, before the
    // hand-eye was computed by eq08_hand_eye, is caught.
    let old = "PlanePoint::new(m[0][0] * p.x + m[0][1] * p.y + m[0][3], m[1][0] * p.x + m[1][1] * p.y + m[1][3])";
    let code: String = old.chars().filter(|c| !c.is_whitespace()).collect();
    assert!(INLINE_FORMS
        .iter()
        .any(|(p, _)| code.contains(&p.replace(' ', ""))));
    let old3 = "PlanePoint::new(self.kx_mm_per_px * (p.u - c.u), self.ky_mm_per_px * (p.v - c.v))";
    let code3: String = old3.chars().filter(|c| !c.is_whitespace()).collect();
    assert!(INLINE_FORMS.iter().any(|(p, _)| code3.contains(p)));
}
