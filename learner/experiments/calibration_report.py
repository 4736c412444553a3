"""The calibration part of an experiment's results (:mod:`learner.calibration`): top.csv (every
run's q of the most likely task and whether it was the taught one), the calibration table of
summary.md, and the reliability diagram."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from parlance.learner import calibration
from parlance.learner.experiments.png import shrink_png
from parlance.learner.experiments.runner import ExperimentResult


def write_tops(result: ExperimentResult, path: Path) -> None:
    """Every run's q of the most likely task (series q_top) and whether that task was the
    taught one (series right, 1 or 0) after every iteration: the data behind the calibration."""
    width = max(q.shape[1] for q in result.q.values())
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["curve", "run", "series", *(f"t{t + 1}" for t in range(width))])
        for label in result.q:
            for r in range(len(result.q[label])):
                out.writerow([label, r, "q_top", *(f"{v:.4g}" for v in result.q_top[label][r])])
                out.writerow([label, r, "right", *(int(v) for v in result.right[label][r])])


def calibration_rows(result: ExperimentResult) -> list[dict]:
    """Per curve, :func:`learner.calibration.summary` after answer 10, with the curve's label."""
    return [{"curve": c.label, **calibration.summary(result.q_top[c.label], result.right[c.label])}
            for c in result.experiment.curves]


def format_precision(row: dict) -> str:
    return "–" if row["precision"] is None else f"{row['precision']:.3f}"


def calibration_markdown(rows: list[dict], runs: int, image: str | None, per_run: str | None = "top.csv") -> list[str]:
    """The calibration table (and the reliability diagram) as markdown lines; rows that name
    their ``experiment`` get a column for it."""
    lines = [f"Over {runs} runs, after answer {calibration.AFTER}: of the steps where the most likely task "
             "has q ≥ 0.9, the share where it is the taught one (precision at 0.9); the runs where a wrong "
             "task has q ≥ 0.9 at some step (confidently wrong); the runs confident on the taught task "
             "that are later confident on another (flips)" + (f". Per run: [{per_run}]({per_run})" if per_run else "."), ""]
    if image:
        lines += [f"![reliability]({image})", ""]
    named = any("experiment" in r for r in rows)
    lines += [("| experiment " if named else "") + "| curve | confident steps | precision at 0.9 | confidently wrong | flips |",
              ("|---" if named else "") + "|---|---|---|---|---|"]
    for r in rows:
        lines.append((f"| {r['experiment']} " if named else "") + f"| {r['curve']} | {r['confident_steps']} | "
                     f"{format_precision(r)} | {r['confidently_wrong_runs']}/{r['runs']} | {r['flips']}/{r['runs']} |")
    return lines + [""]


def plot_reliability(result: ExperimentResult, path: Path) -> None:
    """Reliability diagram: per bin of the top task's q, how often it was the taught one (top;
    a calibrated belief sits on the grey marks, the bin's mean q), and how many steps fell in
    the bin (bottom). After answer 10, every run's steps pooled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    edges = calibration.EDGES
    names = [f"{a:g}–{b:g}" for a, b in zip(edges[:-1], edges[1:])]
    x = np.arange(len(names))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.2, 6.4), sharex=True,
                                      gridspec_kw={"height_ratios": (2.2, 1)})
    curves = result.experiment.curves
    offsets = np.linspace(-0.3, 0.3, len(curves)) if len(curves) > 1 else [0.0]
    for curve, dx in zip(curves, offsets):
        table = calibration.reliability(result.q_top[curve.label], result.right[curve.label])
        shown = table["steps"] > 0
        line, = top.plot(x[shown] + dx, table["right"][shown], "o-", ms=4, lw=1.2, label=curve.label)
        bottom.bar(x + dx, table["steps"], width=0.6 / len(curves), color=line.get_color())
    pooled = calibration.reliability(np.concatenate([result.q_top[c.label] for c in curves]),
                                     np.concatenate([result.right[c.label] for c in curves]))
    top.plot(x, pooled["mean_q"], "_", color="0.4", ms=22, mew=2, label="mean q in the bin (calibrated)")
    top.set_ylim(-0.03, 1.03)
    top.set_ylabel("share of steps where the\nmost likely task is the taught one")
    top.set_title(f"Reliability: {result.experiment.title}", fontsize=9)
    top.legend(fontsize=7, loc="upper left", ncol=2 if len(curves) > 5 else 1)
    top.grid(alpha=0.3)
    if pooled["steps"].any():  # runs no longer than 10 answers have no steps to draw
        bottom.set_yscale("log")
    bottom.set_ylabel("steps")
    bottom.set_xticks(x, names, rotation=30, fontsize=8)
    bottom.set_xlabel(f"q of the most likely task (after answer {calibration.AFTER})")
    bottom.grid(alpha=0.3, axis="y")
    fig.text(0.99, 0.005, f"{result.runs} runs", ha="right", va="bottom", fontsize=7, color="0.4")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    shrink_png(path)
