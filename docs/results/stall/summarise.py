"""Summarise runs.csv of measure.py: per curve, runs, never past 0.9 within 150, stalls
(40 answers or more), median answers to q(goal) > 0.9 with its 5-95 % bootstrap interval;
only the runs every curve of a comparison has (paired).

    python docs/results/stall/summarise.py runs.csv [FIGURE.png]

With FIGURE.png, also the goal-distance figure of `parlance experiment goal-distance`
(learner.experiments.report.plot) for the curves of the experiment that runs.csv holds.
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

import numpy as np

STALL = 40


def load(path, q=None):
    rows = defaultdict(dict)
    with open(path) as f:
        for row in csv.DictReader(f):
            first = float(row["first_0.9"]) if row["first_0.9"] else np.inf
            rows[row["curve"]][int(row["run"])] = (first, int(row["longest_stall"]))
            if q is not None:
                q.setdefault(row["curve"], {})[int(row["run"])] = np.array(row["q_goal"].split(), float)
    return rows


def figure(path, png):
    from dataclasses import replace
    from pathlib import Path

    from parlance.learner.experiments.report import plot
    from parlance.learner.experiments.runner import ExperimentResult
    from parlance.learner.experiments.specs import EXPERIMENTS

    q = {}
    rows = load(path, q)
    most = max(len(v) for v in rows.values())
    exp = EXPERIMENTS["goal-distance"]
    curves = tuple(c for c in exp.curves if len(rows.get(c.label, ())) >= most // 2)
    common = sorted(set.intersection(*(set(rows[c.label]) for c in curves)))
    shown = sorted({c.panel for c in curves})
    curves = tuple(replace(c, panel=shown.index(c.panel)) for c in curves)
    exp = replace(exp, curves=curves, panels=tuple(exp.panels[p] for p in shown))
    result = ExperimentResult(exp, {c.label: np.stack([q[c.label][r] for r in common]) for c in curves},
                              {c.label: 0.0 for c in curves}, 0.0, len(common), 0, 2)
    plot(result, Path(png))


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
    runs = sorted(common)
    hits = {curve: np.array([rows[curve][r][0] for r in runs]) for curve in rows}
    draws = rng.integers(len(runs), size=(2000, len(runs)))   # the same runs for every curve: paired
    boot = lambda f: np.quantile([f(d) for d in draws], [0.05, 0.95])
    print()
    print("Paired comparisons (the same resampled runs for both sides; 5-95 % bootstrap):")
    old, new = "ε-greedy, no stall guard, random goal", "ε-greedy, random goal"
    if old in hits and new in hits:
        diff = lambda d: np.median(hits[new][d]) - np.median(hits[old][d])
        lo, hi = boot(diff)
        print(f"- random goal, median answers with the guard less without: {diff(np.arange(len(runs))):g} "
              f"({lo:g} to {hi:g})")
    for d in (0, 1, 2):
        near = f"ε-greedy, goal {d} moves away"
        if near in hits and new in hits:
            ratio = lambda i: np.median(hits[near][i]) / np.median(hits[new][i])
            lo, hi = boot(ratio)
            print(f"- goal {d} moves away against a random goal, with the guard, ratio of medians: "
                  f"{ratio(np.arange(len(runs))):.3f} ({lo:.3f} to {hi:.3f})")


if __name__ == "__main__":
    main(sys.argv[1])
    if len(sys.argv) > 2:
        figure(sys.argv[1], sys.argv[2])
