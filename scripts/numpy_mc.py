#!/usr/bin/env python3
"""Vectorised numpy version of the vision-system error model (spec/uncertainty.md), for the
speed comparison of benches/montecarlo.rs and as an independent cross-check of the Rust
model's statistics (different random generator: the numbers agree statistically, not bit
for bit).

    python3 scripts/numpy_mc.py [data/budgets/paper.toml] [--trials N] [--seed S] [--json]

Prints the time of the sampling + model evaluation of N trials (best of 3) and u(e_x),
u(e_y), the 95 % coverage circle radius of (e_x, e_y) about the origin.
"""
import argparse
import json
import math
import sys
import time

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

import numpy as np

ORDER = [
    "detector_noise_u", "detector_noise_v", "detector_bias_u", "detector_bias_v",
    "board_pitch_rel", "calib_span_noise_u", "calib_span_noise_v", "calib_centre_noise_u",
    "calib_centre_noise_v", "calib_alpha", "board_mandril_offset", "board_mandril_x",
    "runout_x", "runout_y", "focus_z", "object_distance", "relief", "tilt_x", "tilt_y",
    "handeye_eps_x", "handeye_eps_y", "robot_eps_x", "robot_eps_y", "robot_repeatability_x",
    "robot_repeatability_y", "robot_shift_x", "robot_shift_y", "servo_move_rel", "tracker_x",
    "tracker_y",
]


def sample(rng, d, n):
    kind = d["distribution"]
    if kind == "normal":
        return d["mean"] + d["sd"] * rng.standard_normal(n)
    if kind == "rectangular":
        return d["a"] + (d["b"] - d["a"]) * rng.random(n)
    if kind == "triangular":
        return d["a"] + (d["b"] - d["a"]) * 0.5 * (rng.random(n) + rng.random(n))
    if kind == "arcsine":
        return 0.5 * (d["a"] + d["b"]) + 0.5 * (d["b"] - d["a"]) * np.sin(2 * math.pi * rng.random(n))
    if kind == "curvilinear_trapezoid":
        a_s = (d["a"] - d["d"]) + 2 * d["d"] * rng.random(n)
        b_s = (d["a"] + d["b"]) - a_s
        return a_s + (b_s - a_s) * rng.random(n)
    if kind == "student_t":
        return d["mean"] + d["scale"] * rng.standard_t(d["dof"], n)
    raise ValueError(f"unknown distribution {kind}")


def eq8(alpha, x0, y0, L):
    c, s = np.cos(alpha), np.sin(alpha)
    return (c, s, -s, c), (-(x0 * c + y0 * s), -L - (y0 * c - x0 * s))


def model(cfg, x):
    k = cfg["scale_mm_per_px"]
    z = cfg["object_distance_mm"]
    du = cfg["board_pitch_mm"] / k
    d0x, d0y = cfg["hole_offset_mm"]
    delta = x["focus_z"] + x["object_distance"] + x["relief"]
    conventional = cfg["calibration"] == "conventional"
    r2z = cfg["hole_radius_mm"] ** 2 / z
    sy, cy = np.sin(x["tilt_y"]), np.cos(x["tilt_y"])
    sx, cx = np.sin(x["tilt_x"]), np.cos(x["tilt_x"])
    kx_rel = (1 + x["board_pitch_rel"] - x["calib_span_noise_u"] / du) / (1 + delta / z)
    ky_rel = (1 + x["board_pitch_rel"] - x["calib_span_noise_v"] / du) / (1 + delta / z)

    def measure(dx, dy):
        ax = dx - delta * x["robot_eps_y"]
        ay = dy + delta * x["robot_eps_x"]
        if conventional:
            ax = ax + z * x["handeye_eps_y"]
            ay = ay - z * x["handeye_eps_x"]
        ix = ax * cy - r2z * sy * cy
        iy = ay * cx + r2z * sx * cx
        return (kx_rel * (ix + k * (x["detector_noise_u"] + x["detector_bias_u"])),
                ky_rel * (iy + k * (x["detector_noise_v"] + x["detector_bias_v"])))

    if cfg["mode"] == "non_iterative":
        qx, qy = measure(d0x, d0y)
    else:
        s, c = np.sin(x["calib_alpha"]), np.cos(x["calib_alpha"])
        mu = 1 + x["servo_move_rel"]
        dx = np.full_like(kx_rel, d0x)
        dy = np.full_like(kx_rel, d0y)
        qx = np.zeros_like(kx_rel)
        qy = np.zeros_like(kx_rel)
        for _ in range(cfg["iterations"]):
            px, py = measure(dx, dy)
            qx += px
            qy += py
            dx = dx - mu * (c * px + s * py)
            dy = dy - mu * (-s * px + c * py)
    sxs = 1 + x["board_pitch_rel"] - x["calib_span_noise_u"] / du
    sys_ = 1 + x["board_pitch_rel"] - x["calib_span_noise_v"] / du
    x0 = sxs * (cfg["array_centre_mm"][0] + k * x["calib_centre_noise_u"])
    y0 = sys_ * (cfg["array_centre_mm"][1] + k * x["calib_centre_noise_v"])
    (a00, a01, a10, a11), (t0, t1) = eq8(cfg["alpha_rad"] + x["calib_alpha"], x0, y0, cfg["mandril_offset_mm"])
    (b00, b01, b10, b11), (u0, u1) = eq8(cfg["alpha_rad"], *cfg["array_centre_mm"], cfg["mandril_offset_mm"])
    ex = a00 * qx + a01 * qy + t0 - (b00 * d0x + b01 * d0y + u0)
    ey = a10 * qx + a11 * qy + t1 - (b10 * d0x + b11 * d0y + u1)
    ex = ex - x["board_mandril_x"] + x["runout_x"] + x["robot_repeatability_x"] + x["robot_shift_x"]
    ey = ey + x["board_mandril_offset"] + x["runout_y"] + x["robot_repeatability_y"] + x["robot_shift_y"]
    return ex, ey, ex + x["tracker_x"], ey + x["tracker_y"]


def run(budget, n, seed):
    rng = np.random.default_rng(seed)
    inputs = {i["name"]: i for i in budget["input"]}
    x = {name: sample(rng, inputs[name], n) for name in ORDER}
    return model(budget["model"], x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("budget", nargs="?", default="data/budgets/paper.toml")
    ap.add_argument("--trials", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with open(a.budget, "rb") as f:
        budget = tomllib.load(f)
    best = math.inf
    for rep in range(3):
        t = time.perf_counter()
        ex, ey, vx, vy = run(budget, a.trials, a.seed + rep)
        best = min(best, time.perf_counter() - t)
    r = np.hypot(ex, ey)
    out = {
        "trials": a.trials,
        "seconds": best,
        "u_x": float(np.std(ex, ddof=1)),
        "u_y": float(np.std(ey, ddof=1)),
        "circle_radius_95": float(np.sort(r)[math.ceil(0.95 * len(r)) - 1]),
        "numpy": np.__version__,
    }
    if a.json:
        print(json.dumps(out))
    else:
        print(f"numpy {out['numpy']}: {a.trials} trials in {best:.3f} s (best of 3); "
              f"u_x = {out['u_x']:.6f} mm, u_y = {out['u_y']:.6f} mm, "
              f"95 % circle radius = {out['circle_radius_95']:.6f} mm")


if __name__ == "__main__":
    sys.exit(main())
