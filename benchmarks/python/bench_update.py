#!/usr/bin/env python3
"""TerrainMapper.update from Python beside the same call in C++, on the same 60k-point scan.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/python/bench_update.py \
        --benchmarks build/bin/offroad_benchmarks [--rounds 3] [--repetitions 5] [--cpu 1]

Both sides run TerrainMapper/cycle exactly (benchmarks/bench_mapping.cpp, run_cycle): default
TerrainMapperParams (512 x 512 at 0.2 m, n = 10), the ring filled by 10 updates first, then one
update per iteration while the sensor drives 0.3 m per scan around a 50 m circle. The scan is one
synthetic VLP-32C revolution (32 beams x 1875 azimuths = 60,000 points; ground 1.1 m below the
sensor, walls 5-60 m away), written once as a KITTI .bin that the C++ benchmark reads too
(OFFROAD_BENCH_SCAN), so both map the same bytes.

The C++ side is offroad_benchmarks' TerrainMapper/cycle/scan_file (Google Benchmark, median of
--repetitions); the Python side repeats the same run --repetitions times (a new mapper, the ring
filled, then as many timed updates as Google Benchmark ran) and takes the median. The two alternate for --rounds rounds, pinned to one core, and the script prints each
round and the medians:

    round 1: cpp_ms=2.95 python_ms=2.97 ratio=1.007
    median: cpp_ms=... python_ms=... ratio=... paired_ratio=... (goal <= 1.05)

It asserts nothing about the numbers (benchmarks report; they are not tests).
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import offroad

# VLP-32C vertical beam angles in degrees (data/lidar/README.md), as in bench_mapping.cpp.
BEAMS_DEG = [-25, -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667, -4, -3.667, -3.333,
             -3, -2.667, -2.333, -2, -1.667, -1.333, -1, -0.667, -0.333, 0, 0.333, 0.667, 1,
             1.333, 1.667, 2.333, 3.333, 4.667, 7, 10.333, 15]
AZIMUTHS = 1875
CIRCLE_RADIUS_M = 50.0
STEP_RAD = 0.3 / CIRCLE_RADIUS_M


def synthetic_vlp32c(seed=7):
    """One revolution as an (N, 4) float32 array: x, y, z, intensity (the C++ generator's scene,
    drawn with numpy's generator, so not the same points as ScanInsert/vlp32c_60k's)."""
    rng = np.random.default_rng(seed)
    az = np.repeat(2.0 * np.pi * np.arange(AZIMUTHS) / AZIMUTHS, len(BEAMS_DEG))
    el = np.tile(np.radians(BEAMS_DEG), AZIMUTHS)
    down = el < -0.01
    rng_range = np.where(down, (1.1 + 0.2 * np.sin(3.0 * az)) / np.sin(np.where(down, -el, 1.0)),
                         rng.uniform(5.0, 60.0, az.size))
    rng_range = np.minimum(rng_range, 120.0) + rng.normal(0.0, 0.02, az.size)
    points = np.empty((az.size, 4), dtype=np.float32)
    points[:, 0] = rng_range * np.cos(el) * np.cos(az)
    points[:, 1] = rng_range * np.cos(el) * np.sin(az)
    points[:, 2] = rng_range * np.sin(el)
    points[:, 3] = 10.0
    return points


def rotation(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    if axis == "z":
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def circle_poses(count):
    """The sensor poses of run_cycle: heading tangent to the circle, slight pitch and roll."""
    poses = []
    for i in range(count):
        angle = i * STEP_RAD
        pose = np.eye(4, dtype=np.float32)
        pose[:3, :3] = rotation("z", angle + math.pi / 2) @ rotation("y", 0.04) @ rotation("x", -0.03)
        pose[:3, 3] = (CIRCLE_RADIUS_M * math.cos(angle), CIRCLE_RADIUS_M * math.sin(angle), 1.2)
        poses.append(pose)
    return poses


def time_python(points, repetitions, iterations):
    """Median milliseconds per update over `repetitions` runs of run_cycle: as Google Benchmark
    does for the C++ side, each repetition starts a new mapper at the circle's start, fills its
    ring, then times `iterations` updates (the same poses, so the same work, as the C++ run)."""
    params = offroad.TerrainMapperParams()
    poses = circle_poses(params.scans + iterations)
    batch_ms = []
    for _ in range(repetitions):
        mapper = offroad.TerrainMapper(params)
        for pose in poses[:params.scans]:
            mapper.update(points, pose)
        timed = poses[params.scans:]
        start = time.perf_counter_ns()
        for pose in timed:
            mapper.update(points, pose)
        batch_ms.append((time.perf_counter_ns() - start) / 1e6 / iterations)
    return statistics.median(batch_ms)


def time_cpp(benchmarks, scan_path, repetitions):
    """(median ms per update, iterations per repetition) of TerrainMapper/cycle/scan_file."""
    env = dict(os.environ, OFFROAD_BENCH_SCAN=scan_path)
    out = subprocess.run([benchmarks, "--benchmark_filter=^TerrainMapper/cycle/scan_file$",
                          f"--benchmark_repetitions={repetitions}", "--benchmark_format=json"],
                         env=env, capture_output=True, text=True, check=True).stdout
    runs = json.loads(out)["benchmarks"]
    if any("error_message" in run for run in runs):
        sys.exit(f"bench_update: {runs[0]['error_message']}")
    median = next(run for run in runs if run.get("aggregate_name") == "median")
    iterations = next(run["iterations"] for run in runs if run.get("run_type") == "iteration")
    return median["real_time"], iterations


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--benchmarks", required=True, help="path to offroad_benchmarks")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--cpu", type=int, default=None, help="core to pin to (default: the last)")
    args = parser.parse_args()
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})  # the C++ benchmark inherits it
    points = synthetic_vlp32c()
    print(f"machine: {os.cpu_count()} cpus, pinned to cpu {cpu}; scan: {len(points)} points; "
          f"offroad {offroad.__version__}")
    cpp, python = [], []
    with tempfile.TemporaryDirectory() as tmp:
        scan_path = os.path.join(tmp, "vlp32c_60k.bin")
        points.tofile(scan_path)
        for round_index in range(1, args.rounds + 1):
            cpp_ms, iterations = time_cpp(args.benchmarks, scan_path, args.repetitions)
            python_ms = time_python(points, args.repetitions, iterations)
            cpp.append(cpp_ms)
            python.append(python_ms)
            print(f"round {round_index}: cpp_ms={cpp_ms:.3f} python_ms={python_ms:.3f} "
                  f"ratio={python_ms / cpp_ms:.3f} iterations={iterations}")
    cpp_ms, python_ms = statistics.median(cpp), statistics.median(python)
    # Rounds pair a C++ and a Python run seconds apart: the median of their ratios cancels most
    # of the drift of a shared machine between rounds.
    paired = statistics.median(p / c for p, c in zip(python, cpp))
    print(f"median: cpp_ms={cpp_ms:.3f} python_ms={python_ms:.3f} ratio={python_ms / cpp_ms:.3f} "
          f"paired_ratio={paired:.3f} (goal <= 1.05)")


if __name__ == "__main__":
    main()
