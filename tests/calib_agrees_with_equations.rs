//! Cross-check: the calibration module (issue 4) and the equation modules (issue 2) use the same
//! board model, hole numbering and frame conventions, so they give the same numbers.

use drillvision::calib::{file::hand_eye_matrix, least_squares, Board, CameraParameters};
use drillvision::equations::board_fit::fit_board;
use drillvision::equations::{BoardParameters, BoardPitch};
use drillvision::pose::HomogeneousMatrix;
use drillvision::units::{Millimetres, MmPerPixel, Radians};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn calibration_and_equations_agree_on_the_nominal_board(
        kx in 0.015f64..0.03, ky in 0.015f64..0.03, a in -0.2f64..0.2,
        x0 in -3.0f64..3.0, y0 in -3.0f64..3.0,
    ) {
        let board = Board::paper();
        let pitch = BoardPitch::PAPER;
        for n in 1..=9 {
            let g = pitch.hole_in_intermediate(n).unwrap();
            prop_assert!(g.distance(board.holes[n - 1]).0 < 1e-12, "hole {n}: {g:?} vs {:?}", board.holes[n - 1]);
        }
        let truth = BoardParameters {
            kx: MmPerPixel(kx), ky: MmPerPixel(ky), alpha: Radians(a), x0: Millimetres(x0), y0: Millimetres(y0),
        };
        let c = truth.synthesize_centres(&pitch).unwrap();
        let theirs = least_squares(c.as_array(), &board.holes).unwrap().params;
        let ours = fit_board(&c, &pitch).unwrap().parameters;
        prop_assert!((theirs.kx.0 - ours.kx.0).abs() < 1e-12);
        prop_assert!((theirs.ky.0 - ours.ky.0).abs() < 1e-12);
        prop_assert!((theirs.alpha.0 - ours.alpha.0).abs() < 1e-10);
        prop_assert!((theirs.x0.0 - ours.x0.0).abs() < 1e-9 && (theirs.y0.0 - ours.y0.0).abs() < 1e-9);
        // Same forward model.
        let p = CameraParameters { kx: truth.kx, ky: truth.ky, alpha: truth.alpha, x0: truth.x0, y0: truth.y0 };
        for n in 1..=9 {
            let q = p.project(board.holes[n - 1]);
            prop_assert!(q.distance(c.hole(n).unwrap()).0 < 1e-9);
        }
        // Same hand-eye T_D_T.
        let l = Millimetres(60.0);
        let m = HomogeneousMatrix::from_rows(hand_eye_matrix(&p, l));
        prop_assert!(m.max_abs_diff(&truth.hand_eye(l).matrix()) < 1e-12);
    }
}
