#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Draws the PNG plots of a twincal run or sweep directory (python3-matplotlib).

Run directory (results.json, curve.csv, line.csv, errors.csv):
  error_vs_measurements.png  hold-out position RMS against the number of measurements
  line_error.png             position error along the test line (the paper's Fig. 2 g-i)
  error_histogram.png        histogram of the final per-point position errors (Fig. 3 b)
Sweep directory (sweep.json, sweep_curve.csv):
  error_vs_measurements.png  median and interquartile band per strategy over the seeds
                             (the paper's Fig. 2 d-f)
Usage: plot_results.py DIR
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def plot_run(d):
    with open(os.path.join(d, "results.json")) as f:
        res = json.load(f)
    title = "%s (%s, %s)" % (res["scenario"]["name"], res["scenario"]["strategy"],
                             res["scenario"]["model"])
    curve = read_csv(os.path.join(d, "curve.csv"))
    n = [int(r["num_measurements"]) for r in curve]
    e = [1e3 * float(r["position_rms_m"]) for r in curve]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(n, e, marker=".")
    ax.set_xlabel("number of measurements")
    ax.set_ylabel("hold-out position RMS error (mm)")
    ax.set_yscale("log")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "error_vs_measurements.png"), dpi=120)
    plt.close(fig)

    line = os.path.join(d, "line.csv")
    if os.path.exists(line):
        rows = read_csv(line)
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot([float(r["target_x_m"]) for r in rows],
                [1e3 * float(r["position_error_m"]) for r in rows], marker=".")
        ax.set_xlabel("nominal tool x along the test line (m)")
        ax.set_ylabel("position error after calibration (mm)")
        ax.set_title(title + ": test line")
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(d, "line_error.png"), dpi=120)
        plt.close(fig)

    rows = read_csv(os.path.join(d, "errors.csv"))
    if rows:
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.hist([1e3 * float(r["position_error_m"]) for r in rows], bins=30)
        ax.set_xlabel("final position error (mm)")
        ax.set_ylabel("test points")
        ax.set_title(title + ": error histogram")
        fig.tight_layout()
        fig.savefig(os.path.join(d, "error_histogram.png"), dpi=120)
        plt.close(fig)


def quantile(v, q):
    v = sorted(v)
    if not v:
        return float("nan")
    x = q * (len(v) - 1)
    lo = int(x)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (x - lo)


def plot_sweep(d):
    with open(os.path.join(d, "sweep.json")) as f:
        sweep = json.load(f)
    rows = read_csv(os.path.join(d, "sweep_curve.csv"))
    fig, ax = plt.subplots(figsize=(6, 4))
    for strategy in sweep["strategies"]:
        by_n = {}
        for r in rows:
            if r["strategy"] == strategy:
                by_n.setdefault(int(r["num_measurements"]), []).append(
                    1e3 * float(r["position_rms_m"]))
        ns = sorted(by_n)
        if not ns:
            continue
        med = [quantile(by_n[k], 0.5) for k in ns]
        ax.plot(ns, med, label=strategy)
        ax.fill_between(ns, [quantile(by_n[k], 0.25) for k in ns],
                        [quantile(by_n[k], 0.75) for k in ns], alpha=0.2)
    ax.set_xlabel("number of measurements")
    ax.set_ylabel("hold-out position RMS error (mm)")
    ax.set_yscale("log")
    ax.set_title("%s: %d seeds (median, quartiles)" % (sweep["scenario"], len(sweep["seeds"])))
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "error_vs_measurements.png"), dpi=120)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    if os.path.exists(os.path.join(d, "sweep.json")):
        plot_sweep(d)
    elif os.path.exists(os.path.join(d, "results.json")):
        plot_run(d)
    else:
        print("%s: no results.json or sweep.json" % d, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
