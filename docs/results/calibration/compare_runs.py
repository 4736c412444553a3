"""Which figures moved: every curve's runs.csv now against the same file at an older commit.

    python docs/results/calibration/compare_runs.py 0e60e30 [NAME ...] > docs/results/calibration/moved.md

Run r of a curve has the same start, goal and words at both commits (the runner's seeds), so
the comparison is paired by run: per curve, the median answers to q(ξ*) > 0.9, the mean q(ξ*)
at 100 (or the last answer) and at the end, old and new, with a bootstrap 5-95 % interval of
new minus old over the runs resampled in pairs. "moved" when that interval leaves out 0.
"""

from __future__ import annotations

import csv
import io
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[3]
RESULTS = ROOT / "docs" / "results"
NAMES = ("table1", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "active", "active-reuse")
RESAMPLES = 2000


def read_runs(text: str) -> dict[str, np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    curves: dict[str, list] = {}
    for row in rows[1:]:
        curves.setdefault(row[0], []).append([float(v) for v in row[2:] if v])
    return {label: np.array(runs) for label, runs in curves.items()}


def first_above(q: np.ndarray, level: float = 0.9) -> np.ndarray:
    """Per run, the first answer after which q > level; never: the run's length + 1 (so that
    medians and their differences stay numbers; shown as "> length")."""
    above = q > level
    return np.where(above.any(axis=1), above.argmax(axis=1) + 1.0, q.shape[1] + 1.0)


def paired(old: np.ndarray, new: np.ndarray, statistic, rng) -> tuple[float, float, float, float]:
    """(old, new, 5 %, 95 %) of statistic(new) - statistic(old) over runs resampled in pairs."""
    picks = rng.integers(len(old), size=(RESAMPLES, len(old)))
    diffs = np.array([statistic(new[p]) - statistic(old[p]) for p in picks])
    low, high = np.percentile(diffs, (5, 95))
    return statistic(old), statistic(new), float(low), float(high)


def cell(values, digits: str, never: float = np.inf) -> tuple[str, bool]:
    old, new, low, high = values
    fmt = lambda v: f"> {never - 1:g}" if v >= never else f"{v:{digits}}"
    moved = low > 0 or high < 0
    interval = f" [{low:+{digits}}, {high:+{digits}}]"
    return f"{fmt(old)} → {fmt(new)}{interval}" + (" **moved**" if moved else ""), bool(moved)


def main() -> int:
    commit = sys.argv[1] if len(sys.argv) > 1 else "0e60e30"
    names = tuple(sys.argv[2:]) or NAMES
    rng = np.random.default_rng(0)
    lines = [f"# Fresh takes against replayed ones: every curve's runs, paired by run", "",
             f"`python docs/results/calibration/compare_runs.py {' '.join((commit,) + tuple(sys.argv[2:]))}`: docs/results/NAME/runs.csv "
             f"at {commit} (replayed takes, the shipped 12 a word) against the working tree (the simulation "
             "set, no take spoken twice in a run). Old → new, and the bootstrap 5-95 % interval of new − old "
             f"over the runs resampled in pairs ({RESAMPLES} resamples); **moved** when it leaves out 0. "
             "A 20-run figure is a report, not a target.", "",
             "| experiment | curve | runs | median to q(ξ*) > 0.9 | mean q(ξ*) at 100 | mean q(ξ*) at the end |",
             "|---|---|---|---|---|---|"]
    moved = []
    for name in names:
        old_text = subprocess.run(["git", "show", f"{commit}:docs/results/{name}/runs.csv"], cwd=ROOT,
                                  capture_output=True, text=True, check=True).stdout
        old, new = read_runs(old_text), read_runs((RESULTS / name / "runs.csv").read_text())
        for label in new:
            if label not in old or old[label].shape != new[label].shape:
                lines.append(f"| {name} | {label} | {len(new[label])} | (not at {commit}) | | |")
                continue
            a, b = old[label], new[label]
            at = min(100, a.shape[1]) - 1
            median, m1 = cell(paired(a, b, lambda q: float(np.median(first_above(q))), rng), "g", a.shape[1] + 1)
            mid, m2 = cell(paired(a, b, lambda q: float(q[:, at].mean()), rng), ".2f")
            end, m3 = cell(paired(a, b, lambda q: float(q[:, -1].mean()), rng), ".2f")
            lines.append(f"| {name} | {label} | {len(b)} | {median} | {mid} | {end} |")
            if m1 or m2 or m3:
                moved.append(f"{name}: {label}")
    lines += ["", f"Moved ({len(moved)}): " + ("; ".join(moved) if moved else "none"), ""]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
