#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Measurements-to-accuracy and final-error tables of one `twincal sweep` directory.

Usage: scripts/accuracy_table.py SWEEP_DIR [--levels 2,1.5,1.1] [--title TITLE]

Reads SWEEP_DIR/STRATEGY/seed-K/{results.json,curve.csv} and prints Markdown:
  1. per strategy: seeds, median and worst (largest) final hold-out position RMS (mm), the
     seeds on which it beats random (paired: same seed, same twin, pool and test set), and
     the commanded poses out of the joint limits or unsafe (results.json "commanded"), and
     the median over seeds of the final position RMS along the test line (line.csv);
  2. measurements to accuracy: with e* the best (smallest) median final position RMS over
     the strategies, for each level f the median over seeds of the first number of
     measurements at which the hold-out position RMS is <= f e* (a seed that never gets
     there counts as not reached: the median is "> budget" when half or more of the seeds do
     not), and that median divided by random's.
"""
import argparse
import csv
import glob
import json
import math
import os
import statistics as st
import sys


def load(sweep):
    out = {}
    for strat_dir in sorted(glob.glob(os.path.join(sweep, "*"))):
        seeds = {}
        for run in glob.glob(os.path.join(strat_dir, "seed-*")):
            res = os.path.join(run, "results.json")
            cur = os.path.join(run, "curve.csv")
            if not (os.path.isfile(res) and os.path.isfile(cur)):
                continue
            r = json.load(open(res))
            rows = list(csv.DictReader(open(cur)))
            curve = [(int(x["num_measurements"]), float(x["position_rms_m"])) for x in rows]
            line = os.path.join(run, "line.csv")
            if os.path.isfile(line):
                e = [float(x["position_error_m"]) for x in csv.DictReader(open(line))]
                r["line_rms"] = math.sqrt(sum(v * v for v in e) / len(e)) if e else math.nan
            seeds[int(run.rsplit("seed-", 1)[1])] = (r, curve)
        if seeds:
            out[os.path.basename(strat_dir)] = seeds
    return out


def first_reach(curve, level):
    for n, e in curve:
        if e <= level:
            return n
    return math.inf


def median_reach(values):
    """Median with unreached (inf) seeds sorted last; inf when half or more are unreached."""
    v = sorted(values)
    m = len(v)
    if m == 0:
        return math.inf
    mid = v[(m - 1) // 2] if m % 2 else 0.5 * (v[m // 2 - 1] + v[m // 2])
    return mid


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep")
    ap.add_argument("--levels", default="2,1.5,1.1")
    ap.add_argument("--title", default=None)
    a = ap.parse_args()
    data = load(a.sweep)
    if not data:
        sys.exit(f"{a.sweep}: no STRATEGY/seed-K/results.json with curve.csv found")
    levels = [float(x) for x in a.levels.split(",")]
    final = {s: {k: r["final"]["position_rms"] for k, (r, _) in d.items()} for s, d in data.items()}
    med = {s: st.median(v.values()) for s, v in final.items()}
    best = min(med.values())
    budget = max(c[-1][0] for d in data.values() for _, c in d.values())
    title = a.title or os.path.basename(os.path.normpath(a.sweep))
    print(f"#### {title}\n")
    print("| strategy | seeds | median final (mm) | worst seed (mm) | beats random (paired) "
          "| commanded out of limits / unsafe | test line: median RMS (mm) |")
    print("|---|---|---|---|---|---|---|")
    rnd = final.get("random", {})
    order = sorted(data, key=lambda s: med[s])
    for s in order:
        v = final[s]
        wins = [k for k in v if k in rnd and v[k] < rnd[k]]
        paired = [k for k in v if k in rnd]
        beats = "-" if s == "random" or not paired else f"{len(wins)}/{len(paired)}"
        lim = sum(r.get("commanded", {}).get("out_of_limits", 0) for r, _ in data[s].values())
        uns = sum(r.get("commanded", {}).get("unsafe", 0) for r, _ in data[s].values())
        lines = [r["line_rms"] for r, _ in data[s].values() if "line_rms" in r]
        line = f"{1e3 * st.median(lines):.3g}" if lines else "-"
        print(f"| {s} | {len(v)} | {1e3 * med[s]:.3g} | {1e3 * max(v.values()):.3g} | {beats} "
              f"| {lim} / {uns} | {line} |")
    print(f"\nmedian measurements to reach f x e*, e* = {1e3 * best:.3g} mm (best median final; "
          f"budget {budget}); in brackets: seeds that reach it, and the ratio to random\n")
    print("| strategy | " + " | ".join(f"{f:g} e* ({1e3 * f * best:.3g} mm)" for f in levels) + " |")
    print("|---|" + "---|" * len(levels))
    reach = {s: [[first_reach(c, f * best) for _, c in data[s].values()] for f in levels]
             for s in data}
    for s in order:
        cells = []
        for i, _ in enumerate(levels):
            r = reach[s][i]
            m = median_reach(r)
            got = sum(1 for x in r if x < math.inf)
            txt = f"> {budget}" if m == math.inf else f"{m:g}"
            if s != "random" and "random" in reach:
                mr = median_reach(reach["random"][i])
                if m < math.inf and 0 < mr < math.inf:
                    txt += f" ({got}/{len(r)}; {m / mr:.2f}x)"
                else:
                    txt += f" ({got}/{len(r)})"
            else:
                txt += f" ({got}/{len(r)})"
            cells.append(txt)
        print(f"| {s} | " + " | ".join(cells) + " |")
    print()


if __name__ == "__main__":
    main()
