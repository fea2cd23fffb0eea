"""Type stubs of the native module ``drillvision._drillvision`` (use the package
``drillvision``: its modules re-export these names with their documented Python wrappers)."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

_Path = Union[str, "os.PathLike[str]"]
_Image = Union[NDArray[np.uint8], NDArray[np.uint16], _Path]

SOFTWARE_VERSION: str

def version() -> str:
    """The version of the Rust crates the module was built from (``drillvision.__version__``)."""

class Detection:
    """A detected hole: the fitted image ellipse (full-image pixels, no perspective correction)
    and its quality measures."""

    @property
    def center_px(self) -> tuple[float, float]:
        """Centre (u, v) of the image ellipse, px (u along the columns, v down the rows)."""
    @property
    def semi_axes_px(self) -> tuple[float, float]:
        """Semi-axes (a, b) of the ellipse, a >= b, px."""
    @property
    def angle_rad(self) -> float:
        """Angle of the major axis from +u towards +v, rad, in (-pi/2, pi/2]."""
    @property
    def rms_px(self) -> float:
        """RMS distance of the fitted (inlier) edge points from the ellipse, px."""
    @property
    def inlier_fraction(self) -> float:
        """Fraction of the fitted points that are inliers."""
    @property
    def method(self) -> str:
        """The method that produced it."""
    @property
    def covariance(self) -> Optional[list[list[float]]]:
        """Covariance of the centre, px^2, from the sub-pixel method's robust fit; None for the other methods."""
    def to_dict(self) -> dict[str, Any]:
        """The detection as a dict with the keys of the CLI's JSON line plus
        ``inlier_fraction`` and ``covariance``."""

class Calibration:
    """A calibration of the vision system (k_x, k_y, x0, y0, alpha, hand-eye, residuals,
    covariance); ``save`` / ``load`` write and read the CLI's JSON file."""

    @staticmethod
    def load(path: _Path) -> Calibration:
        """Reads and checks a calibration file (JSON, as written by the CLI or ``save``)."""
    @staticmethod
    def from_json(text: str) -> Calibration:
        """Parses and checks a calibration file's JSON text."""
    def save(self, path: _Path) -> None:
        """Writes the calibration file atomically (the CLI's format)."""
    def to_json(self) -> str:
        """The calibration file's JSON text."""
    def to_dict(self) -> dict[str, Any]:
        """The calibration file's content as a dict."""
    @property
    def method(self) -> str:
        """``least-squares`` or ``paper``."""
    @property
    def kx_mm_per_px(self) -> float:
        """k_x, mm per pixel along u."""
    @property
    def ky_mm_per_px(self) -> float:
        """k_y, mm per pixel along v."""
    @property
    def x0_mm(self) -> float:
        """x0 of eq. (9), mm."""
    @property
    def y0_mm(self) -> float:
        """y0 of eq. (9), mm."""
    @property
    def alpha_rad(self) -> float:
        """alpha of eqs. (7), (10), (11), rad."""
    @property
    def parameters(self) -> dict[str, float]:
        """The five parameters: kx, ky (mm/px), alpha (rad), x0, y0 (mm)."""
    @property
    def covariance(self) -> Optional[NDArray[np.float64]]:
        """Covariance of (kx, ky, alpha, x0, y0), 5x5 (least-squares method), else None."""
    @property
    def sigma_px(self) -> Optional[float]:
        """Standard deviation of one detected pixel coordinate, px (least squares), else None."""
    @property
    def hand_eye(self) -> NDArray[np.float64]:
        """The hand-eye T_D_T of eq. (8), 4x4, mm."""
    @property
    def centres_px(self) -> NDArray[np.float64]:
        """Detected hole centres, holes 1..9 row-major, (9, 2), px."""
    @property
    def residuals_px(self) -> NDArray[np.float64]:
        """Residuals (detected - model), (9, 2), px."""
    @property
    def residuals_mm(self) -> NDArray[np.float64]:
        """Residuals in mm at the camera TCP, (9, 2)."""
    @property
    def residual_rms_px(self) -> float:
        """RMS of the 18 pixel residuals, px."""
    @property
    def image_size(self) -> tuple[int, int]:
        """(width, height) of the calibrated images, px."""
    def pixel_to_tcp(self, points: ArrayLike) -> NDArray[np.float64]:
        """Full-image pixel(s) (2,) or (n, 2) -> the camera TCP plane, mm (eq. 3)."""
    def tcp_to_drill(self, points: ArrayLike) -> NDArray[np.float64]:
        """Camera TCP plane point(s), mm, (2,) or (n, 2) -> the drill TCP frame (eq. 8)."""

class RustModel:
    """A model written in Rust (the vision model of a budget file): runs inside the engine at
    Rust speed without the GIL; callable on (N, n) arrays like a Python model."""

    @property
    def input_count(self) -> int:
        """N, the number of inputs."""
    @property
    def output_count(self) -> int:
        """m, the number of outputs."""
    def __call__(self, x: ArrayLike) -> NDArray[np.float64]:
        """Evaluates the model on inputs of shape (N, n): returns (m, n)."""

def load_image(path: _Path) -> Union[NDArray[np.uint8], NDArray[np.uint16]]:
    """Decodes an image file into a 2-D array (uint8 for 8-bit images, uint16 otherwise)."""

def _detect(image: _Image, method: str, config_json: str, region: Optional[tuple[int, int, int, int]] = None) -> Detection: ...
def _find_hole_regions(image: _Image, config_json: str) -> list[dict[str, Any]]: ...
def _default_detector_params() -> str: ...
def _calibrate(image: _Image, board: Any, method: str, max_residual_px: float, detector_method: str, config_json: str) -> Calibration: ...
def _load_budget(path: _Path, calibration: Optional[str] = None) -> tuple[RustModel, str, list[str], list[str]]: ...
def _monte_carlo_python(model: Any, inputs_json: str, trials: int, seed: int, threads: Optional[int] = None, block: int = ...) -> NDArray[np.float64]: ...
def _monte_carlo_rust(model: RustModel, inputs_json: str, trials: int, seed: int, threads: Optional[int] = None) -> NDArray[np.float64]: ...
def _gum_framework(model: Any, inputs_json: str, p: float) -> dict[str, Any]: ...
def _adaptive(model: Any, inputs_json: str, digits: int, p: float, seed: int, threads: Optional[int] = None, max_trials: int = ...) -> tuple[NDArray[np.float64], str]: ...
def _summarise(values: NDArray[np.float64], p: float) -> str: ...
def _coverage_interval(values: NDArray[np.float64], p: float, kind: str) -> str: ...
def _coverage_region(x: NDArray[np.float64], y: NDArray[np.float64], p: float, tolerance_radius: Optional[float] = None) -> str: ...
def _validate(guf_interval: tuple[float, float], u_c: float, mc_interval: tuple[float, float], digits: int, p: float) -> str: ...
def _distribution_moments(json: str) -> tuple[float, float]: ...
def _input_moments(json: str) -> tuple[list[float], list[float]]: ...
def _budget(path: _Path, trials: Optional[int] = None, adaptive: Optional[int] = None, seed: int = 1, threads: Optional[int] = None) -> str: ...
def _read_records(path: _Path) -> tuple[str, list[dict[str, Any]]]: ...

# The equations, eqNN_<module>__<function> (re-exported as drillvision.equations.eqNN_<module>.<function>).

def eq01_hole_in_camera_cs__hole_in_camera_cs_exact(robot: ArrayLike, hole: ArrayLike, z: float) -> Any:
    """Eq. (1) exact: the hole pose in the camera CS, `T_C_H`, as a 4x4 matrix (robot error at the camera CS, hole error, object distance z in mm). Stacks of pose errors give (..., 4, 4)."""

def eq01_hole_in_camera_cs__hole_in_camera_cs_first_order(robot: ArrayLike, hole: ArrayLike, z: float) -> Any:
    """Eq. (1) as printed (first order): the 4x4 matrix of `T_C_H`."""

def eq01_hole_in_camera_cs__measured_relative_error_first_order(robot: ArrayLike, hole: ArrayLike, z: float) -> Any:
    """Eq. (1), first order: the measured relative error (x, y) of the hole in the camera CS, mm, Abbe terms included."""

def eq01_hole_in_camera_cs__measured_relative_error_exact(robot: ArrayLike, hole: ArrayLike, z: float) -> Any:
    """Eq. (1), exact: the measured relative error (x, y), mm."""

def eq01_hole_in_camera_cs__abbe_terms(robot: ArrayLike, z: float) -> Any:
    """Eq. (1): the Abbe terms (x, y) of a robot error at object distance z (the `z eps` terms), mm."""

def eq02_hole_at_camera_tcp__hole_in_camera_cs_exact(robot_at_tcp: ArrayLike, hole: ArrayLike, z: float) -> Any:
    """Eq. (2) exact: `T_C_H` with the robot error described at the camera TCP, 4x4."""

def eq02_hole_at_camera_tcp__hole_in_camera_cs_first_order(robot_at_tcp: ArrayLike, hole: ArrayLike, z: float) -> Any:
    """Eq. (2) as printed (first order), 4x4."""

def eq02_hole_at_camera_tcp__measured_relative_error_first_order(robot_at_tcp: ArrayLike, hole: ArrayLike) -> Any:
    """Eq. (2), first order: the measured relative error (x, y), mm: free of Abbe terms."""

def eq02_hole_at_camera_tcp__measured_relative_error_exact(robot_at_tcp: ArrayLike, hole: ArrayLike) -> Any:
    """Eq. (2), exact: the measured relative error (x, y), mm."""

def eq02_hole_at_camera_tcp__robot_error_at_camera_cs(robot_at_tcp: ArrayLike, z: float) -> Any:
    """Eq. (2): the robot error at the camera TCP described at the camera CS (z mm away), 4x4."""

def eq03_weak_perspective__magnification(focal: float, object_distance: float) -> float:
    """Eq. (3): the weak-perspective magnification m = f / z of focal length f at object distance z (mm)."""

def eq03_weak_perspective__project_weak_perspective(m: float, p: ArrayLike) -> Any:
    """Eq. (3): the image m * p of plane point(s) p (mm), shape (2,) or (..., 2)."""

def eq03_weak_perspective__pixel_to_tcp(kx: float, ky: float, pixel: ArrayLike, image_centre: tuple[float, float]) -> Any:
    """Eq. (3) with scales k_x, k_y (mm/px): full-image pixel(s) (u, v) -> the camera TCP plane, `(k_x (u - u_c), k_y (v - v_c))` mm, about `image_centre` (u_c, v_c)."""

def eq03_weak_perspective__pixel_offset_to_tcp(kx: float, ky: float, offset: ArrayLike) -> Any:
    """Eq. (3): pixel offset(s) from the image centre -> the camera TCP plane, mm."""

def eq03_weak_perspective__tcp_to_pixel_offset(kx: float, ky: float, p: ArrayLike) -> Any:
    """Eq. (3) inverted: camera TCP plane point(s), mm -> pixel offset(s) from the image centre."""

def eq03_weak_perspective__relief_error_bound(lateral: float, relief: float, z: float) -> float:
    """Eq. (3): the bound on the weak-perspective error of a point `lateral` mm off the axis with relief `relief` mm at object distance z (mm)."""

def eq04_camera_cs_calibration_error__estimated_tcp_exact(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (4) exact: the estimated TCP of a camera-CS calibration with error `calibration_error` at object distance z, 4x4."""

def eq04_camera_cs_calibration_error__estimated_tcp_first_order(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (4) as printed (first order), 4x4."""

def eq04_camera_cs_calibration_error__measurement_error_exact(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (4) exact: the measurement error (x, y) of a camera-CS calibration, mm."""

def eq04_camera_cs_calibration_error__measurement_error_first_order(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (4), first order: the measurement error (x, y), mm (delta plus the Abbe terms)."""

def eq04_camera_cs_calibration_error__abbe_terms(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (4): the Abbe terms (x, y) of a camera-CS calibration error, mm."""

def eq04_camera_cs_calibration_error__measurement_error_bound(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (4): a bound on the measurement error's length, mm."""

def eq05_camera_tcp_calibration_error__estimated_tcp_exact(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (5) exact: the estimated TCP of a camera-TCP calibration with error `calibration_error`, 4x4."""

def eq05_camera_tcp_calibration_error__estimated_tcp_first_order(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (5) as printed (first order), 4x4."""

def eq05_camera_tcp_calibration_error__measurement_error_exact(calibration_error: ArrayLike, z: float) -> Any:
    """Eq. (5) exact: the measurement error (x, y) of a camera-TCP calibration, mm."""

def eq05_camera_tcp_calibration_error__measurement_error_first_order(calibration_error: ArrayLike) -> Any:
    """Eq. (5), first order: the measurement error (delta_x, delta_y), mm: no Abbe term."""

def eq06_drill_to_intermediate__drill_tcp_to_intermediate_matrix(l: float) -> Any:
    """Eq. (6) as printed: `T_D_I`, the intermediate frame in the drill TCP frame, mandril offset l (mm), 4x4."""

def eq06_drill_to_intermediate__drill_tcp_to_intermediate(l: float) -> Any:
    """Eq. (6) as an exact pose, 4x4."""

def eq07_camera_tcp_to_intermediate__camera_tcp_to_intermediate_matrix(alpha: float, origin: tuple[float, float]) -> Any:
    """Eq. (7) as printed: `T_T_I`, the intermediate frame in the camera TCP frame (rotation alpha rad, origin (x0, y0) mm), 4x4."""

def eq07_camera_tcp_to_intermediate__camera_tcp_to_intermediate(alpha: float, origin: tuple[float, float]) -> Any:
    """Eq. (7) as an exact pose, 4x4."""

def eq08_hand_eye__hand_eye_matrix(alpha: float, origin: tuple[float, float], l: float) -> Any:
    """Eq. (8) as printed: the hand-eye `T_D_T = T_D_I T_T_I^-1`, 4x4."""

def eq08_hand_eye__hand_eye(alpha: float, origin: tuple[float, float], l: float) -> Any:
    """Eq. (8) as an exact pose, 4x4."""

def eq08_hand_eye__camera_tcp_point_to_drill_tcp(t_d_t: ArrayLike, p_t: ArrayLike) -> Any:
    """Eq. (8) applied: camera TCP plane point(s) (mm, (2,) or (..., 2)) -> the drill TCP frame through the 4x4 hand-eye `t_d_t` (rigid)."""

def eq09_board_origin__board_origin(centres: ArrayLike, kx: float, ky: float) -> Any:
    """Eq. (9): the board origin (x0, y0), mm, from the nine centres (px relative to the image centre, (9, 2) or (..., 9, 2)) and the scales."""

def eq10_board_angle_cos__board_angle_cos(centres: ArrayLike, kx: float, ky: float) -> Any:
    """Eq. (10): cos(alpha) from holes 5 and 6."""

def eq11_board_angle_sin__board_angle_sin(centres: ArrayLike, kx: float, ky: float) -> Any:
    """Eq. (11): sin(alpha) from holes 5 and 6."""

def eq11_board_angle_sin__board_angle(centres: ArrayLike, kx: float, ky: float) -> Any:
    """Eqs. (10)-(11): alpha, rad."""

def eq12_pair_scales__pair_scales(centres: ArrayLike, pitch_x: float, pitch_y: float, reading: str = "euclidean") -> Any:
    """Eq. (12): the per-pair scales (kx_i of the six X pairs, ky_i of the six Y pairs), mm/px, as an array (..., 2, 6); `reading` is `euclidean` (the paper method) or `u_component`."""

def eq12_pair_scales__euclidean_bias(kx: float, ky: float, alpha: float) -> tuple[float, float]:
    """Eq. (12): the relative scale errors (k_x_i / k_x - 1, k_y_i / k_y - 1) of the Euclidean reading at board rotation alpha."""

def eq13_mean_scales__mean_scales(pair_scales: ArrayLike) -> Any:
    """Eq. (13): the scales (k_x, k_y), mm/px, as the means of the pair scales ((..., 2, 6), as eq. (12) gives them)."""

def paper_calibration(centres: ArrayLike, pitch_x: float, pitch_y: float) -> dict[str, float]:
    """Eqs. (12), (13), (9), (10), (11) in that order: the paper's calibration from nine centres (px relative to the image centre, (9, 2)) as a dict `kx`, `ky`, `alpha`, `x0`, `y0`."""
