//! Speed of the Monte Carlo engine on the vision model (issue 5 target: 10^6 trials in
//! <= 0.5 s on the 2-core machine) and, in the same run, the vectorised numpy version of the
//! same model (`scripts/numpy_mc.py`) for the ratio quoted in the README.
//!
//!     cargo bench --bench montecarlo

use criterion::Criterion;
use drillvision::uncertainty::montecarlo::MonteCarlo;
use drillvision::uncertainty::vision::Budget;
use drillvision::uncertainty::{Distribution, FnModel, InputSet};
use std::hint::black_box;
use std::time::Instant;

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");

fn benches(c: &mut Criterion) {
    let (budget, _) = Budget::load(PAPER).expect("shipped budget");
    let model = budget.model().expect("model");
    let inputs = budget.input_set();
    let mut g = c.benchmark_group("montecarlo");
    g.sample_size(10);
    g.bench_function("vision_model_1e6_trials_all_threads", |b| {
        let mc = MonteCarlo::new(1);
        b.iter(|| black_box(mc.run(&model, &inputs, 1_000_000).expect("run")))
    });
    g.bench_function("vision_model_1e6_trials_1_thread", |b| {
        let mc = MonteCarlo::new(1).with_threads(1);
        b.iter(|| black_box(mc.run(&model, &inputs, 1_000_000).expect("run")))
    });
    let sum_in = InputSet::independent((0..4).map(|_| Distribution::Normal { mean: 0.0, sd: 1.0 }));
    let sum = FnModel::new(4, 1, |x: &[f64], y: &mut [f64]| y[0] = x.iter().sum());
    g.bench_function("jcgm101_9_2_2_1e6_trials", |b| {
        let mc = MonteCarlo::new(1);
        b.iter(|| black_box(mc.run(&sum, &sum_in, 1_000_000).expect("run")))
    });
    g.finish();
}

/// Times 10^6 trials (best of 5) and the numpy script in the same process run.
fn numpy_comparison() {
    let (budget, _) = Budget::load(PAPER).expect("shipped budget");
    let model = budget.model().expect("model");
    let inputs = budget.input_set();
    let mc = MonteCarlo::new(1);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        black_box(mc.run(&model, &inputs, 1_000_000).expect("run"));
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "rust: 1000000 trials of the vision model in {best:.4} s (best of 5, {} threads)",
        mc.threads
    );
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/numpy_mc.py");
    match std::process::Command::new("python3")
        .args([script, PAPER, "--trials", "1000000", "--json"])
        .output()
    {
        Ok(out) if out.status.success() => {
            let text = String::from_utf8_lossy(&out.stdout);
            let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap_or_default();
            if let Some(np) = v.get("seconds").and_then(|s| s.as_f64()) {
                println!(
                    "numpy {}: 1000000 trials in {np:.4} s (best of 3); rust is {:.1}x faster",
                    v.get("numpy").and_then(|s| s.as_str()).unwrap_or("?"),
                    np / best
                );
            } else {
                println!("numpy comparison: unexpected output {text}");
            }
        }
        Ok(out) => println!(
            "numpy comparison skipped: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ),
        Err(e) => println!("numpy comparison skipped: python3 not runnable ({e})"),
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
    numpy_comparison();
}
