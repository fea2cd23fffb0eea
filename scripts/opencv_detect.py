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
truth, and per method the minimum and median detection time (ms) over REPEATS runs per frame
(the minimum approximates an idle core on a busy machine). drillvision's times are the CLI's
`elapsed_ms` (detection only, decoding excluded); OpenCV's cover the same work: threshold,
contours, largest contour, fitEllipse (decoding excluded).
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("frames")
    ap.add_argument("--drillvision", default="target/release/examples/detect_repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default="saliency-snake-subpixel,saliency-snake,least-squares")
    a = ap.parse_args()
    truth = json.load(open(os.path.join(a.frames, "truth.json")))
    names = sorted(truth)
    cats = sorted({n.rsplit("_", 1)[0] for n in names})
    err = {}  # (method, cat) -> list of errors (None = failed)
    tim = {}  # method -> list of per-frame min times
    tmed = {}
    # OpenCV
    tim["opencv"], tmed["opencv"] = [], []
    for n in names:
        img = cv2.imread(os.path.join(a.frames, n), cv2.IMREAD_GRAYSCALE)
        ts = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            r = opencv_detect(img)
            ts.append((time.perf_counter() - t0) * 1e3)
        tim["opencv"].append(min(ts))
        tmed["opencv"].append(statistics.median(ts))
        cat = n.rsplit("_", 1)[0]
        e = None if r is None else math.hypot(r[0] - truth[n][0], r[1] - truth[n][1])
        err.setdefault(("opencv", cat), []).append(e)
    # drillvision, through its CLI, each frame repeated
    for m in a.methods.split(","):
        if os.path.basename(a.drillvision).startswith("detect_repeat"):
            paths = [os.path.join(a.frames, n) for n in names]
            cmd = [a.drillvision, m, str(a.repeats)] + paths
        else:
            paths = [os.path.join(a.frames, n) for n in names for _ in range(a.repeats)]
            cmd = [a.drillvision, "detect", "--format", "json", "--method", m] + paths
        out = subprocess.run(cmd, capture_output=True, text=True)
        lines = [json.loads(l) for l in out.stdout.splitlines()]
        per = {}
        for l in lines:
            per.setdefault(os.path.basename(l["image"]), []).append(l)
        tim[m], tmed[m] = [], []
        for n in names:
            ls = per[n]
            cat = n.rsplit("_", 1)[0]
            ok = [l for l in ls if "center_px" in l]
            if ok:
                c = ok[0]["center_px"]
                e = math.hypot(c[0] - truth[n][0], c[1] - truth[n][1])
                ts = [l["elapsed_ms"] for l in ok]
                tim[m].append(min(ts))
                tmed[m].append(statistics.median(ts))
            else:
                e = None
            err.setdefault((m, cat), []).append(e)
    methods = ["opencv"] + a.methods.split(",")
    print(f"frames: {len(names)} ({len(cats)} categories), repeats {a.repeats}, "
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
