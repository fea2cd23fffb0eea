//! Times the detector the way `scripts/opencv_detect.py` times OpenCV: each image is decoded
//! once and detected `REPEATS` times in a row (warm caches, decoding excluded). Prints one
//! JSON line per detection in the format of `drillvision detect --format json`.
//!
//! Usage: `cargo run --release --example detect_repeat -- METHOD REPEATS IMAGE...`

use drillvision::detect::{self, DetectorConfig, Method};
use drillvision::image::GreyImage;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || {
        eprintln!("usage: detect_repeat METHOD REPEATS IMAGE...");
        ExitCode::from(2)
    };
    let (Some(method), Some(repeats)) = (args.first(), args.get(1)) else {
        return usage();
    };
    let Ok(method) = method.parse::<Method>() else {
        return usage();
    };
    let Ok(repeats) = repeats.parse::<usize>() else {
        return usage();
    };
    let cfg = DetectorConfig::default();
    let mut failed = false;
    for path in &args[2..] {
        let img = match GreyImage::load(path) {
            Ok(img) => img,
            Err(e) => {
                println!(
                    "{}",
                    serde_json::json!({"image": path, "error": e.to_string()})
                );
                failed = true;
                continue;
            }
        };
        for _ in 0..repeats {
            let t0 = Instant::now();
            let r = detect::detect(&img, method, &cfg);
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            let line = match r {
                Ok(d) => serde_json::json!({
                    "image": path,
                    "method": method.name(),
                    "center_px": [d.center.u, d.center.v],
                    "elapsed_ms": ms,
                }),
                Err(e) => {
                    failed = true;
                    serde_json::json!({"image": path, "error": e.to_string()})
                }
            };
            println!("{line}");
        }
    }
    if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
