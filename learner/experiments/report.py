"""Writing an experiment's results: curves.csv, table.csv (Table I), a PNG plot and summary.md.

The measure is the paper's: q(xi*), the normalised likelihood of the taught task, after every
iteration; curves show its mean and standard error over runs. What a teacher waits for is
also reported: the iterations until q(xi*) first exceeds 0.5 and 0.9, median over runs. And
whether the robot is right when it says so (:mod:`learner.calibration`): precision at 0.9,
runs confidently wrong, flips, and a reliability diagram; every run's q of the most likely
task and whether it was the taught one are in top.csv.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from parlance.learner.agent import LearnerConfig
from parlance.learner.experiments.calibration_report import (calibration_markdown, calibration_rows,
                                                             plot_reliability, write_tops)
from parlance.learner.experiments.png import shrink_png
from parlance.learner.experiments.runner import ExperimentResult
from parlance.learner.experiments.specs import CLASSIFIER_LABELS
from parlance.learner.simulation import first_above

CURVE_COLUMNS = ("curve", "iteration", "mean", "sem", "n_runs")
TABLE_COLUMNS = ("classifier", "words_per_meaning", "mean", "std")
LEVELS = (0.5, 0.9)


def mean_sem(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error over runs (axis 0) of a (runs, iterations) array."""
    sem = q.std(axis=0, ddof=1) / np.sqrt(len(q)) if len(q) > 1 else np.zeros(q.shape[1])
    return q.mean(axis=0), sem


def median_first_above(q: np.ndarray, level: float) -> float:
    """Median over runs of :func:`first_above` (inf when fewer than half the runs get there)."""
    return float(np.median(first_above(q, level)))


def format_iterations(value: float, iterations: int) -> str:
    return f"> {iterations}" if math.isinf(value) else f"{value:g}"


def write_curves(result: ExperimentResult, path: Path) -> None:
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(CURVE_COLUMNS)
        for label, q in result.q.items():
            mean, sem = mean_sem(q)
            for t in range(q.shape[1]):
                out.writerow([label, t + 1, f"{mean[t]:.6g}", f"{sem[t]:.6g}", len(q)])


def write_runs(result: ExperimentResult, path: Path) -> None:
    """Every run's q(xi*) after every iteration, one row a run: the data behind every claim
    about single runs ("15 of 20 runs dip"), not only the means."""
    width = max(q.shape[1] for q in result.q.values())
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["curve", "run", *(f"q{t + 1}" for t in range(width))])
        for label, q in result.q.items():
            for r, row in enumerate(q):
                out.writerow([label, r, *(f"{v:.4g}" for v in row)])


def source_commit(root: Path | None = None) -> str:
    """The commit the results came from, and whether the learner or speech code differed from it."""
    import subprocess

    root = root or Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                                text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "learner", "speech"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return commit + (" with uncommitted changes to learner/ or speech/" if dirty else "")


def table_rows(result: ExperimentResult) -> list[tuple[str, int, float, float]]:
    """Table I: mean and std over runs of q(xi*) at the last iteration (100 in the paper)."""
    rows = []
    for curve in result.experiment.curves:
        final = result.q[curve.label][:, -1]
        rows.append((curve.config.learner.classifier, curve.config.words_per_meaning,
                     float(final.mean()), float(final.std(ddof=1)) if len(final) > 1 else 0.0))
    return rows


def write_table(result: ExperimentResult, path: Path) -> None:
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(TABLE_COLUMNS)
        for classifier, words, mean, std in table_rows(result):
            out.writerow([classifier, words, f"{mean:.4f}", f"{std:.4f}"])


def plot(result: ExperimentResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exp = result.experiment
    if exp.table:
        fig = _plot_table(plt, result)
    elif exp.by_distance:
        fig = _plot_distance(plt, result)
    else:
        panels = len(exp.panels)
        fig, axes = plt.subplots(panels, 1, figsize=(6.4, 3.6 * panels), squeeze=False, sharex=True)
        for p, ax in enumerate(axes[:, 0]):
            for curve in exp.curves:
                if curve.panel != p:
                    continue
                q = result.q[curve.label]
                mean, sem = mean_sem(q)
                x = np.arange(1, len(mean) + 1)
                line, = ax.plot(x, mean, label=curve.label, lw=1.6)
                ax.fill_between(x, mean - sem, mean + sem, color=line.get_color(), alpha=0.2, lw=0)
            if exp.half_line:
                ax.axhline(0.5, color="0.5", ls="--", lw=0.8)
            ax.set_ylim(-0.02, 1.02)
            ax.set_ylabel("q(ξ*), mean ± s.e.")
            ax.set_title(exp.panels[p] or exp.title, fontsize=10)
            ax.legend(fontsize=8, loc="lower right" if p or panels == 1 else "upper left")
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("iteration")
        if panels > 1:
            fig.suptitle(exp.title, fontsize=10)
        fig.text(0.99, 0.005, f"{result.runs} runs", ha="right", va="bottom", fontsize=7, color="0.4")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    shrink_png(path)


def _plot_table(plt, result: ExperimentResult):
    exp = result.experiment
    rows = table_rows(result)
    classifiers = list(dict.fromkeys(r[0] for r in rows))
    words = sorted({r[1] for r in rows})
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    width = 0.8 / len(classifiers)
    for k, c in enumerate(classifiers):
        ours = {w: (m, s) for cl, w, m, s in rows if cl == c}
        x = np.arange(len(words)) + (k - (len(classifiers) - 1) / 2) * width
        ax.bar(x, [ours[w][0] for w in words], width, yerr=[ours[w][1] for w in words], capsize=3,
               label=f"{CLASSIFIER_LABELS[c]} (ours)", alpha=0.85)
        ax.plot(x, [exp.table[c, w][0] for w in words], "k_", ms=14, mew=2,
                label="paper" if k == 0 else None)
    ax.axhline(0.5, color="0.5", ls="--", lw=0.8)
    ax.set_xticks(np.arange(len(words)), [f"{w} word{'s' if w > 1 else ''} per meaning" for w in words])
    n = result.experiment.iterations
    ax.set_ylabel(f"q(ξ*) after {n} iterations, mean ± std")
    ax.set_ylim(0, 1.45)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_title(exp.title, fontsize=10)
    ax.legend(fontsize=8, ncol=2, loc="upper center")
    return fig


def bootstrap_median(hits: np.ndarray, rng: np.random.Generator, draws: int = 2000) -> tuple[float, float]:
    """The 5-95 % bootstrap interval of the median of ``hits`` (inf: never got there)."""
    samples = rng.choice(hits, size=(draws, len(hits)))
    medians = np.median(samples, axis=1)
    # no interpolation: between two medians that never got there (inf) it would give nan
    return float(np.quantile(medians, 0.05, method="lower")), float(np.quantile(medians, 0.95, method="higher"))


def _plot_distance(plt, result: ExperimentResult):
    """goal-distance: the median answers to q(ξ*) > 0.9 (5-95 % bootstrap interval) against the
    goal's distance from the start, one line a selection (the curves' panel); runs that never
    get there count as never, drawn at the top when they hold the median."""
    exp = result.experiment
    n = exp.iterations
    distances = sorted({c.config.goal_distance for c in exp.curves if c.config.goal_distance is not None})
    x_of = {d: float(d) for d in distances} | {None: distances[-1] + 1.5 if distances else 0.0}
    rng = np.random.default_rng(0)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for p, name in enumerate(exp.panels):
        curves = [c for c in exp.curves if c.panel == p]
        xs, ys, lo, hi = [], [], [], []
        for c in curves:
            hits = first_above(result.q[c.label], 0.9)
            low, high = bootstrap_median(hits, rng)
            cap = lambda v: min(v, n + 5)
            xs.append(x_of[c.config.goal_distance]), ys.append(cap(float(np.median(hits))))
            lo.append(cap(low)), hi.append(cap(high))
        ys, lo, hi = np.array(ys), np.array(lo), np.array(hi)
        shift = (p - (len(exp.panels) - 1) / 2) * 0.08
        ax.errorbar(np.array(xs) + shift, ys, yerr=[ys - lo, hi - ys], marker="o", ms=4, capsize=3,
                    lw=1.2, label=name)
    ax.axhline(n, color="0.5", ls="--", lw=0.8)
    ax.set_xticks([x_of[d] for d in (*distances, None)], [*map(str, distances), "random"])
    ax.set_xlabel("the goal's distance from the start (moves)")
    ax.set_ylabel("answers to q(ξ*) > 0.9, median (5–95 %)")
    import textwrap

    ax.set_title("\n".join(textwrap.wrap(exp.title, 70)), fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.text(0.99, 0.005, f"{result.runs} runs; above the dashed line: never within {n}", ha="right",
             va="bottom", fontsize=7, color="0.4")
    return fig


def curve_rows(result: ExperimentResult) -> list[dict]:
    rows = []
    for curve in result.experiment.curves:
        q = result.q[curve.label]
        mean, sem = mean_sem(q)
        n = q.shape[1]
        at = min(100, n)
        rows.append({
            "curve": curve.label, "iterations": n, "at": at,
            "mean_at": mean[at - 1], "sem_at": sem[at - 1], "mean_end": mean[-1], "sem_end": sem[-1],
            **{f"first_{level}": median_first_above(q, level) for level in LEVELS},
            **{f"reached_{level}": int(np.isfinite(first_above(q, level)).sum()) for level in LEVELS},
            "runs": len(q), "paper": curve.paper, "cpu": result.cpu[curve.label],
        })
    return rows


def summary_markdown(result: ExperimentResult, command: str, source_name: str, image: str,
                     reliability_image: str | None = None) -> str:
    exp = result.experiment
    lines = [f"# {exp.title}", "", f"![{exp.name}]({image})", "",
             f"Command: `{command}`", "",
             f"Commit: {source_commit()}; every run's q(ξ*) per iteration: [runs.csv](runs.csv)", "",
             f"Paper (III-B): {exp.paper}", ""]
    if exp.table:
        rows = {(c, w): (m, s) for c, w, m, s in table_rows(result)}
        words = sorted({w for _, w in rows})
        lines += [f"q(ξ*) after {exp.iterations} iterations, mean (std) over {result.runs} runs; "
                  "the paper's in brackets:", "",
                  "| classifier | " + " | ".join(f"{w} word{'s' if w > 1 else ''}" for w in words) + " |",
                  "|---|" + "---|" * len(words)]
        for c in dict.fromkeys(c for c, _ in rows):
            cells = [f"{rows[c, w][0]:.2f} ({rows[c, w][1]:.2f}) [{exp.table[c, w][0]:.1f} ({exp.table[c, w][1]:.1f})]"
                     for w in words]
            lines.append(f"| {CLASSIFIER_LABELS[c]} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += [f"Per curve, over {result.runs} runs: q(ξ*) (mean ± s.e.) and the iterations until q(ξ*) "
              "first exceeds 0.5 and 0.9 (median over runs; how many runs got there):", "",
              "| curve | q at 100 | q at end | to q > 0.5 | to q > 0.9 | paper |",
              "|---|---|---|---|---|---|"]
    for r in curve_rows(result):
        lines.append(
            f"| {r['curve']} | {r['mean_at']:.2f} ± {r['sem_at']:.2f} | {r['mean_end']:.2f} ± {r['sem_end']:.2f} "
            f"(it. {r['iterations']}) | {format_iterations(r['first_0.5'], r['iterations'])} "
            f"({r['reached_0.5']}/{r['runs']}) | {format_iterations(r['first_0.9'], r['iterations'])} "
            f"({r['reached_0.9']}/{r['runs']}) | {r['paper'] or '–'} |")
    lines += measure_lines(result)
    lines += ["", "## Calibration", ""]
    lines += calibration_markdown(calibration_rows(result), result.runs, reliability_image)
    lines += ["## Configuration", "",
              f"- runs: {result.runs}, seed: {result.seed}; run r's start and goal states and the teacher's "
              "words are drawn from (seed, r) alone, so all curves share them run by run (paired "
              "comparison); a run is a function of (seed, r, configuration)",
              f"- speech: {source_name}",
              (f"- wall time: {result.wall:.0f} s on {result.jobs} worker(s); CPU time per curve below"
               if result.pooled == 1 else
               f"- wall time: its last run in {result.wall:.0f} s after the start of one pool of runs "
               f"for {result.pooled} experiments, on {result.jobs} worker(s); CPU time per curve below"), "",
              f"- learner defaults: {', '.join(f'{k}={v}' for k, v in LearnerConfig().to_dict().items())}", "",
              "| curve | iterations | words per meaning | mistakes | buttons | learner (non-default) | CPU s |",
              "|---|---|---|---|---|---|---|"]
    defaults = LearnerConfig().to_dict()
    for curve in exp.curves:
        c = curve.config
        learner = ", ".join(f"{k}={v}" for k, v in c.learner.to_dict().items()
                            if v != defaults[k]) or "defaults"
        lines.append(f"| {curve.label}{' (phase 2: frozen model reused)' if curve.phase else ''} | "
                     f"{c.iterations} | {c.words_per_meaning} | {c.mistakes:g} | {c.buttons:g} | {learner} | "
                     f"{_cpu(result, curve.label)} |")
    return "\n".join(lines) + "\n"


def measure_lines(result: ExperimentResult, by: int = 60, after: int = 10) -> list[str]:
    """For curves of other measures than q(xi*) (issue 24): q(the teacher's frame) and how
    often a wrong task was the confident top one."""
    lines = []
    for curve in result.experiment.curves:
        q = result.q[curve.label]
        if curve.measure == "frame":
            hits = first_above(q, 0.99)
            reached = np.sort(hits)[len(hits) // 2:len(hits) // 2 + 1]  # inf when most never got there
            median = float(np.median(hits)) if np.isfinite(reached).all() else math.inf
            lines.append(f"- {curve.label}: answers until > 0.99, median "
                         f"{format_iterations(median, q.shape[1])}; > 0.99 by answer "
                         f"{by} in {int((hits <= by).sum())}/{len(q)} runs")
        elif curve.measure == "wrong":
            tail = q[:, after:] >= 0.9
            lines.append(f"- {curve.label}: after answer {after}, a wrong task held q >= 0.9 at "
                         f"{int(tail.sum())} of {tail.size} steps ({tail.mean() if tail.size else 0.0:.2%}), in "
                         f"{int(tail.any(axis=1).sum())}/{len(q)} runs")
    return ["", "Other measures of the same runs:", "", *lines] if lines else []


def _cpu(result: ExperimentResult, label: str) -> str:
    reused = (result.reused or {}).get(label, 0)
    if reused == result.runs:
        return "0 (runs of an earlier experiment, same configuration and seeds)"
    return f"{result.cpu[label]:.0f}" + (f" ({reused} runs reused)" if reused else "")


def write_all(result: ExperimentResult, out: Path, command: str, source_name: str,
              reliability: Path | None = None) -> list[Path]:
    """Write every output of one experiment under ``out`` (the reliability diagram at
    ``reliability``, default out/reliability.png); returns the paths written."""
    import os

    out.mkdir(parents=True, exist_ok=True)
    name = result.experiment.name
    reliability = reliability or out / "reliability.png"
    reliability.parent.mkdir(parents=True, exist_ok=True)
    paths = [out / "curves.csv", out / f"{name}.png", out / "summary.md", out / "runs.csv",
             out / "top.csv", reliability]
    write_curves(result, paths[0])
    write_runs(result, paths[3])
    write_tops(result, paths[4])
    plot(result, paths[1])
    plot_reliability(result, reliability)
    link = Path(os.path.relpath(reliability, out)).as_posix()
    paths[2].write_text(summary_markdown(result, command, source_name, f"{name}.png", link))
    if result.experiment.table:
        paths.append(out / "table.csv")
        write_table(result, paths[-1])
    return paths
