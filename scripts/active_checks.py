"""Checks behind docs/results/active (issue 10), from the repository root with OMP_NUM_THREADS=1:

    python scripts/active_checks.py experiment NAME OUT   # parlance experiment NAME --runs 20 --out OUT, plus runs.csv
    python scripts/active_checks.py bounds                # the geometric floor on answers to q(xi*) > 0.9
    python scripts/active_checks.py wrong [FILE.json]     # any run confidently wrong after step 10?

``wrong`` reruns the ε-greedy and uncertainty runs of ``active`` and every run of
``active-reuse`` with the runner's seeds (the same runs), recording after every step the most
likely task and its mass.
"""

from __future__ import annotations

import csv
import json
import sys

import numpy as np


def experiment(name: str, out: str) -> int:
    """The experiment command, also writing every run's q(xi*) per iteration (runs.csv)."""
    from learner.experiments import report
    from server.cli import main

    original = report.write_all

    def write_all(result, folder, command, source_name):
        paths = original(result, folder, command, source_name)
        with open(folder / "runs.csv", "w", newline="") as f:
            rows = csv.writer(f)
            rows.writerow(["curve", "run", *(f"q{t + 1}" for t in range(result.experiment.iterations))])
            for label, q in result.q.items():
                for r, row in enumerate(q):
                    rows.writerow([label, r, *(f"{v:.4g}" for v in row)])
        return [*paths, folder / "runs.csv"]

    report.write_all = write_all
    sys.argv = ["parlance", "experiment", name, "--runs", "20", "--out", out, "--no-progress"]
    return main()


def distances() -> np.ndarray:
    """Shortest number of moves D[target, start] between any two states."""
    from learner.planning import GAMMA, value_iteration
    from learner.world import default_world

    value = value_iteration(default_world())  # gamma^(d - 1) / (1 - gamma) at distance d
    d = np.rint(1 + np.log(np.maximum(value * (1 - GAMMA), 1e-300)) / np.log(GAMMA))
    np.fill_diagonal(d, 0)
    return d


def bounds() -> int:
    """Per run of the experiments (seed 0): before q(xi*) can pass 0.9 every rival task must have
    been contradicted at least once, at a state where its optimal actions differ from xi*'s. The
    robot must first get there: the farthest rival's nearest such state bounds the answers."""
    from learner.experiments.runner import shared_rng
    from learner.planning import optimal_actions

    d, optimal = distances(), optimal_actions()
    starts_goals = [tuple(int(v) for v in shared_rng(0, r).integers(624, size=2)) for r in range(20)]
    apart = [d[goal, start] for start, goal in starts_goals]
    feedback, guidance = [], []
    for start, goal in starts_goals:
        differ = (optimal[goal][None] != optimal).any(axis=2)   # (rival, state)
        nearest = [d[differ[k], start].min() for k in range(624) if k != goal]
        feedback.append(max(nearest) + 1)          # the answer judges a move made in that state
        guidance.append(max(max(n, 1) for n in nearest))  # the answer names a move in the state reached
    print(f"start to goal: median {np.median(apart)} moves")
    print(f"feedback: at least {[int(v) for v in feedback]} answers, median {np.median(feedback)}")
    print(f"guidance: at least {[int(v) for v in guidance]} answers, median {np.median(guidance)}")
    return 0


def wrong(path: str | None) -> int:
    from joblib import Parallel, delayed

    from learner.experiments.runner import tasks_of
    from learner.experiments.specs import EXPERIMENTS
    from speech.source import DatabaseSource

    source = DatabaseSource.from_dir(None)
    todo = [t for t in tasks_of(EXPERIMENTS["active"], 20, 0) if "random" not in t.curves[0]]
    todo += tasks_of(EXPERIMENTS["active-reuse"], 20, 0)
    summary: dict[str, dict] = {}
    for results in Parallel(n_jobs=2)(delayed(_traced)(t, source) for t in todo):
        for label, r, steps in results:
            s = summary.setdefault(label, {"runs": 0, "runs_confidently_wrong": 0, "steps": 0, "examples": []})
            s["runs"] += 1
            s["steps"] += len(steps)
            if steps:
                s["runs_confidently_wrong"] += 1
                s["examples"].append({"run": r, "first_steps": steps[:5]})
    for label, s in summary.items():
        print(f"{label:42s} {s['runs']} runs; confidently wrong after step 10: "
              f"{s['runs_confidently_wrong']} runs, {s['steps']} steps {s['examples'][:3]}")
    if path:
        with open(path, "w") as f:
            json.dump(summary, f, indent=1, ensure_ascii=False)
    return 0


def _traced(task, source) -> list[tuple[str, int, list[int]]]:
    """One runner task, with every learner recording (most likely task, its mass) per step."""
    import learner.simulation as simulation
    from learner.agent import Learner
    from learner.experiments.runner import shared_rng, simulate

    learners = []

    class Traced(Learner):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.trace = []
            learners.append(self)

        def observe(self, *args, **kwargs):
            super().observe(*args, **kwargs)
            q = self.posterior()
            self.trace.append((int(np.argmax(q)), float(q.max())))

    simulation.Learner = Traced
    simulate(task, source)
    share = shared_rng(task.seed, task.r)            # the goals, drawn as the runner draws them
    goals = [int(share.integers(624, size=2)[1])]
    for _ in task.curves[1:]:
        goal = int(share.integers(624, size=2)[1])
        while goal == goals[0]:
            goal = int(share.integers(624))
        goals.append(goal)
    return [(label, task.r, [t + 1 for t, (top, mass) in enumerate(learner.trace)
                             if t >= 10 and top != goal and mass > 0.9])
            for label, learner, goal in zip(task.curves, learners, goals)]


if __name__ == "__main__":
    command, *rest = sys.argv[1:] or ["bounds"]
    sys.exit({"experiment": lambda: experiment(*rest), "bounds": bounds,
              "wrong": lambda: wrong(rest[0] if rest else None)}[command]())
