//! Wall-clock timing of the detector on seeded 1296x966 simulator frames, robust to a busy
//! machine: each method runs `N` times per frame and the minimum and the median are printed
//! (the minimum approximates an idle core). Stage times of the default pipeline too, with the
//! tests that decide whether a real-surface pass runs.
//!
//! Usage: `cargo run --release --example detect_timing [-- N]`

use drillvision::detect::{self, conic, contours, saliency, snake, subpixel, threshold, voting};
use drillvision::detect::{DetectorConfig, Method};
use drillvision::sim::{reference_case, Category};
use std::time::Instant;

fn time<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, f64) {
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(f());
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let cfg = DetectorConfig::default();
    let r = reference_case(Category::Clean, 1).expect("simulator case");
    let img = &r.image;
    println!("frame 1296x966 8-bit, Clean seed 1, {n} runs: min / median ms");
    for m in Method::ALL {
        let (lo, med) = time(if m == Method::Hough { n.min(10) } else { n }, || {
            detect::detect(img, m, &cfg).expect("detects")
        });
        println!("{:<26} {lo:8.3} {med:8.3}", m.name());
    }
    let ds = saliency::downsample(img, 4);
    let map = saliency::frequency_tuned(&ds);
    let bin = threshold::fixed(&map, 96);
    let cs = contours::find_contours(&bin);
    let big = cs.iter().max_by_key(|c| c.points.len()).expect("a contour");
    let pts = big.points_f64();
    let v = voting::vote(&pts, 0.5, 200, 1).expect("vote");
    let init = v.ellipse.scaled(4.0, [1.5, 1.5]);
    let sp = snake::SnakeParams {
        spacing_px: 3.0,
        alpha: 1.0,
        beta: 1.0,
        gamma: 1.2,
        radius: 1,
        eps_n: 3,
        max_iterations: 100,
    };
    let s = snake::evolve(img, &init, &sp);
    let e = conic::fit_ellipse_direct(&s.points).expect("fit");
    let spp = subpixel::SubpixelParams {
        spacing_px: 1.0,
        search_px: 5.0,
        window_px: 2.5,
    };
    let edges = subpixel::edge_points(img, &e, &spp);
    let stages: Vec<(&str, (f64, f64))> = vec![
        ("downsample x4", time(n, || saliency::downsample(img, 4))),
        ("saliency (FT)", time(n, || saliency::frequency_tuned(&ds))),
        (
            "  of it: reference",
            time(n, || saliency::reference_level(&ds)),
        ),
        ("threshold T_s", time(n, || threshold::fixed(&map, 96))),
        ("contours", time(n, || contours::find_contours(&bin))),
        ("voting M=200", time(n, || voting::vote(&pts, 0.5, 200, 1))),
        ("snake", time(n, || snake::evolve(img, &init, &sp))),
        (
            "snake fit",
            time(n, || conic::fit_ellipse_direct(&s.points)),
        ),
        (
            "sub-pixel edges",
            time(n, || subpixel::edge_points(img, &e, &spp)),
        ),
        (
            "robust fit",
            time(n, || {
                detect::geometric::fit_ellipse_robust(&edges, Some(e), &Default::default())
            }),
        ),
        // The tests of the real-surface passes (issue 14), which every frame pays.
        ("polarity", time(n, || subpixel::polarity(img, &e, 5.0))),
        (
            "reflection test",
            time(n, || {
                detect::reflection::beside_the_edge(img, &e, 1.0, false)
            }),
        ),
        (
            "edge width test",
            time(n, || detect::edge_model::edge_width(img, &e, 16, 6.0, 1.0)),
        ),
    ];
    for (name, (lo, med)) in stages {
        println!("  {name:<24} {lo:8.3} {med:8.3}");
    }
    println!(
        "  ({} contour points, {} snake points in {} iterations, {} edge points)",
        pts.len(),
        s.points.len(),
        s.iterations,
        edges.len()
    );
}
