"""Issue 21's measure: paired runs of the old default (ε-greedy, no stall guard) against the
new ones, written run by run so that a stopped measurement keeps every finished run.

    python docs/results/stall/measure.py OUT.csv RUNS [TIER ...]

The teacher never says a take twice in a run (the simulation set, :func:`speech.source.simulation_source`).

A run is the runner's (:func:`learner.experiments.runner.curve_run`, seed 0): run r of every
curve shares its start, goal and words (a paired comparison), and the goal-distance curves are
those of ``parlance experiment goal-distance``. Runs go r by r over every curve of the tiers
asked for, 2 processes. Per run: q(goal) > 0.9 first (empty: never within 150), the longest
stall (answers in a row with the top task's q in (0.1, 0.9) moving less than 0.01 from the
first; a stall is 40 or more) and q(goal) after every answer.
"""

from __future__ import annotations

import csv
import sys
from dataclasses import replace

import numpy as np

from parlance.learner.experiments.runner import curve_run, limit_threads
from parlance.learner.experiments.specs import DISTANCE_SELECTIONS, EXPERIMENTS, _cfg, distance_label

SEED = 0
SPEECH = None   # the simulation set (300 distinct takes a word, issue 20); "shipped": its 12 takes
OLD, NEW = DISTANCE_SELECTIONS[0], DISTANCE_SELECTIONS[1]


def tiers() -> dict[str, list[tuple[str, object]]]:
    distance = {c.label: c.config for c in EXPERIMENTS["goal-distance"].curves}
    cases = {"feedback, 3 words": dict(words=3), "guidance": dict(frame="guidance"),
             "buttons only": dict(buttons=1.0, use_words=False)}
    pick = lambda pairs: [(distance_label(s, d), distance[distance_label(s, d)]) for s, d in pairs]
    out = {"core": pick([(OLD[0], 0), (NEW[0], 0), (OLD[0], None), (NEW[0], None), (NEW[0], 1), (NEW[0], 2)]),
           "near": pick([(OLD[0], 1), (OLD[0], 2)]),
           "cases": [(f"{case}, {s}", _cfg(150, **{**o, **options}))
                     for case, o in cases.items() for s, options in (OLD, NEW)],
           "far": [(distance_label(s, d), distance[distance_label(s, d)]) for d in (3, 4) for s, _ in (OLD, NEW)]}
    for name, options in DISTANCE_SELECTIONS[2:]:
        out[name] = [(distance_label(name, d), distance[distance_label(name, d)]) for d in (0, 1, 2, None)]
    # The targets at scale (300 runs): the new default only, every case and near goal.
    out["scale"] = (pick([(NEW[0], None), (NEW[0], 0), (NEW[0], 1), (NEW[0], 2)])
                    + [(f"{case}, {NEW[0]}", _cfg(150, **{**o, **NEW[1]})) for case, o in cases.items()])
    # The 300-run cases are the random goal's (goals near the start: 100 runs each).
    out["scale300"] = [c for c in out["scale"] if "moves away" not in c[0]]
    return out


REUSE_FIRST = "reuse, first task, ε-greedy"


def reuse_curves() -> list[tuple[str, object]]:
    """Tier ``reuse``: one first task (ε-greedy with the guard, 100 answers), then the same
    teacher's new task taught with the reused word model, by each selection (150 answers)."""
    return [(f"reuse, second task, {s}", _cfg(150, **options)) for s, options in (OLD, NEW)]


def longest_stall(q_top: np.ndarray) -> int:
    """The most answers in a row with q_top in (0.1, 0.9) all within 0.01 of the first."""
    best = 0
    for t in range(len(q_top)):
        if not 0.1 < q_top[t] < 0.9:
            continue
        n = 1
        while (t + n < len(q_top) and 0.1 < q_top[t + n] < 0.9
               and abs(q_top[t:t + n + 1].max() - q_top[t:t + n + 1].min()) < 0.01):
            n += 1
        best = max(best, n)
    return best


def row(label, r, start, goal, q_true, q_top) -> tuple:
    """One CSV row: the first answer past 0.9 (empty: never), the longest stall, q(goal)."""
    above = np.flatnonzero(q_true > 0.9)
    return (label, r, start, goal, int(above[0]) + 1 if above.size else "",
            longest_stall(q_top), " ".join(f"{v:.3g}" for v in q_true))


def one(label, config, source, r):
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        result = curve_run(config, source, SEED, r)
    return row(label, r, result.start, result.goal, result.q_true, result.q_top)


def one_reuse(source, r):
    """Run r of tier ``reuse``, as ``parlance experiment active-reuse`` runs its curves."""
    from threadpoolctl import threadpool_limits

    from parlance.learner.experiments.runner import Task, simulate_traces

    curves = reuse_curves()
    task = Task((REUSE_FIRST,) + tuple(label for label, _ in curves),
                (_cfg(100, **NEW[1]),) + tuple(config for _, config in curves), r, SEED)
    with threadpool_limits(1):
        _, traces, _ = simulate_traces(task, source)
    return [row(label, r, "", "", trace.q_true, trace.q_top) for label, trace in traces.items()]


def main(path: str, runs: int, names: list[str]) -> None:
    from joblib import Parallel, delayed

    from parlance.speech.source import simulation_source

    limit_threads()
    source = simulation_source(SPEECH, progress=False)
    curves = [c for name in names if name != "reuse" for c in tiers()[name]]
    done = set()
    try:
        with open(path) as f:
            done = {(seen["curve"], int(seen["run"])) for seen in csv.DictReader(f)}
    except FileNotFoundError:
        with open(path, "w", newline="") as f:
            csv.writer(f).writerow(["curve", "run", "start", "goal", "first_0.9", "longest_stall", "q_goal"])
    todo = []
    for r in range(runs):  # run by run over every curve: a stopped measure stays paired
        todo += [delayed(one)(label, config, source, r) for label, config in curves if (label, r) not in done]
        if "reuse" in names and (REUSE_FIRST, r) not in done:  # both second tasks reuse one first task's model
            todo.append(delayed(one_reuse)(source, r))
    with open(path, "a", newline="") as f:
        out = csv.writer(f)
        for rows in Parallel(n_jobs=2, return_as="generator")(todo):
            out.writerows(rows if isinstance(rows, list) else [rows])
            f.flush()


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3:] or ["core"])
