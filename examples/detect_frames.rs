//! Writes the seeded simulator frames used by `scripts/opencv_detect.py` (the OpenCV
//! comparison): `OUTDIR/<category>_<seed>.png` and `OUTDIR/truth.json` mapping each file name
//! to its true ellipse centre `[u, v]` (px, DESIGN.md convention).
//!
//! Usage: `cargo run --release --example detect_frames -- OUTDIR [SEEDS_PER_CATEGORY]`

use drillvision::sim::{reference_case, Category};
use std::collections::BTreeMap;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(out) = args.next() else {
        eprintln!("usage: detect_frames OUTDIR [SEEDS_PER_CATEGORY]");
        return ExitCode::from(2);
    };
    let n: u64 = match args.next().map(|s| s.parse()) {
        None => 5,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("detect_frames: bad SEEDS_PER_CATEGORY: {e}");
            return ExitCode::from(2);
        }
    };
    let out = std::path::PathBuf::from(out);
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("detect_frames: cannot create {}: {e}", out.display());
        return ExitCode::from(1);
    }
    let mut truth = BTreeMap::new();
    for cat in Category::ALL {
        for seed in 1000..1000 + n {
            let r = match reference_case(cat, seed) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("detect_frames: {cat:?} seed {seed}: {e}");
                    return ExitCode::from(1);
                }
            };
            let name = format!("{cat:?}_{seed}.png").to_lowercase();
            if let Err(e) = r.image.save_png(out.join(&name)) {
                eprintln!("detect_frames: {e}");
                return ExitCode::from(1);
            }
            let c = r.holes[0].ellipse.centre;
            truth.insert(name, [c.u, c.v]);
        }
    }
    let json = serde_json::to_string_pretty(&truth).expect("serialisable");
    if let Err(e) = drillvision::atomic_file::write(&out.join("truth.json"), json.as_bytes()) {
        eprintln!("detect_frames: {e}");
        return ExitCode::from(1);
    }
    println!("wrote {} frames to {}", truth.len(), out.display());
    ExitCode::SUCCESS
}
