"""The reliability the robot reports, old and new, on the same stored runs (histories.py).

Each stored run's learner is rebuilt from its steps (``Learner.replay``) and asked the query
after its last answer, as this tree computes it, in variants; the old figure is the one the
loop gave at c028f2f (stored with the run). The closed loop never asks, so every variant reads
the same histories: a paired comparison on fixed data. Variants (the words' meanings of the
classes the report reads with converged EM, :meth:`TaskPosterior._report_meanings`):

* ``new``: the classes chosen by their mass given that the signals mean something (the mass
  the rates are mixed over), the most likely also restarted from the signals' own groups (the
  bisection alone), the better kept;
* ``restart``: the restart alone (the classes chosen by their joint mass, as at c028f2f);
* ``given``: the choice alone (no restart);
* ``groups10``: as ``new``, the groups then refined by 10 iterations of task-blind EM, and a
  restart stopped only within 1e-3 of the fit it started beside (slower);
* ``wide``: as ``new`` but every class read with converged EM restarted (up to 16), the
  groups' EM run to convergence, and no restart stopped early (slowest).

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/reliability/estimators.py compare DIR 0 seed0.csv
    .venv/bin/python docs/results/reliability/estimators.py summary seed0.csv
"""

import argparse
import csv
import glob
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import histories  # noqa: E402
from fresh import _rows, bootstrap_mean  # noqa: E402

TOLERANCE = 0.05
# name: (classes chosen by their mass given meaning ("given") or joint, restarted?, knobs:
# learner/posterior/batch.py's and gaussian_few.REACHED)
VARIANTS = {"new": ("given", True, {}), "restart": ("joint", True, {}), "given": ("given", False, {}),
            "groups10": ("given", True, {"GROUPS_ITER": 10, "REACHED": 1e-3}),
            "wide": ("given", True, {"RESTART_CLASSES": 16, "GROUPS_ITER": 100, "GROUPS_TOL": 1e-6,
                                     "RESTART_AGREEING": True, "REACHED": 0.0})}
QUERIES = ("report", "reliability", "mistakes")   # what TaskPosterior keeps of a query


def ask(learner, variant: str) -> tuple[float, np.ndarray]:
    """(believed error, p(mistake) per answer) as ``variant`` reads them."""
    from parlance.learner.posterior import batch, task_posterior

    tp = learner.posterior_
    for name in QUERIES:
        tp._teacher.pop(name, None)
    chosen, restarted, knobs = VARIANTS[variant]
    choose, converged = task_posterior.report_classes, batch.PluginEM.converged_meanings
    from parlance.learner.engines import gaussian_few

    home = lambda k: gaussian_few if k == "REACHED" else batch
    kept = {k: getattr(home(k), k) for k in knobs}
    if chosen == "joint":   # the classes chosen by their joint mass
        total = tp._class_masses()[0].sum()
        task_posterior.report_classes = lambda given: choose(given * total)
    if not restarted:
        batch.PluginEM.converged_meanings = lambda self, *a, restart=None, **k: converged(self, *a, **k)
    for k, v in knobs.items():
        setattr(home(k), k, v)
    try:
        return 1.0 - tp.reliability().agreement, tp.mistake_probabilities()
    finally:
        task_posterior.report_classes, batch.PluginEM.converged_meanings = choose, converged
        for k, v in kept.items():
            setattr(home(k), k, v)


def compare(args) -> None:
    fields = None
    done = {(r["rate"], r["run"]) for r in _rows(args.out)}
    paths = sorted(glob.glob(os.path.join(args.dir, f"s{args.seed}-m*-r*.npz")))
    with open(args.out, "a", newline="") as f:
        for path in paths:
            run = histories.load(path)
            key = (str(float(run["rate"])), str(int(run["run"])))
            if key in done:
                continue
            learner = histories.rebuild(run)
            mistakes, share = run["mistakes"], float(run["mistakes"].mean())
            row = {"seed": int(run["seed"]), "rate": float(run["rate"]), "run": int(run["run"]),
                   "goal": int(run["goal"]), "mistakes": int(mistakes.sum()), "mistake_share": round(share, 4),
                   "q_goal_final": round(float(run["q_goal"][-1]), 4),
                   "q_unknown_final": round(float(run["q_unknown"][-1]), 4),
                   "first_above_0.9": float(run["first_above"])}
            answers = {"old": (1.0 - float(run["agreement"]), run["mistake_probabilities"])}
            answers.update((v, ask(learner, v)) for v in VARIANTS)
            for name, (error, p) in answers.items():
                flags = p > 0.5
                row |= {f"{name}_error": round(error, 4), f"{name}_within": int(abs(error - share) <= TOLERANCE),
                        f"{name}_flags_right": round(float((flags == mistakes).mean()), 4),
                        f"{name}_flagged_true": int((flags & mistakes).sum()), f"{name}_flagged": int(flags.sum())}
            if fields is None:
                fields = list(row)
                writer = csv.DictWriter(f, fields)
                if not done:
                    writer.writeheader()
            writer.writerow(row)
            f.flush()
            print(f"rate {row['rate']} run {row['run']}: share {share:.3f} "
                  + " ".join(f"{n} {answers[n][0]:.3f}" for n in answers), flush=True)


def summary(args) -> None:
    rng = np.random.default_rng(0)
    for path in args.paths:
        rows = _rows(path)
        for rate in sorted({float(r["rate"]) for r in rows}):
            mine = [r for r in rows if float(r["rate"]) == rate]
            shown = np.array([float(r["q_unknown_final"]) <= 0.5 for r in mine])
            print(f"{path}, mistakes {rate:.0%}: {len(mine)} runs ({int(shown.sum())} where the page shows it)")
            for name in ("old", *VARIANTS):
                within = np.array([int(r[f"{name}_within"]) for r in mine], float)
                err = np.array([float(r[f"{name}_error"]) - float(r["mistake_share"]) for r in mine])
                flags = np.mean([float(r[f"{name}_flags_right"]) for r in mine])
                low, high = bootstrap_mean(within, rng)
                print(f"  {name:8s} within {TOLERANCE}: {within.mean():.2f} (5-95 % [{low:.2f}, {high:.2f}]), "
                      f"shown {within[shown].mean() if shown.any() else float('nan'):.3f}; believed - actual "
                      f"median {np.median(err):+.4f} mean {err.mean():+.4f}; flags right {flags:.3f}")
            old = np.array([int(r["old_within"]) for r in mine])
            new = np.array([int(r["new_within"]) for r in mine])
            print(f"  paired old -> new: {int((new > old).sum())} runs now within, {int((new < old).sum())} no longer; "
                  f"misses left: " + ", ".join(f"run {r['run']} (share {r['mistake_share']}, new {r['new_error']}, "
                                               f"I can't tell yet {r['q_unknown_final']})"
                                               for r in mine if not int(r["new_within"])))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("compare")
    c.add_argument("dir")
    c.add_argument("seed", type=int)
    c.add_argument("out")
    s = sub.add_parser("summary")
    s.add_argument("paths", nargs="+")
    args = p.parse_args(argv)
    compare(args) if args.command == "compare" else summary(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
