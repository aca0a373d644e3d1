#!/usr/bin/env python3
"""Compares two offroad_benchmarks JSON runs (a baseline and a change) median by median.

Usage (both binaries built in the same session, run one after the other on the same machine):
  BASE/bin/offroad_benchmarks --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
      --benchmark_format=json --benchmark_out=base.json
  NEW/bin/offroad_benchmarks  ... --benchmark_out=new.json
  benchmarks/perf_compare.py base.json new.json [--threshold 1.05]

Prints a Markdown table: the median CPU time of each benchmark in both runs, the ratio new/base,
and the coefficient of variation of each run (stddev / mean over the repetitions, when the run has
the aggregates), so a ratio can be read against the noise. Rows whose ratio exceeds the threshold
are marked; the last line counts them. Exit status 0 always: benchmarks report, they never fail a
build.
"""
import argparse
import json


def aggregates(path):
    """name -> {"median": ns, "cv": fraction or None} for every benchmark in a JSON run."""
    with open(path) as f:
        runs = json.load(f)["benchmarks"]
    unit_ns = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
    out = {}
    for run in runs:
        name = run.get("run_name", run["name"])
        kind = run.get("aggregate_name")
        entry = out.setdefault(name, {"median": None, "mean": None, "stddev": None})
        value = run["cpu_time"] * unit_ns[run.get("time_unit", "ns")]
        if kind in ("median", "mean", "stddev"):
            entry[kind] = value
        elif kind is None and entry["median"] is None:
            entry["median"] = value  # a run without repetitions: its one time
    for entry in out.values():
        mean, stddev = entry.pop("mean"), entry.pop("stddev")
        entry["cv"] = stddev / mean if mean and stddev is not None else None
    return out


def format_ns(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def format_cv(cv):
    return "" if cv is None else f"{100 * cv:.1f} %"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base")
    parser.add_argument("new")
    parser.add_argument("--threshold", type=float, default=1.05, help="ratio above which a row is marked")
    args = parser.parse_args()
    base, new = aggregates(args.base), aggregates(args.new)
    print("| benchmark | base median | new median | new / base | base cv | new cv | |")
    print("|---|---|---|---|---|---|---|")
    slower = 0
    for name in sorted(set(base) & set(new)):
        b, n = base[name], new[name]
        if b["median"] is None or n["median"] is None or b["median"] <= 0:
            continue
        ratio = n["median"] / b["median"]
        mark = "slower" if ratio > args.threshold else ""
        slower += ratio > args.threshold
        print(f"| {name} | {format_ns(b['median'])} | {format_ns(n['median'])} | {ratio:.3f} | "
              f"{format_cv(b['cv'])} | {format_cv(n['cv'])} | {mark} |")
    for name in sorted(set(base) ^ set(new)):
        print(f"| {name} | {'—' if name not in base else format_ns(base[name]['median'])} | "
              f"{'—' if name not in new else format_ns(new[name]['median'])} | | | | only in one run |")
    print(f"\n{slower} of {len(set(base) & set(new))} benchmarks slower than {args.threshold:.2f}x the base")


if __name__ == "__main__":
    main()
