#!/usr/bin/env python3
"""OpenCV comparison for the README: Otsu + findContours + fitEllipse on the same seeded
simulator frames as drillvision, timed in the same run.

Usage:
    cargo run --release --example detect_frames -- /tmp/frames 5
    cargo build --release --examples
    python3 scripts/opencv_detect.py /tmp/frames

Both libraries are timed the same way: each frame is decoded once and detected REPEATS times
in a row. drillvision runs through `target/release/examples/detect_repeat` (the library's
`detect::detect`, the call the CLI makes); `--drillvision target/release/drillvision` times
through the CLI instead, which decodes the frame before every detection (colder caches).

Needs numpy and opencv-python-headless (pip install numpy opencv-python-headless).
Prints a Markdown table: per category, centre RMS / max error (px) against the simulator's
truth, and per method the minimum and median detection time (ms) per frame over ROUNDS x
REPEATS runs, median over frames (the minimum approximates an idle core on a busy machine).
The rounds alternate OpenCV and the drillvision methods, so that the shared machine's busy
spells hit all of them. drillvision's times are `elapsed_ms` (detection only, decoding
excluded); OpenCV's cover threshold, contours, largest contour and fitEllipse (decoding
excluded).
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np

cv2.setNumThreads(1)  # one core, as the Rust pipeline


def opencv_detect(img):
    """Otsu threshold, external contours, largest by area, fitEllipse; returns (u, v)."""
    _, binary = cv2.threshold(img, 0, 255, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    c = max(contours, key=cv2.contourArea)
    if len(c) < 5:
        return None
    (u, v), _, _ = cv2.fitEllipse(c)
    # OpenCV's pixel (0, 0) is the centre of the top-left pixel, as in DESIGN.md.
    return u, v


def time_opencv(names, frames, repeats):
    """Per frame: (centre or None, list of times in ms)."""
    out = {}
    for n in names:
        img = cv2.imread(os.path.join(frames, n), cv2.IMREAD_GRAYSCALE)
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = opencv_detect(img)
            ts.append((time.perf_counter() - t0) * 1e3)
        out[n] = (r, ts)
    return out


def time_drillvision(exe, method, names, frames, repeats):
    """Per frame: (centre or None, list of times in ms), from the JSON lines."""
    if os.path.basename(exe).startswith("detect_repeat"):
        cmd = [exe, method, str(repeats)] + [os.path.join(frames, n) for n in names]
    else:
        paths = [os.path.join(frames, n) for n in names for _ in range(repeats)]
        cmd = [exe, "detect", "--format", "json", "--method", method] + paths
    run = subprocess.run(cmd, capture_output=True, text=True)
    per = {}
    for line in run.stdout.splitlines():
        rec = json.loads(line)
        per.setdefault(os.path.basename(rec["image"]), []).append(rec)
    out = {}
    for n in names:
        ok = [r for r in per.get(n, []) if "center_px" in r]
        out[n] = (ok[0]["center_px"] if ok else None, [r["elapsed_ms"] for r in ok])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("frames")
    ap.add_argument("--drillvision", default="target/release/examples/detect_repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3,
                    help="timing rounds, alternating OpenCV and each drillvision method, so "
                         "that a busy spell of the machine hits both; per frame the minimum "
                         "and median over all rounds")
    ap.add_argument("--methods", default="saliency-snake-subpixel,saliency-snake,least-squares")
    a = ap.parse_args()
    truth = json.load(open(os.path.join(a.frames, "truth.json")))
    names = sorted(truth)
    cats = sorted({n.rsplit("_", 1)[0] for n in names})
    methods = ["opencv"] + a.methods.split(",")
    times = {m: {n: [] for n in names} for m in methods}
    centre = {}
    for _ in range(a.rounds):
        for m in methods:
            if m == "opencv":
                res = time_opencv(names, a.frames, a.repeats)
            else:
                res = time_drillvision(a.drillvision, m, names, a.frames, a.repeats)
            for n, (c, ts) in res.items():
                centre[(m, n)] = c
                times[m][n].extend(ts)
    err = {}  # (method, cat) -> list of errors (None = failed)
    tim = {m: [] for m in methods}  # per-frame minimum
    tmed = {m: [] for m in methods}  # per-frame median
    for m in methods:
        for n in names:
            c = centre[(m, n)]
            e = None if c is None else math.hypot(c[0] - truth[n][0], c[1] - truth[n][1])
            err.setdefault((m, n.rsplit("_", 1)[0]), []).append(e)
            if times[m][n]:
                tim[m].append(min(times[m][n]))
                tmed[m].append(statistics.median(times[m][n]))
    print(f"frames: {len(names)} ({len(cats)} categories), {a.rounds} rounds x {a.repeats} repeats, "
          f"OpenCV {cv2.__version__}, load average {os.getloadavg()[0]:.1f}")
    print()
    print("| category | " + " | ".join(methods) + " |")
    print("|---|" + "---|" * len(methods))
    for cat in cats:
        cells = []
        for m in methods:
            es = err.get((m, cat), [])
            ok = [e for e in es if e is not None]
            failed = len(es) - len(ok)
            if ok:
                rms = math.sqrt(sum(e * e for e in ok) / len(ok))
                cell = f"{rms:.4f} / {max(ok):.3f}"
            else:
                cell = "-"
            if failed:
                cell += f" ({failed} failed)"
            cells.append(cell)
        print(f"| {cat} | " + " | ".join(cells) + " |")
    print()
    print("| method | min ms (median over frames) | median ms (median over frames) | ratio to OpenCV (min) |")
    print("|---|---|---|---|")
    base = statistics.median(tim["opencv"])
    for m in methods:
        lo = statistics.median(tim[m]) if tim[m] else float("nan")
        med = statistics.median(tmed[m]) if tmed[m] else float("nan")
        print(f"| {m} | {lo:.3f} | {med:.3f} | {lo / base:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
