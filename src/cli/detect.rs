//! `drillvision detect`: detect the reference hole in each image.
//!
//! Contract (issue 3, "CLI contract"):
//!
//! ```text
//! drillvision detect [--method saliency-snake|saliency-snake-subpixel|least-squares|hough]
//!                    [--format json] [--overlay OUT.png] IMAGE...
//! ```
//!
//! With `--format json`, one JSON object per line per image, either
//! `{"image": "...", "method": "...", "center_px": [u, v], "semi_axes_px": [a, b],
//! "angle_rad": t, "rms_px": r, "center_cov_px2": [[uu, uv], [uv, vv]] | null,
//! "rim_visible_fraction": f | null, "outer_edge": {...} | null, "elapsed_ms": ms}` or
//! `{"image": "...", "error": "..."}`;
//! the exit status is 1 after all images when any failed. `elapsed_ms` times the detection
//! alone (decoding excluded). `--overlay` draws the fitted ellipse (red) and centre (green
//! cross) on the image; with several images the file name gets `-<image stem>` before its
//! extension, and `-<stem>-<k>` (k: the image's 1-based position) for images whose stems
//! coincide, so that no overlay overwrites another.

use super::CliError;
use drillvision::detect::{self, DetectorConfig, HoleDetection, Method};
use drillvision::image::GreyImage;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Output format of `detect`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One human-readable line per image.
    Text,
    /// One JSON object per line per image.
    Json,
}

/// Arguments of `drillvision detect`.
#[derive(clap::Args, Debug)]
pub struct DetectArgs {
    /// Detection method (default: the most accurate robust one).
    #[arg(long, default_value = "saliency-snake-subpixel", value_parser = parse_method)]
    pub method: Method,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Write a PNG with the fitted ellipse and centre drawn on the image.
    #[arg(long, value_name = "OUT.png")]
    pub overlay: Option<PathBuf>,
    /// Polarity of the hole against its surround: dark (the bore under coaxial light,
    /// default), bright, either.
    #[arg(long, value_enum, default_value = "dark")]
    pub polarity: PolarityArg,
    /// Expected radius of the hole, MIN,MAX px (semi-major axis).
    #[arg(long, value_name = "MIN,MAX", conflicts_with = "hole_diameter_mm")]
    pub radius_px: Option<String>,
    /// Diameter of the hole (mm); with --calibration, gives the expected radius in px.
    #[arg(long, value_name = "MM", requires = "calibration")]
    pub hole_diameter_mm: Option<f64>,
    /// Calibration file (k_x, k_y) for --hole-diameter-mm.
    #[arg(long, value_name = "FILE", requires = "hole_diameter_mm")]
    pub calibration: Option<PathBuf>,
    /// Relative tolerance on the radius from --hole-diameter-mm (default 0.15).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.15)]
    pub radius_tolerance: f64,
    /// Largest tilt of the hole's plane (degrees): the smallest axis ratio is its cosine
    /// (default 60, b/a >= 0.5).
    #[arg(long, value_name = "DEG")]
    pub max_tilt_deg: Option<f64>,
    /// Only a hole whose centre lies within --near-radius px of U,V (default position: the
    /// image centre, the camera TCP).
    #[arg(long, value_name = "U,V", requires = "near_radius")]
    pub near: Option<String>,
    /// Largest distance (px) of the hole's centre from --near (or the image centre).
    #[arg(long, value_name = "PX")]
    pub near_radius: Option<f64>,
    /// Images: greyscale 8/16-bit PNG, TIFF, PGM, or colour images (converted to grey).
    #[arg(required = true, value_name = "IMAGE")]
    pub images: Vec<PathBuf>,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

/// `--polarity`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PolarityArg {
    /// Darker than the surround.
    Dark,
    /// Brighter than the surround.
    Bright,
    /// Either.
    Either,
}

fn two_numbers(what: &str, s: &str) -> Result<[f64; 2], CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == 2 && v.iter().all(|x| x.is_finite()) => Ok([v[0], v[1]]),
        _ => Err(CliError::usage(format!(
            "{what} must be 2 finite numbers separated by a comma, got {s:?}"
        ))),
    }
}

/// The detector configuration of the selection options.
fn config(args: &DetectArgs) -> Result<DetectorConfig, CliError> {
    use drillvision::detect::{DetectorParams, Polarity};
    let mut p = DetectorParams {
        polarity: match args.polarity {
            PolarityArg::Dark => Polarity::Dark,
            PolarityArg::Bright => Polarity::Bright,
            PolarityArg::Either => Polarity::Either,
        },
        ..DetectorParams::default()
    };
    let tilt = match args.max_tilt_deg {
        Some(t) if t.is_finite() && (0.0..90.0).contains(&t) => Some(t.to_radians()),
        Some(t) => {
            return Err(CliError::usage(format!(
                "--max-tilt-deg must be in [0, 90), got {t}"
            )))
        }
        None => None,
    };
    if let Some(t) = tilt {
        p.min_axis_ratio = t.cos().max(1e-6);
    }
    if let Some(r) = &args.radius_px {
        p.radius_range_px = Some(two_numbers("--radius-px", r)?);
    }
    if let (Some(d), Some(cal)) = (args.hole_diameter_mm, &args.calibration) {
        let tol = args.radius_tolerance;
        if !(d.is_finite() && d > 0.0 && tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(CliError::usage(format!(
                "--hole-diameter-mm must be > 0 and --radius-tolerance in [0, 1), got {d} and {tol}"
            )));
        }
        let cal = drillvision::calib::Calibration::load(cal)?;
        p.radius_range_px = Some(DetectorParams::expected_radius(
            d,
            cal.kx_mm_per_px,
            cal.ky_mm_per_px,
            tol,
            tilt.unwrap_or(0.0),
        ));
    }
    if let Some(n) = &args.near {
        p.near_px = Some(two_numbers("--near", n)?);
    }
    p.near_radius_px = args.near_radius;
    DetectorConfig::new(p).map_err(|e| CliError::usage(e.to_string()))
}

/// One image's JSON line.
#[derive(serde::Serialize)]
struct JsonOk<'a> {
    image: &'a str,
    method: &'a str,
    center_px: [f64; 2],
    semi_axes_px: [f64; 2],
    angle_rad: f64,
    rms_px: f64,
    center_cov_px2: Option<[[f64; 2]; 2]>,
    rim_visible_fraction: Option<f64>,
    outer_edge: Option<JsonOuter>,
    elapsed_ms: f64,
}

#[derive(serde::Serialize)]
struct JsonOuter {
    center_px: [f64; 2],
    semi_axes_px: [f64; 2],
    angle_rad: f64,
    concentricity_px: f64,
}

#[derive(serde::Serialize)]
struct JsonErr<'a> {
    image: &'a str,
    error: &'a str,
}

/// The overlay paths of all images: `out` for one image, `<stem>-<image stem>.<ext>` for
/// several, with `-<k>` added where image stems repeat; an error when two would still coincide.
//= spec/inputs.md#outputs
//# With several images, `detect --overlay` MUST give every image its own overlay file.
fn overlay_paths(out: &Path, images: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    if images.len() <= 1 {
        return Ok(vec![out.to_path_buf()]);
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "overlay".into());
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    let stems: Vec<String> = images
        .iter()
        .map(|p| {
            p.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "image".into())
        })
        .collect();
    let paths: Vec<PathBuf> = stems
        .iter()
        .enumerate()
        .map(|(k, img)| {
            let repeated = stems.iter().filter(|s| *s == img).count() > 1;
            if repeated {
                out.with_file_name(format!("{stem}-{img}-{}.{ext}", k + 1))
            } else {
                out.with_file_name(format!("{stem}-{img}.{ext}"))
            }
        })
        .collect();
    for (k, p) in paths.iter().enumerate() {
        if paths[..k].contains(p) || images.contains(p) {
            return Err(CliError::usage(format!(
                "--overlay: the overlay {} of {} would overwrite another file of this run",
                p.display(),
                images[k].display()
            )));
        }
    }
    Ok(paths)
}

/// Draws the detection on an RGB copy of the image and writes it atomically as PNG.
fn candidates_of(e: &detect::DetectError) -> Option<&[detect::Candidate]> {
    match e {
        detect::DetectError::NoHole { candidates, .. }
        | detect::DetectError::SeveralCandidates { candidates, .. }
            if !candidates.is_empty() =>
        {
            Some(candidates)
        }
        _ => None,
    }
}

/// 3x5 bitmaps of the digits 0-9 (rows top to bottom, 3 bits each, high bit left).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

/// An RGB copy of a grey image to draw on, saved as PNG (atomically).
struct Canvas {
    rgb: image::RgbImage,
}

impl Canvas {
    fn of(img: &GreyImage) -> Self {
        let grey = img.to_u8();
        let mut rgb = image::RgbImage::new(img.width() as u32, img.height() as u32);
        for (px, &g) in rgb.pixels_mut().zip(grey.iter()) {
            *px = image::Rgb([g, g, g]);
        }
        Self { rgb }
    }

    /// Colours the pixel nearest `(u, v)`; points outside the image are skipped.
    fn put(&mut self, u: f64, v: f64, c: [u8; 3]) {
        let (x, y) = (u.round(), v.round());
        if x >= 0.0
            && y >= 0.0
            && x < f64::from(self.rgb.width())
            && y < f64::from(self.rgb.height())
        {
            self.rgb.put_pixel(x as u32, y as u32, image::Rgb(c));
        }
    }

    fn save(self, path: &Path) -> Result<(), String> {
        let mut bytes = Vec::new();
        image::DynamicImage::ImageRgb8(self.rgb)
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .map_err(|e| e.to_string())?;
        drillvision::atomic_file::write(path, &bytes).map_err(|e| e.to_string())
    }
}

//= spec/detector.md#cli
//# When detection fails with candidates, `drillvision detect --overlay` MUST draw each
//# candidate's ellipse, yellow when kept and blue when rejected, with its number in the error
//# message beside it.
fn write_candidates(
    img: &GreyImage,
    cands: &[detect::Candidate],
    path: &Path,
) -> Result<(), String> {
    let mut canvas = Canvas::of(img);
    let mut put = |u: f64, v: f64, c: [u8; 3]| canvas.put(u, v, c);
    for (k, c) in cands.iter().enumerate() {
        let colour = if c.verdict == detect::Verdict::Kept {
            [255, 255, 0]
        } else {
            [0, 128, 255]
        };
        let [a, b] = c.semi_axes;
        let n = (a.0 * 14.0).ceil().max(64.0) as usize;
        let (sa, ca) = c.angle.0.sin_cos();
        for j in 0..n {
            let t = j as f64 * std::f64::consts::TAU / n as f64;
            let (x, y) = (a.0 * t.cos(), b.0 * t.sin());
            put(
                c.center.u + ca * x - sa * y,
                c.center.v + sa * x + ca * y,
                colour,
            );
        }
        // The number, 3x scaled, above-left of the ellipse's top.
        let label = (k + 1).to_string();
        let (x0, y0) = (c.center.u - 6.0, c.center.v - b.0 - 20.0);
        for (i, ch) in label.bytes().enumerate() {
            let g = DIGITS[usize::from(ch - b'0')];
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for dy in 0..3 {
                            for dx in 0..3 {
                                put(
                                    x0 + (i * 12 + col * 3 + dx) as f64,
                                    y0 + (row * 3 + dy) as f64,
                                    colour,
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    canvas.save(path)
}

fn write_overlay(img: &GreyImage, d: &HoleDetection, path: &Path) -> Result<(), String> {
    let mut canvas = Canvas::of(img);
    let mut put = |u: f64, v: f64, c: [u8; 3]| canvas.put(u, v, c);
    let e = d.ellipse();
    let n = (e.perimeter() * 2.0).ceil().max(64.0) as usize;
    for k in 0..n {
        let p = e.point_at(k as f64 * std::f64::consts::TAU / n as f64);
        put(p[0], p[1], [255, 0, 0]);
    }
    let arm = (e.b * 0.15).clamp(4.0, 40.0);
    let mut s = -arm;
    while s <= arm {
        put(e.cu + s, e.cv, [0, 255, 0]);
        put(e.cu, e.cv + s, [0, 255, 0]);
        s += 0.5;
    }
    canvas.save(path)
}

//= spec/detector.md#cli
//# With `--format json`, `drillvision detect` MUST print, for each image, one line holding a JSON
//# object with exactly the keys `image`, `method`, `center_px`, `semi_axes_px`, `angle_rad`,
//# `rms_px`, `center_cov_px2`, `rim_visible_fraction`, `outer_edge`, `elapsed_ms`, or exactly
//# the keys `image` and `error`.
//= spec/detector.md#cli
//# When any image fails, `drillvision detect` MUST exit with a non-zero status after processing
//# all images.
/// Runs `detect` over the images.
pub fn run(args: DetectArgs) -> Result<ExitCode, CliError> {
    let cfg = config(&args)?;
    let limits = super::decode_limits()?;
    let mut failed = 0usize;
    let overlays = match &args.overlay {
        Some(out) => Some(overlay_paths(out, &args.images)?),
        None => None,
    };
    for (k, path) in args.images.iter().enumerate() {
        let name = path.display().to_string();
        let outcome = GreyImage::load_with(path, &limits)
            .map_err(|e| e.to_string())
            .and_then(|img| {
                let t0 = Instant::now();
                let r = detect::detect(&img, args.method, &cfg);
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                let d = match r {
                    Ok(d) => d,
                    Err(e) => {
                        // The overlay shows the candidates the detector saw, numbered as in
                        // the message.
                        if let (Some(paths), Some(cands)) = (&overlays, candidates_of(&e)) {
                            let p = &paths[k];
                            write_candidates(&img, cands, p).map_err(|w| {
                                format!("{e}; cannot write overlay {}: {w}", p.display())
                            })?;
                        }
                        return Err(e.to_string());
                    }
                };
                if let Some(paths) = &overlays {
                    let p = &paths[k];
                    write_overlay(&img, &d, p)
                        .map_err(|e| format!("cannot write overlay {}: {e}", p.display()))?;
                }
                Ok((d, ms))
            });
        match (outcome, args.format) {
            (Ok((d, ms)), Format::Json) => {
                let line = JsonOk {
                    image: &name,
                    method: d.method.name(),
                    center_px: [d.center.u, d.center.v],
                    semi_axes_px: [d.semi_major.0, d.semi_minor.0],
                    angle_rad: d.angle.0,
                    rms_px: d.rms_px.0,
                    center_cov_px2: d.center_cov_px2,
                    rim_visible_fraction: d.rim_visible_fraction,
                    outer_edge: d.outer_edge.map(|o| JsonOuter {
                        center_px: [o.center.u, o.center.v],
                        semi_axes_px: [o.semi_major.0, o.semi_minor.0],
                        angle_rad: o.angle.0,
                        concentricity_px: o.concentricity.0,
                    }),
                    elapsed_ms: ms,
                };
                outln!("{}", serde_json::to_string(&line).map_err(CliError::failed)?);
            }
            (Ok((d, ms)), Format::Text) => outln!(
                "{name}: centre ({:.4}, {:.4}) px, semi-axes {:.3} x {:.3} px, angle {:.4} rad, rms {:.4} px, {} in {:.2} ms",
                d.center.u, d.center.v, d.semi_major.0, d.semi_minor.0, d.angle.0, d.rms_px.0, d.method, ms
            ),
            (Err(e), Format::Json) => {
                failed += 1;
                let line = JsonErr {
                    image: &name,
                    error: &e,
                };
                outln!("{}", serde_json::to_string(&line).map_err(CliError::failed)?);
            }
            (Err(e), Format::Text) => {
                failed += 1;
                eprintln!("drillvision: {name}: {e}");
            }
        }
    }
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
