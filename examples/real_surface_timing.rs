//! Accuracy and wall-clock time of the default detector per category of the simulator (the
//! paper's seven and the seven real-surface ones of issue 14): centre RMS and max error,
//! failures, and the median and minimum time per frame over the seeds (one thread).
//!
//! Usage: `cargo run --release --example real_surface_timing [-- FIRST_SEED COUNT [NAME]]`
//! (default seeds 100..120, the README's; NAME keeps the categories whose name contains it).

use drillvision::detect::{self, DetectorConfig, Method};
use drillvision::sim::{reference_case, Category};
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parse = |i: usize, default: u64| match args.get(i) {
        None => Ok(default),
        Some(s) => s
            .parse::<u64>()
            .map_err(|e| format!("argument {}: {e}", i + 1)),
    };
    let (first, count) = match (parse(0, 100), parse(1, 20)) {
        (Ok(f), Ok(c)) if c > 0 => (f, c),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("real_surface_timing: {e}");
            return ExitCode::from(2);
        }
        _ => {
            eprintln!("real_surface_timing: COUNT must be positive");
            return ExitCode::from(2);
        }
    };
    let only = args.get(2).map(|s| s.to_lowercase());
    let cfg = DetectorConfig::default();
    println!("| category | centre RMS / max (px) | failures | median / min ms per frame |");
    println!("|---|---|---|---|");
    for cat in Category::ALL.into_iter().chain(Category::REAL_SURFACES) {
        let name = format!("{cat:?}");
        if only
            .as_ref()
            .is_some_and(|o| !name.to_lowercase().contains(o.as_str()))
        {
            continue;
        }
        let (mut ss, mut max, mut ok, mut failed) = (0.0f64, 0.0f64, 0usize, 0usize);
        let mut times = Vec::new();
        for seed in first..first + count {
            let r = match reference_case(cat, seed) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("real_surface_timing: {name} seed {seed}: {e}");
                    return ExitCode::from(1);
                }
            };
            let truth = r.holes[0].ellipse.centre;
            let t0 = Instant::now();
            let d = detect::detect(&r.image, Method::SaliencySnakeSubpixel, &cfg);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            match d {
                Ok(d) => {
                    let e = d.center.distance(truth).0;
                    ss += e * e;
                    max = max.max(e);
                    ok += 1;
                }
                Err(_) => failed += 1,
            }
        }
        times.sort_by(f64::total_cmp);
        println!(
            "| {name} | {:.4} / {max:.3} | {failed} | {:.1} / {:.1} |",
            (ss / ok.max(1) as f64).sqrt(),
            times[times.len() / 2],
            times[0]
        );
    }
    ExitCode::SUCCESS
}
