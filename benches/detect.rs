//! Speed of the detector on one 1296x966 simulator frame per method, and of the stages of
//! the default pipeline. Run `cargo bench --bench detect`; the medians go to README.md.

use criterion::{criterion_group, criterion_main, Criterion};
use drillvision::detect::{self, saliency, DetectorConfig, Method};
use drillvision::sim::{reference_case, Category};
use std::hint::black_box;

fn bench_methods(c: &mut Criterion) {
    let r = reference_case(Category::Clean, 1).expect("simulator case");
    let img = r.image;
    let cfg = DetectorConfig::default();
    let mut g = c.benchmark_group("detect_1296x966");
    g.sample_size(30);
    for m in Method::ALL {
        if m == Method::Hough {
            g.sample_size(10);
        }
        g.bench_function(m.name(), |b| {
            b.iter(|| detect::detect(black_box(&img), m, &cfg).expect("detects"))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("stages_1296x966");
    g.sample_size(30);
    g.bench_function("downsample_x4", |b| {
        b.iter(|| saliency::downsample(black_box(&img), 4))
    });
    let ds = saliency::downsample(&img, 4);
    g.bench_function("saliency_ft", |b| {
        b.iter(|| saliency::frequency_tuned(black_box(&ds)))
    });
    g.finish();
}

criterion_group!(benches, bench_methods);
criterion_main!(benches);
