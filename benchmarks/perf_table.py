#!/usr/bin/env python3
"""Turns offroad_benchmarks JSON output into the median table of docs/performance.md.

Usage:
  build/bin/offroad_benchmarks --benchmark_repetitions=7 --benchmark_report_aggregates_only=true \
      --benchmark_format=json --benchmark_out=bench.json
  benchmarks/perf_table.py bench.json > table.md

Only the median aggregate of each benchmark is shown, with its counters; the goal column comes
from GOALS below (the issues' targets), so the table says at a glance what is met.
"""
import json
import sys

# benchmark name prefix -> goal as text and as a number in nanoseconds (None: no timing goal)
GOALS = {
    "ScanInsert/vlp32c_60k": ("<= 0.2 ms", 0.2e6),
    "ScanInsert/rellis_vlp32c": ("<= 0.15 ms", 0.15e6),
    "ScanInsert/vlp32c_60k/avx2_build": ("(A/B: the AVX2 build)", None),
    "ScanInsert/vlp32c_60k/sse2_build": ("(A/B: the SSE2 build)", None),
    "RingFuse/n:1": ("(reference for n:10)", None),
    "RingFuse/n:10": ("<= 0.6 ms, <= 1.3x n:1", 0.6e6),
    "Recenter/1m": ("<= 30 us", 30e3),
    "NormalizedConvolution/512": ("<= 0.5 ms", 0.5e6),
    "Gradient/512": ("<= 0.15 ms", 0.15e6),
    "Inflate/512/r:1m/obstacles:5%": ("<= 1 ms", 1e6),
    "Inflate/512/r:3m/obstacles:5%": ("<= 1 ms", 1e6),
    "Inflate/512/r:3m/obstacles:20%": ("<= 1 ms, <= 1.3x 5%", 1e6),
    "TerrainMapper/cycle": ("<= 3 ms", 3e6),
    "AStar/movingai/Berlin_0_512": ("<= 3 ms per search", 3e6),
    "AStar/offroad": (">= 3x faster than boost_graph", None),
    "AStar/boost_graph": ("(peer)", None),
    "AStar/costmap512/full_expansion": ("<= 15 ms", 15e6),
    "AStar/costmap512/typical": ("<= 1 ms", 1e6),
    "Sampler/evaluate/1000": ("<= 0.15 ms", 0.15e6),
    "Sampler/generate/1000": ("<= 1 ms", 1e6),
    "EKF/predict+update/planar5": ("<= 1 us", 1e3),
    "EKF/replay/20": ("<= 25 us", 25e3),
    "ILQR/diffdrive/N:60/warm": ("<= 0.2 ms", 0.2e6),
    "ILQR/diffdrive/N:60/cold": ("<= 1 ms", 1e6),
    "Pipeline/cycle": ("<= 5 ms", 5e6),
}

UNIT_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


def fmt_time(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.3f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} us"
    return f"{ns:.0f} ns"


def goal_for(name):
    best = None
    for prefix, goal in GOALS.items():
        if name == prefix or name.startswith(prefix + "/") or name.startswith(prefix + "_"):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, goal)
    return best[1] if best else ("", None)


def main():
    data = json.load(open(sys.argv[1]))
    ctx = data.get("context", {})
    print(f"Machine: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, "
          f"{ctx.get('library_build_type')} Google Benchmark, run {ctx.get('date')}\n")
    print("| benchmark | goal | median CPU | median wall | met (CPU) | counters |")
    print("|---|---|---|---|---|---|")
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"]).replace("_median", "")
        ns = b["cpu_time"] * UNIT_NS[b.get("time_unit", "ns")]
        wall = b["real_time"] * UNIT_NS[b.get("time_unit", "ns")]
        goal_text, goal_ns = goal_for(name)
        met = "" if goal_ns is None else ("yes" if ns <= goal_ns else "**no**")
        skip = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads", "iterations",
                "real_time", "cpu_time", "time_unit", "aggregate_name", "aggregate_unit", "family_index",
                "per_family_instance_index", "error_occurred", "error_message"}
        counters = ", ".join(f"{k}={v:.4g}" for k, v in b.items() if k not in skip and isinstance(v, (int, float)))
        print(f"| `{name}` | {goal_text} | {fmt_time(ns)} | {fmt_time(wall)} | {met} | {counters} |")


if __name__ == "__main__":
    main()
