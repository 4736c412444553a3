"""How much a 20-run figure moves with the sample of runs alone (docs/results/spread/).

    python docs/results/spread/sample_spread.py run CASE --runs N [--first R] [--seed S] [--floor F]
    python docs/results/spread/sample_spread.py analyse [--boot B]

A case is one curve of a committed experiment, run exactly as ``parlance experiment`` runs it
(:func:`learner.experiments.runner.simulate` on the curve's own configuration), so run r of
seed 0 is run r of the committed figure and runs 0-19 reproduce it:

* ``fig7-full-em-20``: Fig. 7, full EM, 20 % mistakes; the figure is the median over runs of
  the iterations to q(ξ*) > 0.9 (inf for a run that never gets there, as in the summaries).
* ``table1-gaussian-6``: Table I, Gaussian, 6 words per meaning; the figure is mean q(ξ*) at 100.
* ``fig4-gaussian``: Fig. 4, Gaussian; median iterations to q(ξ*) > 0.9.

``run`` appends runs R..R+N-1 to docs/results/spread/CASE.csv (one row a run: its iterations
to 0.9, q(ξ*) at 100 and at the end, the commit), checking every run that that checkout's
docs/results/<experiment>/runs.csv also holds against it (to its 4 significant digits). The
learner that runs is the one Python imports: point PYTHONPATH at a clean clone, or at a
checkout of an older commit to measure that learner (its rows carry its commit).
``--floor F`` runs the learner with the Gaussian prior's floor at F times the signals' centred
spread instead of its default (``learner.models.gaussian.FLOOR``); its rows carry the commit
as ``COMMIT floor=F``.
``analyse`` reads those files and prints, per case and commit, the figure over all runs (with
its bootstrap 5-95 % interval), over the disjoint 20-run blocks (runs 0-19, 20-39, ...) and over
B bootstrap samples of 20 runs drawn with replacement from all of them (seeded), and how many
of those 20-run samples meet issue 11's target, as a markdown table.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
OUT = ROOT / "docs" / "results" / "spread"
CASES = {  # case -> (experiment, curve label, figure)
    "fig7-full-em-20": ("fig7", "full EM, 20% mistakes", "median to 0.9"),
    "table1-gaussian-6": ("table1", "Gaussian, 6 words", "mean q at 100"),
    "fig4-gaussian": ("fig4", "Gaussian", "median to 0.9"),
}
TARGETS = {  # issue 11's target for the 20-run figure: (level, what meets it)
    "fig7-full-em-20": (55.5, "<="),
    "table1-gaussian-6": (0.95, ">="),
    "fig4-gaussian": (32.5 * 1.1, "<="),
}
COLUMNS = ("case", "run", "to_0.9", "q_100", "q_end", "commit")
BLOCK = 20


def _learner_root() -> Path:
    """The checkout whose learner runs (PYTHONPATH may point at a clean clone)."""
    import importlib

    return Path(importlib.import_module("parlance.learner").__file__).resolve().parents[1]


def _committed_runs(experiment: str, label: str) -> dict[int, np.ndarray]:
    """The per-run q(ξ*) of one curve committed with that learner (docs/results/<experiment>/runs.csv)."""
    path = _learner_root() / "docs" / "results" / experiment / "runs.csv"
    if not path.exists():  # before runs.csv was committed
        return {}
    with open(path, newline="") as f:
        return {int(row[1]): np.array(row[2:], dtype=float)
                for row in csv.reader(f) if row[0] == label}


def _commit() -> str:
    try:
        from parlance.learner.experiments.report import source_commit
    except ImportError:  # an older learner (docs/results/spread/sample_spread.py run on a checkout of it)
        import subprocess

        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=_learner_root(),
                              capture_output=True, text=True, check=True).stdout.strip()
    return source_commit(_learner_root())


def run_case(case: str, runs: int, first: int, seed: int, floor: float | None = None) -> int:
    """Run ``runs`` runs of ``case`` (one process, one BLAS thread) and append them to its csv."""
    from parlance.learner.experiments.runner import Task, limit_threads, simulate
    from parlance.learner.experiments.specs import get_experiment
    from parlance.learner.simulation import first_above
    from parlance.speech.source import DatabaseSource

    limit_threads()
    experiment, label, _ = CASES[case]
    curve = next(c for c in get_experiment(experiment).curves if c.label == label)
    committed = _committed_runs(experiment, label) if seed == 0 and floor is None else {}
    source, commit = DatabaseSource.from_dir(None, replay=True), _commit()
    if floor is not None:
        from parlance.learner.models import gaussian

        gaussian.FLOOR, commit = floor, f"{commit} floor={floor:g}"
    path = OUT / f"{case}.csv"
    done = {int(r["run"]) for r in _read(path) if r["commit"] == commit} if path.exists() else set()
    if done & set(range(first, first + runs)):
        print(f"{path} already holds some of runs {first}-{first + runs - 1} of {commit}", file=sys.stderr)
        return 2
    OUT.mkdir(parents=True, exist_ok=True)
    new = not path.exists()
    worst, clock = 0.0, time.process_time()
    with open(path, "a", newline="") as f:
        out = csv.writer(f)
        if new:
            out.writerow(COLUMNS)
        for r in range(first, first + runs):
            _, curves, _ = simulate(Task((label,), (curve.config,), r, seed), source)
            q = curves[label]
            if r in committed:  # the committed figure's run: the same run, to 4 digits
                diff = np.abs(np.array([float(f"{v:.4g}") for v in q]) - committed[r])
                worst = max(worst, float(diff.max()))
            out.writerow([case, r, f"{first_above(q, 0.9):g}", f"{q[min(99, len(q) - 1)]:.4g}",
                          f"{q[-1]:.4g}", commit])
            f.flush()
    print(f"{case}: runs {first}-{first + runs - 1} in {time.process_time() - clock:.0f} CPU s "
          f"(commit {commit}); runs also in the committed runs.csv: "
          f"{len(committed.keys() & set(range(first, first + runs)))}, largest difference {worst:g}")
    return 0


def _read(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def figure(kind: str, to_09: np.ndarray, q_100: np.ndarray) -> np.ndarray:
    """The reported figure of each sample (rows: samples, columns: runs)."""
    return np.median(to_09, axis=-1) if kind == "median to 0.9" else q_100.mean(axis=-1)


def spread(kind: str, to_09: np.ndarray, q_100: np.ndarray, boot: int, rng) -> dict:
    """The figure over all runs, over the disjoint 20-run blocks and over bootstrap samples of 20."""
    blocks = len(to_09) // BLOCK
    block = figure(kind, to_09[: blocks * BLOCK].reshape(blocks, BLOCK),
                   q_100[: blocks * BLOCK].reshape(blocks, BLOCK))
    pick = rng.integers(len(to_09), size=(boot, BLOCK))
    sample = figure(kind, to_09[pick], q_100[pick])
    every = rng.integers(len(to_09), size=(boot, len(to_09)))  # the all-runs figure's own spread
    return {"all": float(figure(kind, to_09, q_100)), "blocks": block,
            "all_ci": np.percentile(figure(kind, to_09[every], q_100[every]), [5, 95]),
            "boot": np.percentile(sample, [5, 50, 95]), "sample": sample}


def analyse(boot: int) -> int:
    """Per case and commit: the figure over all runs, the 20-run blocks and the bootstrap."""
    rng = np.random.default_rng(0)
    print("| case | commit | runs | figure | all runs (bootstrap 5-95 %) | first five 20-run blocks | all blocks min-max | "
          "bootstrap of 20 runs: 5 % / 50 % / 95 % | samples of 20 meeting the target |")
    print("|---|---|---|---|---|---|---|---|---|")
    notes = []
    for case, (_, _, kind) in CASES.items():
        path = OUT / f"{case}.csv"
        rows = _read(path) if path.exists() else []
        for commit in dict.fromkeys(r["commit"] for r in rows):
            mine = sorted((r for r in rows if r["commit"] == commit), key=lambda r: int(r["run"]))
            to_09 = np.array([float(r["to_0.9"]) for r in mine])
            q_100 = np.array([float(r["q_100"]) for r in mine])
            s = spread(kind, to_09, q_100, boot, rng)
            level, better = TARGETS[case]
            meets = (s["sample"] <= level if better == "<=" else s["sample"] >= level).mean()
            fmt = (lambda v: f"{v:.3f}") if kind.startswith("mean") else (lambda v: f"{v:g}")
            print(f"| {case} | {commit} | {len(mine)} | {kind} | {fmt(s['all'])} "
                  f"({fmt(s['all_ci'][0])}-{fmt(s['all_ci'][1])}) | "
                  f"{', '.join(fmt(v) for v in s['blocks'][:5])} | "
                  f"{fmt(s['blocks'].min())}-{fmt(s['blocks'].max())} ({len(s['blocks'])}) | "
                  f"{' / '.join(fmt(v) for v in s['boot'])} | {meets:.2%} ({better} {level:g}) |")
            notes.append(f"{case} {commit}: runs never above 0.9 {int(np.isinf(to_09).sum())}/{len(mine)}, "
                         f"q(100) < 0.5 {int((q_100 < 0.5).sum())}/{len(mine)}, "
                         f"mean q(100) {q_100.mean():.3f} (std {q_100.std(ddof=1):.3f})")
    print()
    print("\n".join(notes))
    print(f"(bootstrap: {boot} samples of {BLOCK} runs drawn with replacement, numpy default_rng(0), "
          f"in the order of the rows)")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("case", choices=CASES)
    r.add_argument("--runs", type=int, required=True)
    r.add_argument("--first", type=int, default=0)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--floor", type=float, default=None, help="the prior's floor, times the centred spread")
    a = sub.add_parser("analyse")
    a.add_argument("--boot", type=int, default=10000)
    args = p.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if args.command == "run":
        return run_case(args.case, args.runs, args.first, args.seed, args.floor)
    return analyse(args.boot)


if __name__ == "__main__":
    sys.exit(main())
