//! Type A inputs from a team's own data (JCGM 100 4.2): the detector's centre repeatability
//! from a series of frames of a static hole, the repeatability of the measured deviation from
//! repeated measurements of one hole in records XML, and the robot's pose repeatability and
//! accuracy from an ISO 9283 table of attained positions. Each gives the estimate, the
//! standard deviation, the degrees of freedom and a budget entry (TOML) whose `source` holds
//! the data's SHA-256 (spec/budget-evidence.md, "The team's own evidence").

use super::report::sha256_hex;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Errors of the evidence readers; each names the file, and the line where there is one.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum EvidenceError {
    /// A data file is not valid.
    #[error("{path}: {message}")]
    Data {
        /// The file.
        path: String,
        /// What is wrong (with the line number for text tables).
        message: String,
    },
    /// Too few observations for a standard deviation with finite-variance t.
    #[error("{what}: {n} observations, at least {min} are needed")]
    TooFew {
        /// What was counted.
        what: String,
        /// Observations.
        n: usize,
        /// The least number.
        min: usize,
    },
}

/// The fewest observations of a Type A evaluation: the budget entry is a t distribution with
/// ν = n - 1 degrees of freedom, whose variance is finite for ν > 2.
pub const MIN_OBSERVATIONS: usize = 4;

/// The Type A evaluation of one quantity from n observations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TypeA {
    /// The budget input it gives (or the quantity's name).
    pub quantity: String,
    /// The unit.
    pub unit: String,
    /// n.
    pub n: usize,
    /// The arithmetic mean (JCGM 100 4.2.1).
    pub mean: f64,
    /// s, the experimental standard deviation (n - 1 denominator, JCGM 100 4.2.2).
    pub sd: f64,
    /// ν = n - 1.
    pub dof: usize,
    /// s / √n, the standard uncertainty of the mean (JCGM 100 4.2.3).
    pub u_mean: f64,
    /// The scale of the budget entry: s √(1 + 1/n), the t distribution of one further
    /// observation (the repeatability the budget's input describes).
    pub scale: f64,
}

/// The Type A evaluation of `values` (at least [`MIN_OBSERVATIONS`]).
//= spec/budget-evidence.md#the-team-s-own-evidence
//# Each Type A evaluation MUST give the number of observations n, their mean, their
//# experimental standard deviation s (denominator n - 1), the degrees of freedom n - 1, and
//# a budget entry with the t distribution of one further observation (scale s √(1 + 1/n),
//# n - 1 degrees of freedom) whose source holds the SHA-256 of the data.
pub fn type_a(quantity: &str, unit: &str, values: &[f64]) -> Result<TypeA, EvidenceError> {
    let n = values.len();
    if n < MIN_OBSERVATIONS {
        return Err(EvidenceError::TooFew {
            what: quantity.to_string(),
            n,
            min: MIN_OBSERVATIONS,
        });
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
    let sd = (ss / (n - 1) as f64).sqrt();
    Ok(TypeA {
        quantity: quantity.to_string(),
        unit: unit.to_string(),
        n,
        mean,
        sd,
        dof: n - 1,
        u_mean: sd / (n as f64).sqrt(),
        scale: sd * (1.0 + 1.0 / n as f64).sqrt(),
    })
}

fn toml_string(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c if c.is_control() => {
                let _ = write!(o, "\\u{:04X}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

impl TypeA {
    /// The budget entry: a zero-mean t distribution of scale s √(1 + 1/n) and ν = n - 1 (the
    /// input is an error about the true value, so its mean is 0; the observed mean is in the
    /// source), with `source` given.
    pub fn toml_entry(&self, source: &str) -> String {
        format!(
            "[[input]]\nname = {}\ndistribution = \"student_t\"\nmean = 0.0\nscale = {:.6e}\ndof = {}\nunit = {}\nsource = {}\n",
            toml_string(&self.quantity),
            self.scale,
            self.dof,
            toml_string(&self.unit),
            toml_string(source)
        )
    }
}

/// The result of one evidence command: its evaluations, the entries to paste and notes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evidence {
    /// What the data are.
    pub kind: String,
    /// The files read (empty for simulated data).
    pub files: Vec<String>,
    /// SHA-256 of the data (for several files: of their `sha256sum`-style listing).
    pub data_sha256: String,
    /// The Type A evaluations.
    pub evaluations: Vec<TypeA>,
    /// Further figures (ISO 9283 RP and AP, the mean centre...), name and value.
    pub figures: Vec<(String, f64)>,
    /// The budget entries, TOML, ready to paste.
    pub toml: String,
    /// What the entries mean and what they do not cover.
    pub notes: Vec<String>,
}

/// SHA-256 of several files: of the listing `"<sha256>  <name>\n"` per file in the order given
/// (the output of `sha256sum FILES...`), so a team can check it with standard tools.
pub fn files_sha256(files: &[(String, Vec<u8>)]) -> String {
    if files.len() == 1 {
        return sha256_hex(&files[0].1);
    }
    let mut listing = String::new();
    for (name, bytes) in files {
        let _ = writeln!(listing, "{}  {}", sha256_hex(bytes), name);
    }
    sha256_hex(listing.as_bytes())
}

/// Detector repeatability from frames of a static hole: the detected centres (px) and, when
/// the scales are known (a calibration), the same in mm.
pub fn from_centres(
    centres: &[[f64; 2]],
    scale_mm_per_px: Option<[f64; 2]>,
    files: Vec<String>,
    data_sha256: String,
    origin: &str,
) -> Result<Evidence, EvidenceError> {
    let u: Vec<f64> = centres.iter().map(|c| c[0]).collect();
    let v: Vec<f64> = centres.iter().map(|c| c[1]).collect();
    let eu = type_a("detector_noise_u", "px", &u)?;
    let ev = type_a("detector_noise_v", "px", &v)?;
    let src = |e: &TypeA| {
        format!(
            "Type A: drillvision budget evidence frames, {origin}; n = {} frames of a static hole, s = {:.4} px, mean centre {:.3} px, data sha256 {data_sha256}",
            e.n, e.sd, e.mean
        )
    };
    let mut toml = format!("{}\n{}", eu.toml_entry(&src(&eu)), ev.toml_entry(&src(&ev)));
    let mut evaluations = vec![eu.clone(), ev.clone()];
    let mut figures = vec![
        ("mean centre u / px".to_string(), eu.mean),
        ("mean centre v / px".to_string(), ev.mean),
    ];
    if let Some([kx, ky]) = scale_mm_per_px {
        let um: Vec<f64> = u.iter().map(|x| x * kx).collect();
        let vm: Vec<f64> = v.iter().map(|x| x * ky).collect();
        evaluations.push(type_a("centre_repeatability_x", "mm", &um)?);
        evaluations.push(type_a("centre_repeatability_y", "mm", &vm)?);
        figures.push(("k_x / (mm/px)".into(), kx));
        figures.push(("k_y / (mm/px)".into(), ky));
        toml.push_str(&format!(
            "# in mm with the calibration's k_x = {kx}, k_y = {ky} mm/px: s = {:.3e} / {:.3e} mm\n",
            eu.sd * kx,
            ev.sd * ky
        ));
    }
    Ok(Evidence {
        kind: "detector repeatability from frames of a static hole".into(),
        files,
        data_sha256,
        evaluations,
        figures,
        toml,
        notes: vec![
            "the frames' spread is the detector's repeatability on this hole and light (sensor noise, illumination flicker, vibration); the detector's bias is not seen by a static series (detector_bias_* stay Type B)".into(),
        ],
    })
}

/// Repeatability of the measured deviation from repeated measurements of one hole in records
/// XML (`hole`: its id; `None` when the file holds one hole only). `scale_mm_per_px` turns
/// the spread into the detector inputs' pixels.
pub fn from_records(
    path: &str,
    bytes: &[u8],
    hole: Option<u32>,
    scale_mm_per_px: [f64; 2],
) -> Result<Evidence, EvidenceError> {
    let bad = |m: String| EvidenceError::Data {
        path: path.to_string(),
        message: m,
    };
    let text = std::str::from_utf8(bytes).map_err(|e| bad(format!("not UTF-8: {e}")))?;
    let recs = crate::measure::records::Records::from_xml(text)
        .map_err(|e| bad(format!("not a records file: {e}")))?;
    let mut ids: Vec<u32> = recs.records.iter().map(|r| r.hole_id).collect();
    ids.sort_unstable();
    ids.dedup();
    let id = match (hole, ids.as_slice()) {
        (Some(h), _) => h,
        (None, [one]) => *one,
        (None, []) => return Err(bad("no records".into())),
        (None, many) => {
            return Err(bad(format!(
                "records of {} holes (ids {:?}): choose one with --hole",
                many.len(),
                many
            )))
        }
    };
    let sel: Vec<_> = recs.records.iter().filter(|r| r.hole_id == id).collect();
    if sel.is_empty() {
        return Err(bad(format!("no record of hole {id} (ids {ids:?})")));
    }
    let x: Vec<f64> = sel.iter().map(|r| r.deviation_tcp.x_mm).collect();
    let y: Vec<f64> = sel.iter().map(|r| r.deviation_tcp.y_mm).collect();
    let ex = type_a("measured_deviation_x", "mm", &x)?;
    let ey = type_a("measured_deviation_y", "mm", &y)?;
    let sha = sha256_hex(bytes);
    let [kx, ky] = scale_mm_per_px;
    let px = |e: &TypeA, k: f64, name: &str| TypeA {
        quantity: name.to_string(),
        unit: "px".into(),
        mean: e.mean / k,
        sd: e.sd / k,
        u_mean: e.u_mean / k,
        scale: e.scale / k,
        ..e.clone()
    };
    let du = px(&ex, kx, "detector_noise_u");
    let dv = px(&ey, ky, "detector_noise_v");
    let src = |e: &TypeA, axis: &str, k: f64| {
        format!(
            "Type A: drillvision budget evidence records {path}, hole {id}: n = {} repeated measurements, s({axis}) = {:.4e} mm = {:.4} px at k = {k} mm/px (mean deviation {:.4} mm), data sha256 {sha}",
            e.n,
            e.sd,
            e.sd / k,
            e.mean
        )
    };
    let toml = format!(
        "{}\n{}",
        du.toml_entry(&src(&ex, "x", kx)),
        dv.toml_entry(&src(&ey, "y", ky))
    );
    Ok(Evidence {
        kind: format!("repeatability of the measured deviation of hole {id}"),
        files: vec![path.to_string()],
        data_sha256: sha,
        evaluations: vec![ex.clone(), ey.clone(), du, dv],
        figures: vec![
            ("mean deviation x / mm".into(), ex.mean),
            ("mean deviation y / mm".into(), ey.mean),
        ],
        toml,
        notes: vec![
            "the spread of repeated measurements holds every effect that changes between them (detector, light, the robot's pose noise at the images); put in place of detector_noise_u/v it covers them, so servo_pose_noise_x/y may then be set to their share of the non-repeated part only, or kept (conservative)".into(),
        ],
    })
}

/// One attained position of an ISO 9283 table.
type Xyz = [f64; 3];

/// Parses an ISO 9283 table of attained positions (CSV: a header `x_mm,y_mm,z_mm`, one row per
/// cycle, `#` comment lines); errors name the file and the line.
//= spec/budget-evidence.md#the-team-s-own-evidence
//# A data file that cannot be used MUST be refused with an error naming the file, and for a
//# text table the line.
pub fn parse_attained(path: &str, text: &str) -> Result<Vec<Xyz>, EvidenceError> {
    let bad = |line: usize, m: String| EvidenceError::Data {
        path: path.to_string(),
        message: format!("line {line}: {m}"),
    };
    let mut out = Vec::new();
    let mut header: Option<[usize; 3]> = None;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = l.split(',').map(|c| c.trim()).collect();
        match header {
            None => {
                let find = |name: &str| {
                    cells.iter().position(|c| c.eq_ignore_ascii_case(name)).ok_or_else(|| {
                        bad(
                            line,
                            format!("header `{l}` lacks the column `{name}` (expected x_mm,y_mm,z_mm)"),
                        )
                    })
                };
                header = Some([find("x_mm")?, find("y_mm")?, find("z_mm")?]);
            }
            Some(cols) => {
                let mut p = [0.0; 3];
                for (j, c) in cols.iter().enumerate() {
                    let cell = cells.get(*c).ok_or_else(|| {
                        bad(
                            line,
                            format!("{} cells, column {} missing", cells.len(), c + 1),
                        )
                    })?;
                    let v: f64 = cell
                        .parse()
                        .map_err(|_| bad(line, format!("`{cell}` is not a number")))?;
                    if !v.is_finite() {
                        return Err(bad(line, format!("`{cell}` is not finite")));
                    }
                    p[j] = v;
                }
                out.push(p);
            }
        }
    }
    if header.is_none() {
        return Err(EvidenceError::Data {
            path: path.to_string(),
            message: "no header line x_mm,y_mm,z_mm".into(),
        });
    }
    Ok(out)
}

/// ISO 9283 pose repeatability and accuracy of one commanded pose from its attained positions:
/// the barycentre x̄, AP = |x̄ - command| (and per axis), l_j = |x_j - x̄|, RP = l̄ + 3 S_l with
/// S_l the standard deviation of the l_j (n - 1); the budget's `robot_repeatability_x/y` as
/// Type A entries of the per-axis spread.
//= spec/budget-evidence.md#the-team-s-own-evidence
//# The ISO 9283 evaluation MUST give the pose accuracy AP as the distance of the barycentre of
//# the attained positions from the commanded position, and the pose repeatability as
//# RP = l̄ + 3 S_l, where l_j are the distances of the attained positions from their barycentre.
pub fn from_iso9283(path: &str, bytes: &[u8], command: Xyz) -> Result<Evidence, EvidenceError> {
    let text = std::str::from_utf8(bytes).map_err(|e| EvidenceError::Data {
        path: path.to_string(),
        message: format!("not UTF-8: {e}"),
    })?;
    let pts = parse_attained(path, text)?;
    let n = pts.len();
    if n < MIN_OBSERVATIONS {
        return Err(EvidenceError::TooFew {
            what: format!("{path}: attained positions"),
            n,
            min: MIN_OBSERVATIONS,
        });
    }
    let mut bar = [0.0; 3];
    for p in &pts {
        for j in 0..3 {
            bar[j] += p[j] / n as f64;
        }
    }
    let ap_axis = [
        bar[0] - command[0],
        bar[1] - command[1],
        bar[2] - command[2],
    ];
    let ap = (ap_axis[0].powi(2) + ap_axis[1].powi(2) + ap_axis[2].powi(2)).sqrt();
    let l: Vec<f64> = pts
        .iter()
        .map(|p| {
            ((p[0] - bar[0]).powi(2) + (p[1] - bar[1]).powi(2) + (p[2] - bar[2]).powi(2)).sqrt()
        })
        .collect();
    let lbar = l.iter().sum::<f64>() / n as f64;
    let sl = (l.iter().map(|x| (x - lbar).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let rp = lbar + 3.0 * sl;
    let x: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let y: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    let ex = type_a("robot_repeatability_x", "mm", &x)?;
    let ey = type_a("robot_repeatability_y", "mm", &y)?;
    let sha = sha256_hex(bytes);
    let src = |e: &TypeA, axis: &str| {
        format!(
            "Type A: drillvision budget evidence iso9283 {path}: n = {} cycles to one commanded pose, s({axis}) = {:.4e} mm; RP = {rp:.4} mm, AP = {ap:.4} mm (ISO 9283 7.2.1, 7.2.2), data sha256 {sha}",
            e.n, e.sd
        )
    };
    let mut toml = format!(
        "{}\n{}",
        ex.toml_entry(&src(&ex, "x")),
        ey.toml_entry(&src(&ey, "y"))
    );
    let _ = write!(
        toml,
        "\n# AP at this pose: ({:+.4}, {:+.4}, {:+.4}) mm, |AP| = {ap:.4} mm. It is the absolute\n# accuracy of one pose, not robot_shift (the error of the relative camera-TCP-to-drill-TCP\n# move); as a conservative bound of that shift, uncomment:\n",
        ap_axis[0], ap_axis[1], ap_axis[2]
    );
    for (j, axis) in ["x", "y"].iter().enumerate() {
        let a = ap_axis[j].abs();
        let _ = write!(
            toml,
            "# [[input]]\n# name = \"robot_shift_{axis}\"\n# distribution = \"rectangular\"\n# a = {:.6e}\n# b = {:.6e}\n# unit = \"mm\"\n# source = \"ISO 9283 AP_{axis} = {:+.4} mm of {path} taken as a bound of the relative move's error, data sha256 {sha}\"\n",
            -a, a, ap_axis[j]
        );
    }
    Ok(Evidence {
        kind: "ISO 9283 pose repeatability and accuracy of one commanded pose".into(),
        files: vec![path.to_string()],
        data_sha256: sha,
        evaluations: vec![ex, ey],
        figures: vec![
            ("barycentre x / mm".into(), bar[0]),
            ("barycentre y / mm".into(), bar[1]),
            ("barycentre z / mm".into(), bar[2]),
            ("AP_x / mm".into(), ap_axis[0]),
            ("AP_y / mm".into(), ap_axis[1]),
            ("AP_z / mm".into(), ap_axis[2]),
            ("AP / mm".into(), ap),
            ("l mean / mm".into(), lbar),
            ("S_l / mm".into(), sl),
            ("RP / mm".into(), rp),
        ],
        toml,
        notes: vec![
            "the robot_repeatability_x/y entries are the per-axis spread of the attained positions (the budget's inputs are per axis; RP is a radius holding about 99.7 % of the positions)".into(),
        ],
    })
}

/// The evidence as text: the evaluations, the figures, the notes and the entries.
pub fn evidence_text(e: &Evidence) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{} (data sha256 {})", e.kind, e.data_sha256);
    let _ = writeln!(
        s,
        "{:<26} {:>5} {:>4} {:>13} {:>12} {:>4} {:>12} {:>12}",
        "quantity", "unit", "n", "mean", "s", "nu", "s/sqrt(n)", "entry scale"
    );
    for t in &e.evaluations {
        let _ = writeln!(
            s,
            "{:<26} {:>5} {:>4} {:>13.6e} {:>12.4e} {:>4} {:>12.4e} {:>12.4e}",
            t.quantity, t.unit, t.n, t.mean, t.sd, t.dof, t.u_mean, t.scale
        );
    }
    for (k, v) in &e.figures {
        let _ = writeln!(s, "{k}: {v:.6}");
    }
    for n in &e.notes {
        let _ = writeln!(s, "note: {n}");
    }
    let _ = writeln!(
        s,
        "\n# budget entries (paste into the budget file):\n{}",
        e.toml
    );
    s
}

/// Detects the hole in each frame (the default detector, saliency-snake-subpixel) and gives
/// the centres, px; an undecodable frame or a failed detection names the file.
pub fn detect_centres(frames: &[(String, Vec<u8>)]) -> Result<Vec<[f64; 2]>, EvidenceError> {
    use crate::detect::{detect, DetectorConfig, Method};
    let cfg = DetectorConfig::default();
    frames
        .iter()
        .map(|(name, bytes)| {
            let img = crate::image::GreyImage::decode(bytes).map_err(|e| EvidenceError::Data {
                path: name.clone(),
                message: format!("not an image: {e}"),
            })?;
            let d = detect(&img, Method::SaliencySnakeSubpixel, &cfg).map_err(|e| {
                EvidenceError::Data {
                    path: name.clone(),
                    message: format!("no hole detected: {e}"),
                }
            })?;
            Ok([d.center.u, d.center.v])
        })
        .collect()
}

/// Named data files: (name, bytes).
pub type NamedFiles = Vec<(String, Vec<u8>)>;

/// `n` simulated frames (PNG bytes) of one static hole: the clean reference case of `seed`
/// (spec/sim.md, presets) rendered once without noise, then per frame independent Gaussian
/// noise of `noise_dn` grey levels added to every pixel (ChaCha8, seed and frame index),
/// rounded and clipped. Returns the frames and the true image-ellipse centre, px.
pub fn simulated_frames(
    n: usize,
    seed: u64,
    noise_dn: f64,
) -> Result<(NamedFiles, [f64; 2]), EvidenceError> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let sim = |m: String| EvidenceError::Data {
        path: "simulated frames".into(),
        message: m,
    };
    if !(noise_dn.is_finite() && noise_dn >= 0.0) {
        return Err(sim(format!(
            "noise {noise_dn} DN: expected a finite value >= 0"
        )));
    }
    let mut spec = crate::sim::reference_case_spec(crate::sim::Category::Clean, seed);
    spec.imaging.noise = crate::sim::NoiseConfig {
        full_well_electrons: None,
        read_noise_dn: 0.0,
    };
    let clean = spec.render().map_err(|e| sim(e.to_string()))?;
    let truth = clean.holes[0].ellipse.centre;
    let max = f64::from(clean.image.max_value());
    let normal = Normal::new(0.0, noise_dn).map_err(|e| sim(e.to_string()))?;
    let mut frames = Vec::with_capacity(n);
    for i in 0..n {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
            seed ^ (0x9e37_79b9_7f4a_7c15u64.wrapping_mul(i as u64 + 1)),
        );
        let data: Vec<u16> = clean
            .image
            .pixels()
            .iter()
            .map(|&p| {
                (f64::from(p) + normal.sample(&mut rng))
                    .round()
                    .clamp(0.0, max) as u16
            })
            .collect();
        let img = crate::image::GreyImage::new(
            clean.image.width(),
            clean.image.height(),
            clean.image.bit_depth(),
            data,
        )
        .map_err(|e| sim(e.to_string()))?;
        let png = img.encode_png().map_err(|e| sim(e.to_string()))?;
        frames.push((format!("simulated-{seed}-{i:04}.png"), png));
    }
    Ok((frames, [truth.u, truth.v]))
}
