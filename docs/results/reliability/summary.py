"""Summarise runs.py's JSON lines: per file, the learnt reliability against each run's actual
mistake share, the answers to q(goal) > 0.9 and precision at 0.9, with bootstrap 5-95 % intervals
over runs.

    python docs/results/reliability/summary.py docs/results/reliability/*.jsonl
"""

import json
import sys

import numpy as np


def bootstrap(values, statistic, n=2000, seed=0):
    rng = np.random.default_rng(seed)
    values = np.asarray(values)
    samples = [statistic(values[rng.integers(len(values), size=len(values))]) for _ in range(n)]
    return np.percentile(samples, [5, 95])


def main(paths):
    for path in paths:
        rows = [json.loads(line) for line in open(path)]
        if not rows:
            continue
        err = np.array([abs(r["believed_error"] - r["mistake_share"]) for r in rows])
        within = (err <= 0.05).astype(float)
        first = np.array([r["first_above_0.9"] for r in rows])
        steps = np.array([[r["confident_right"], r["confident_steps"]] for r in rows], float)
        precision = lambda s: s[:, 0].sum() / s[:, 1].sum() if s[:, 1].sum() else np.nan
        flips = sum(1 for r in rows if r["confident_right"] < r["confident_steps"])
        print(f"{path}: {len(rows)} runs (runs {rows[0]['run']}-{rows[-1]['run']})")
        print(f"  reliability within 0.05 of the run's mistake share: {within.mean():.2f} "
              f"(5-95 % {bootstrap(within, np.mean).round(2).tolist()}); |error| median {np.median(err):.3f}, "
              f"max {err.max():.3f}; believed error mean {np.mean([r['believed_error'] for r in rows]):.3f}, "
              f"actual share mean {np.mean([r['mistake_share'] for r in rows]):.3f}")
        print(f"  answers to q(goal) > 0.9: median {np.median(first):.1f} "
              f"(5-95 % {bootstrap(first, np.median).tolist()}); never: {int(np.isinf(first).sum())}")
        print(f"  precision at 0.9 after answer 10: {precision(steps):.3f} "
              f"(5-95 % {bootstrap(steps, precision).round(3).tolist()}); runs confidently wrong at some step: {flips}")
        print(f"  mean q(goal) at the end {np.mean([r['q_final'] for r in rows]):.3f}; "
              f"flags (p > 0.5) agreeing with the true mistakes: {np.mean([r['flags_right'] for r in rows]):.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
