"""Summarise runs.csv of measure.py: per curve, runs, never past 0.9 within 150, stalls
(40 answers or more), median answers to q(goal) > 0.9 with its 5-95 % bootstrap interval;
only the runs every curve of a comparison has (paired).

    python docs/results/stall/summarise.py runs.csv
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

import numpy as np

STALL = 40


def load(path):
    rows = defaultdict(dict)
    with open(path) as f:
        for row in csv.DictReader(f):
            first = float(row["first_0.9"]) if row["first_0.9"] else np.inf
            rows[row["curve"]][int(row["run"])] = (first, int(row["longest_stall"]))
    return rows


def interval(hits, rng, draws=2000):
    medians = np.median(rng.choice(hits, size=(draws, len(hits))), axis=1)
    return np.quantile(medians, 0.05), np.quantile(medians, 0.95)


def main(path):
    rows = load(path)
    most = max(len(v) for v in rows.values())
    rows = {k: v for k, v in rows.items() if len(v) >= most // 2}   # curves measured to the end
    common = set.intersection(*(set(v) for v in rows.values()))
    rng = np.random.default_rng(0)
    print(f"{len(common)} paired runs (run indices every curve has)")
    print(f"| curve | runs | never > 0.9 in 150 | stalls (>= {STALL}) | median to 0.9 (5-95 %) |")
    print("|---|---|---|---|---|")
    for curve, runs in rows.items():
        hits = np.array([runs[r][0] for r in sorted(common)])
        stalls = sum(runs[r][1] >= STALL for r in common)
        lo, hi = interval(hits, rng)
        print(f"| {curve} | {len(hits)} | {int(np.isinf(hits).sum())} | {stalls} | "
              f"{np.median(hits):g} ({lo:g}-{hi:g}) |")


if __name__ == "__main__":
    main(sys.argv[1])
