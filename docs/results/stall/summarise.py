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


def rate_interval(k: int, n: int, rng, draws=2000) -> tuple[float, float]:
    """5-95 % bootstrap of a share k/n; with k = 0 the upper end is the rule of three's 3/n."""
    if k == 0:
        return 0.0, 3.0 / n
    shares = rng.binomial(n, k / n, size=draws) / n
    return float(np.quantile(shares, 0.05)), float(np.quantile(shares, 0.95))


NO_GUARD = ", no stall guard"


def main(path):
    rows = load(path)
    rng = np.random.default_rng(0)
    print(f"Every curve, all its runs ({path})")
    print(f"| curve | runs | never > 0.9 in 150 (5-95 %) | stalls (>= {STALL}) | median to 0.9 (5-95 %) |")
    print("|---|---|---|---|---|")
    for curve, runs in rows.items():
        hits = np.array([runs[r][0] for r in sorted(runs)])
        never = int(np.isinf(hits).sum())
        stalls = sum(runs[r][1] >= STALL for r in runs)
        lo, hi = interval(hits, rng)
        nlo, nhi = rate_interval(never, len(hits), rng)
        print(f"| {curve} | {len(hits)} | {never} ({100 * nlo:.2g}-{100 * nhi:.2g} %) | {stalls} | "
              f"{np.median(hits):g} ({lo:g}-{hi:g}) |")
    guarded = [c for c in rows if NO_GUARD not in c and not c.startswith("reuse, first")]
    print(f"\nWith the guard (every curve but the no-guard ones and reuse's first task): "
          f"{sum(len(rows[c]) for c in guarded)} runs, "
          f"{sum(rows[c][r][1] >= STALL for c in guarded for r in rows[c])} stalls, "
          f"{sum(np.isinf(rows[c][r][0]) for c in guarded for r in rows[c])} never past 0.9 within 150.")

    print("\nPaired comparisons (the runs both sides have; the same resampled runs for both; 5-95 % bootstrap):")

    def paired(a, b, what, f, fmt):
        common = sorted(set(rows[a]) & set(rows[b]))
        ha, hb = (np.array([rows[c][r][0] for r in common]) for c in (a, b))
        draws = rng.integers(len(common), size=(2000, len(common)))
        lo, hi = np.quantile([f(ha[d], hb[d]) for d in draws], [0.05, 0.95])
        print(f"- {what} ({len(common)} runs): {fmt(f(ha, hb))} ({fmt(lo)} to {fmt(hi)})")

    for old in [c for c in rows if NO_GUARD in c]:
        new = old.replace(NO_GUARD, "")
        if new in rows:
            paired(new, old, f"{new}: median answers with the guard less without",
                   lambda a, b: np.median(a) - np.median(b), lambda v: f"{v:g}")
    base = "ε-greedy, random goal"
    for d in (0, 1, 2):
        near = f"ε-greedy, goal {d} moves away"
        if near in rows and base in rows:
            paired(near, base, f"goal {d} moves away against a random goal, with the guard, ratio of medians",
                   lambda a, b: np.median(a) / np.median(b), lambda v: f"{v:.3f}")


if __name__ == "__main__":
    main(sys.argv[1])
    if len(sys.argv) > 2:
        figure(sys.argv[1], sys.argv[2])
