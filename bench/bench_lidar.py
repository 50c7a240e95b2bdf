"""prepare_frame (C++) against the same crop + uniform sample in numpy, on the same scan.

usage: /usr/bin/python3 bench/bench_lidar.py BUILD_DIR
Runs build/bench/bench_lidar (Google Benchmark, JSON) and a numpy implementation on the 20k-point
scan that bench_lidar writes, and prints both times and their ratio.
"""
import json
import os
import subprocess
import sys
import tempfile
import timeit

import numpy as np

build = sys.argv[1]
exe = os.path.join(build, "bench", "bench_lidar")
with tempfile.TemporaryDirectory() as tmp:
    scan_file = os.path.join(tmp, "scan.f32")
    out = subprocess.run([exe, "--scan-out", scan_file, "--benchmark_format=json",
                          "--benchmark_min_time=0.5"], check=True, capture_output=True, text=True)
    results = {b["name"]: b for b in json.loads(out.stdout)["benchmarks"]}
    xyz = np.fromfile(scan_file, dtype=np.float32).reshape(-1, 3)

rng = np.random.default_rng(1)
R2 = 1.3 * 1.3


def prepare(points):
    d2 = np.einsum("ij,ij->i", points, points, dtype=np.float64)
    kept = points[np.isfinite(d2) & (d2 > 0.0) & (d2 <= R2)]
    if len(kept) >= 4096:
        idx = np.sort(rng.choice(len(kept), 4096, replace=False))
        return kept[idx]
    return kept[rng.integers(0, len(kept), 4096)]


assert prepare(xyz).shape == (4096, 3)
n = 2000
numpy_us = min(timeit.repeat(lambda: prepare(xyz), number=n, repeat=3)) / n * 1e6
cpp = results["BM_PrepareFrame"]
cpp_us = cpp["real_time"] if cpp["time_unit"] == "us" else cpp["real_time"] / 1000.0
for t in (1, 2, 3):
    b = results[f"BM_LivoxDecode/type:{t}"]
    print(f"decode Livox type {t}: {b['items_per_second'] / 1e6:7.1f} M points/s "
          f"({b['x_sensor_rate']:.0f}x the MID-360's 200k points/s)")
print(f"prepare_frame, {len(xyz)} raw points ({int(cpp['cropped_points'])} within 1.3 m):")
print(f"  C++   {cpp_us:8.1f} us")
print(f"  numpy {numpy_us:8.1f} us")
print(f"  numpy / C++ = {numpy_us / cpp_us:.1f}x")
