//! Speed of the equation core and the axis fit (criterion). Numbers in README.md.

use criterion::{criterion_group, criterion_main, Criterion};
use drillvision::axis::fit_line;
use drillvision::equations::board_fit::fit_board;
use drillvision::equations::eq01_hole_in_camera_cs::hole_in_camera_cs_exact;
use drillvision::equations::{paper_calibration, BoardParameters, BoardPitch};
use drillvision::pose::{SmallPoseError, SpacePoint};
use drillvision::units::{Millimetres, MmPerPixel, Radians};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let truth = BoardParameters {
        kx: MmPerPixel(0.0216),
        ky: MmPerPixel(0.0219),
        alpha: Radians(0.02),
        x0: Millimetres(0.5),
        y0: Millimetres(-0.3),
    };
    let centres = truth.synthesize_centres(&BoardPitch::PAPER).unwrap();
    c.bench_function("paper_calibration (eqs. 9-13)", |b| {
        b.iter(|| paper_calibration(black_box(&centres), &BoardPitch::PAPER).unwrap())
    });
    c.bench_function("fit_board (least squares + covariance)", |b| {
        b.iter(|| fit_board(black_box(&centres), &BoardPitch::PAPER).unwrap())
    });
    let e = SmallPoseError::new(
        [Millimetres(0.3), Millimetres(-0.2), Millimetres(0.1)],
        [Radians(1e-3), Radians(-2e-3), Radians(5e-4)],
    );
    c.bench_function("eq. (1) exact composition", |b| {
        b.iter(|| hole_in_camera_cs_exact(black_box(&e), black_box(&e), Millimetres(200.0)))
    });
    let pts: Vec<SpacePoint> = (0..1000)
        .map(|k| {
            let t = k as f64 * 0.05;
            SpacePoint::new(
                -2377.0 + 0.47 * t,
                1393.0 + 0.88 * t + 1e-3 * (k % 7) as f64,
                971.7,
            )
        })
        .collect();
    c.bench_function("fit_line (1000 points)", |b| {
        b.iter(|| fit_line(black_box(&pts)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
