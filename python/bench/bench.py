"""Side-by-side benchmark of the Python package (not a test; figures go to the README).

In one run, on one machine: the actuation matrices of 10⁵ points from Python
(``emns.FieldModel.actuation_matrix``), the Rust per-point cost (``emns bench``'s
``actuation_matrix_octomag_per_point``), and ``mag_manip``'s batched call
(``computeFieldGradient5sFromCurrents`` over the same points: its only batched form that
evaluates the whole actuation, one current vector; when mag_manip is importable); and
``emns.simulate`` against ``emns simulate`` for the same run. Medians of repeats,
interleaved.

    python python/bench/bench.py [--emns target/release/emns] [--repeats 7]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

import emns

ROOT = Path(__file__).resolve().parents[2]
CAL = ROOT / "calibrations/msrl/OctoMag_Calibration.yaml"


def median_time(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def rust_per_point_us(binary: str) -> float:
    out = subprocess.run([binary, "bench", "--json"], capture_output=True, text=True, check=True)
    rows = json.loads(out.stdout)
    for r in rows:
        if r.get("name") == "actuation_matrix_octomag_per_point":
            return float(r["ns_per_iter"]) / 1e3
    raise SystemExit("emns bench --json has no actuation_matrix_octomag_per_point")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--emns", default=str(ROOT / "target/release/emns"))
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.01, 0.01, size=(100_000, 3))
    model = emns.FieldModel.from_file(CAL)
    model.actuation_matrix(pts[:1000])
    py_s = median_time(lambda: model.actuation_matrix(pts), a.repeats)
    py_us = py_s / len(pts) * 1e6
    rust_us = rust_per_point_us(a.emns)
    print(f"A(p) from Python, 10^5 points: {py_s * 1e3:.1f} ms = {py_us:.3f} µs per point")
    print(f"A(p) in Rust (emns bench): {rust_us:.3f} µs per point → Python / Rust = {py_us / rust_us:.2f}")
    try:
        from mag_manip import mag_manip as mm
    except ImportError:
        print("mag_manip not importable here: no side-by-side figure")
    else:
        f = mm.ForwardModelMPEM()
        f.setCalibrationFile(str(CAL))
        sub = np.ascontiguousarray(pts[:2000].T)
        c = np.ones(8)
        mm_s = median_time(lambda: f.computeFieldGradient5sFromCurrents(sub, c), 3)
        mm_us = mm_s / sub.shape[1] * 1e6
        print(f"mag_manip computeFieldGradient5sFromCurrents, 2 000 points: {mm_us:.1f} µs per point "
              f"→ mag_manip / emns-from-Python = {mm_us / py_us:.0f}×")
    # simulate: Python vs the command, interleaved
    args = ["simulate", "--setup", "octomag-2x3d", "--paradigm", "torque", "--duration", "30"]
    cli_t, py_t = [], []
    for _ in range(a.repeats):
        t = time.perf_counter()
        subprocess.run([a.emns, *args], capture_output=True, check=True)
        cli_t.append(time.perf_counter() - t)
        t = time.perf_counter()
        emns.simulate("octomag-2x3d", paradigm="torque", duration_s=30)
        py_t.append(time.perf_counter() - t)
    c, p = statistics.median(cli_t), statistics.median(py_t)
    print(f"simulate octomag-2x3d 30 s: CLI {c:.3f} s, Python {p:.3f} s (ticks kept as a DataFrame) → {100 * (p / c - 1):+.1f} %")


if __name__ == "__main__":
    main()
