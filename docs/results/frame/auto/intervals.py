"""Issue 24's experiment targets with bootstrap 5-95 % intervals (runs resampled, 2,000 times,
seed 0), from a `parlance experiment frame` runs.csv; nothing is rerun.

    python docs/results/frame/auto/intervals.py docs/results/frame/auto/runs.csv

The known and inferred curves of a run share its start, goal and words, so a resample takes
the same runs for both (the ratio's interval is paired).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from frame_checks import FRAMES, first_above, first_at_least, read_runs  # noqa: E402

B = 2000


def interval(stat, n: int, rng) -> tuple[float, float]:
    values = np.array([stat(rng.integers(0, n, n)) for _ in range(B)])
    return tuple(np.percentile(values[np.isfinite(values)], [5, 95]))


def main(path: str) -> None:
    runs, rng = read_runs(Path(path)), np.random.default_rng(0)
    for frame in FRAMES:
        qf = runs[f"{frame}, frame inferred: q({frame})"]
        n = len(qf)
        by60 = first_at_least(qf, 0.99) <= 60
        lo, hi = interval(lambda i: by60[i].mean(), n, rng)
        print(f"{frame}: q(true frame) >= 0.99 by answer 60: {by60.sum()}/{n} = {by60.mean():.1%} "
              f"(5-95 %: {lo:.1%}-{hi:.1%}; target >= 95 %)")
        known = first_above(runs[f"{frame}, frame known: q(ξ*)"], 0.9)
        inferred = first_above(runs[f"{frame}, frame inferred: q(ξ*)"], 0.9)
        ratio = lambda i: np.median(inferred[i]) / np.median(known[i])  # noqa: E731
        lo, hi = interval(ratio, n, rng)
        print(f"{frame}: median answers to q(ξ*) > 0.9, inferred {np.median(inferred):g} / known "
              f"{np.median(known):g} = x{ratio(np.arange(n)):.2f} (5-95 %: x{lo:.2f}-x{hi:.2f}; "
              f"target <= 1.25); never: inferred {np.isinf(inferred).sum()}, known {np.isinf(known).sum()}")
        for how in ("known", "inferred"):
            wrong = runs[f"{frame}, frame {how}: q(wrong top task)"][:, 10:] >= 0.9
            lo, hi = interval(lambda i: wrong[i].mean(), n, rng)
            print(f"{frame}, frame {how}: after answer 10 a wrong task at q >= 0.9 at {wrong.sum()}/"
                  f"{wrong.size} steps = {wrong.mean():.2%} (5-95 %: {lo:.2%}-{hi:.2%}; target <= 1 % "
                  f"inferred), in {wrong.any(axis=1).sum()} runs")


if __name__ == "__main__":
    main(sys.argv[1])
