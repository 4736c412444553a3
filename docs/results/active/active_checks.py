"""Checks behind docs/results/active (issue 10), from the repository root with OMP_NUM_THREADS=1:

    python docs/results/active/active_checks.py experiment NAME OUT   # parlance experiment NAME --runs 20 --out OUT, plus runs.csv
    python docs/results/active/active_checks.py bounds                # the geometric floor on answers to q(xi*) > 0.9
    python docs/results/active/active_checks.py wrong [FILE.json]     # any run confidently wrong after step 10?
    python docs/results/active/active_checks.py compare CASE RUNS [FILE.json] [VARIANT ...]
                                                          # strategy variants on the runner's seeds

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
    from parlance.learner.experiments import report
    from parlance.server.cli.main import main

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
    from parlance.learner.planning import GAMMA, value_iteration
    from parlance.learner.world import default_world

    value = value_iteration(default_world())  # gamma^(d - 1) / (1 - gamma) at distance d
    d = np.rint(1 + np.log(np.maximum(value * (1 - GAMMA), 1e-300)) / np.log(GAMMA))
    np.fill_diagonal(d, 0)
    return d


def bounds() -> int:
    """Per run of the experiments (seed 0): before q(xi*) can pass 0.9 every rival task must have
    been contradicted at least once, at a state where its optimal actions differ from xi*'s. The
    robot must first get there: the farthest rival's nearest such state bounds the answers."""
    from parlance.learner.experiments.runner import shared_rng
    from parlance.learner.planning import optimal_actions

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

    from parlance.learner.experiments.runner import tasks_of
    from parlance.learner.experiments.specs import EXPERIMENTS
    from parlance.speech.source import DatabaseSource

    source = DatabaseSource.from_dir(None, replay=True)
    todo = [t for t in tasks_of(EXPERIMENTS["active"], 20, 0) if "random" not in t.curves[0]]
    todo += tasks_of(EXPERIMENTS["active-reuse"], 20, 0)
    summary: dict[str, dict] = {}
    for results in Parallel(n_jobs=1)(delayed(_traced)(t, source) for t in todo):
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
    import parlance.learner.simulation as simulation
    from parlance.learner.agent import Learner
    from parlance.learner.experiments.runner import shared_rng, simulate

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


# -- compare: the variants behind the choices in docs/design.md ("Active teaching") ----------------

CASES = {"buttons": dict(buttons=1.0, use_words=False), "feedback": {}, "guidance": dict(frame="guidance"),
         "six": dict(words=6)}


def _variants() -> dict:
    """Action-selection variants, each a strategy as in learner.selection (the oracle reads the
    taught goal from ``_TAUGHT``, set per run)."""
    from parlance.learner import active, selection
    from parlance.learner.world import default_world

    nxt = default_world().next_state

    def pick(values, rng):
        return int(rng.choice(np.flatnonzero(values >= values.max() - selection.TIE * abs(values.max()))))

    def planned(belief_of="readable", progress="vote", reading="agreement", random_moves="unreadable",
                information=1.0, weight=active.PROGRESS):
        def strategy(posterior, optimal, state, rng, epsilon=0.1, belief=None):
            tp = belief
            share = {"unreadable": active.unreadable_share(tp), "always": 1.0, "never": 0.0}[random_moves]
            if rng.random() < epsilon * share:
                return int(rng.integers(4))
            if posterior.max() > selection.CONFIDENT:
                return selection.greedy(posterior, optimal, state, rng)
            w = active.readable_belief(posterior, tp) if belief_of == "readable" else posterior / posterior.sum()
            table = active.questions(tp.optimal, tp.frame, tp.alpha)
            M = tp.n_meanings
            read = (active.answer_reading(tp, w) if reading == "agreement"
                    else np.broadcast_to(np.eye(M), (tp.n_hypotheses, M, M)))
            info = table.information(w, read)
            info = info[nxt] if info.ndim == 1 else info
            if progress == "vote" or (progress == "drawn" and not tp.n_learnt):
                towards = table.progress(w)
            elif progress == "drawn" and tp.n_learnt:   # with words: one of the most likely tasks, drawn
                towards = optimal[rng.choice(selection.most_likely_goals(w))].astype(float)
            elif progress == "moving":     # the vote, only for moves that go somewhere
                towards = table.progress(w) * (nxt != np.arange(len(nxt))[:, None])
            else:                      # the most likely tasks' policy, ties shared
                top = w >= w.max() * (1 - 1e-9)
                towards = table.progress(top / top.sum())
            return pick(information * active.plan_information(info, nxt)[state] + weight * towards[state], rng)
        return strategy

    def one_step(depth):
        """Expected entropy of the belief after ``depth`` answers from here (buttons' channel)."""
        hit, miss = 0.82, 0.18   # p(the button says correct | the move is optimal / is not)

        def entropy(w):
            w = w[w > 0]
            return float(-(w * np.log2(w)).sum())

        def after(w, optimal, s, d):
            out = np.empty(4)
            for a in range(4):
                p_correct = miss + (hit - miss) * optimal[:, s, a]
                out[a] = 0.0
                for like in (p_correct, 1 - p_correct):
                    joint = w * like
                    z = joint.sum()
                    out[a] += z * (entropy(joint / z) if d == 1 else after(joint / z, optimal, int(nxt[s, a]), d - 1).min())
            return out

        def strategy(posterior, optimal, state, rng, epsilon=0.1, belief=None):
            if rng.random() < epsilon * active.unreadable_share(belief):
                return int(rng.integers(4))
            if posterior.max() > selection.CONFIDENT:
                return selection.greedy(posterior, optimal, state, rng)
            return pick(-after(posterior / posterior.sum(), optimal, state, depth), rng)
        return strategy

    def oracle(posterior, optimal, state, rng, epsilon=0.1, belief=None):
        return int(rng.choice(np.flatnonzero(optimal[_TAUGHT[0], state])))

    return {
        "egreedy": selection.epsilon_greedy,
        "uncertainty": selection.uncertainty,
        "full-belief": planned(belief_of="full"),
        "random-moves": planned(random_moves="always"),
        "no-random-moves": planned(random_moves="never"),
        "vote-only": planned(information=0.0, weight=1.0),
        "top-task": planned(progress="top"),
        "moving-progress": planned(progress="moving"),
        "drawn-task": planned(progress="drawn"),
        "identity-reading": planned(reading="identity"),
        "information-only": planned(weight=0.0),
        "one-step": one_step(1),
        "look-ahead-3": one_step(3),
        "oracle": oracle,
    }


_TAUGHT = [0]


def compare(case: str, runs: str, path: str | None = None, *names: str) -> int:
    """Each variant on runs 0..RUNS-1 of the runner (start, goal and words as in `parlance
    experiment active`), 60 iterations (100 for six words): answers until q(xi*) > 0.9."""
    from parlance.learner import selection
    from parlance.learner.experiments.runner import Task, shared_rng, simulate
    from parlance.learner.experiments.specs import _cfg
    from parlance.learner.simulation import first_above
    from parlance.speech.source import DatabaseSource

    variants = _variants()
    selection.STRATEGIES.update({f"check-{k}": v for k, v in variants.items()})
    source = DatabaseSource.from_dir(None, replay=True) if case != "buttons" else None
    iterations = 100 if case == "six" else 60
    out = {}
    for name in names or variants:
        config = _cfg(iterations, action_selection=f"check-{name}", **CASES[case])
        q = []
        for r in range(int(runs)):
            _TAUGHT[0] = int(shared_rng(0, r).integers(624, size=2)[1])
            q.append(simulate(Task(("x",), (config,), r, 0), source or _NoWords())[1]["x"])
        hits = first_above(np.array(q), 0.9)
        out[name] = {"median": float(np.median(hits)), "reached": int(np.isfinite(hits).sum()),
                     "mean_capped": float(np.minimum(hits, iterations).mean()),
                     "q_end": float(np.mean([v[-1] for v in q])),
                     "per_run": [int(h) if np.isfinite(h) else None for h in hits]}
        print(f"{case} {name:18s} median {out[name]['median']:5} reached {out[name]['reached']}/{runs} "
              f"mean (never = {iterations}) {out[name]['mean_capped']:.1f}", flush=True)
    if path:
        with open(path, "w") as f:
            json.dump({"case": case, "runs": int(runs), "iterations": iterations, "variants": out}, f, indent=1)
    return 0


class _NoWords:
    """Buttons only: the teacher never speaks."""
    words = tuple(f"w{i}" for i in range(24))

    def draw(self, word, rng):
        raise AssertionError("a buttons-only teacher speaks no word")


if __name__ == "__main__":
    command, *rest = sys.argv[1:] or ["bounds"]
    sys.exit({"experiment": lambda: experiment(*rest), "bounds": bounds,
              "wrong": lambda: wrong(rest[0] if rest else None), "compare": lambda: compare(*rest)}[command]())
