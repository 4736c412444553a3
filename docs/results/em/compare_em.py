"""Compare learner variants (EM start and cap, the null) on the experiments' hardest Gaussian cases.

    python docs/results/em/compare_em.py [--runs 10] [--jobs 2] [--mode replay|closed] [--cases fig6,...]
                                 [--variants "name;name"] [--out FILE.json]

Two modes, both on the experiment runner's own runs r (same start, goal, words and randomness
as `parlance experiment`):

* ``replay`` (the default): the history of each run is made once, by the learner as it is by
  default, and every variant scores that same history step by step. Variants are compared on
  the same data, so a difference is the learner's, not the robot's moves.
* ``closed``: each variant teaches its own run (its beliefs choose its moves), as in the
  experiments.

It prints, per case and variant, the mean q(ξ*) at the last iteration, how many runs end below
0.5, the share of steps after step 100 whose q(ξ*) is below 0.5 (the dips), the most likely
wrong task's highest q after step 10, the median answers to q(ξ*) > 0.9 and CPU seconds per run; ``--out`` keeps every run's q(ξ*).
docs/design.md quotes its tables.
"""

from __future__ import annotations

import argparse
import json
import os
import time

VARIANTS = {
    "default": dict(),
    "z, 5 iterations": dict(em_start="z", em_max_iter=5),
    "unambiguous, 5 iterations": dict(em_start="unambiguous", em_max_iter=5),
    "unambiguous, 10 iterations": dict(em_start="unambiguous", em_max_iter=10),
    "z, 20 iterations": dict(em_start="z", em_max_iter=20),
    "z, 5, warm start": dict(em_start="z", em_max_iter=5, em_warm_start=True),
    "no null, z, 5": dict(null=False, em_start="z", em_max_iter=5),
}
CASES = {"table1": "Gaussian, 6 words", "fig7": "full EM, 20% mistakes", "fig6": "ε-greedy",
         "fig4": "Gaussian"}


def _curve(case: str):
    from parlance.learner.experiments.specs import EXPERIMENTS

    return next(c for c in EXPERIMENTS[case].curves if c.label == CASES[case]).config


def history(case: str, r: int, options: dict | None = None):
    """Run r of a case taught closed loop (with the learner's ``options``): its goal, the steps
    and q(ξ*) after each."""
    from dataclasses import replace

    import numpy as np

    from parlance.learner.experiments.runner import curve_run
    from parlance.speech.source import DatabaseSource

    config = _curve(case)
    steps, beliefs = [], []

    def record(learner, step):
        steps.append(step)
        beliefs.append(learner.posterior())

    goal = curve_run(replace(config, learner=replace(config.learner, **(options or {}))),
                     DatabaseSource.from_dir(None, replay=True), 0, r, key=config, each_step=record).goal
    q = [float(b[goal]) for b in beliefs]
    top = [float(np.delete(b, goal).max()) for b in beliefs]
    return goal, steps, q, top


def replay(case: str, goal: int, steps: list, options: dict):
    """q(ξ*) and the best wrong task's q after each step of a fixed history, for one variant."""
    from dataclasses import replace

    import numpy as np

    from parlance.learner.agent import Learner

    learner = Learner(replace(_curve(case).learner, **options))
    q, top = [], []
    for step in steps:
        learner.observe(*step)
        posterior = learner.posterior()
        q.append(float(posterior[goal]))
        top.append(float(np.delete(posterior, goal).max()))
    return q, top


def one(mode: str, case: str, variant: str, r: int, fixed: tuple | None):
    from threadpoolctl import threadpool_limits

    clock = time.process_time()
    with threadpool_limits(1):
        if mode == "closed":
            _, _, q, top = history(case, r, VARIANTS[variant])
        else:
            goal, steps = fixed
            q, top = replay(case, goal, steps, VARIANTS[variant])
    return q, top, time.process_time() - clock


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=-1)
    parser.add_argument("--mode", choices=["replay", "closed"], default="replay")
    parser.add_argument("--cases", default="fig6,fig7,table1")
    parser.add_argument("--variants", default=";".join(VARIANTS), help="names separated by semicolons")
    parser.add_argument("--out", default=None, help="write every run's q(ξ*) to this JSON file")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import numpy as np
    from joblib import Parallel, delayed

    asked = [v.strip() for v in args.variants.split(";") if v.strip()]
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [v for v in asked if v not in VARIANTS] + [c for c in cases if c not in CASES]
    if unknown or not asked or not cases:
        parser.error(f"unknown variant(s) or case(s) {unknown}: variants {list(VARIANTS)} "
                     f"(separated by ';'), cases {list(CASES)} (separated by ',')")
    histories = {}
    if args.mode == "replay":  # the default learner's own runs: the same data for every variant
        made = Parallel(n_jobs=args.jobs)(delayed(history)(c, r) for c in cases for r in range(args.runs))
        histories = {(c, r): made[i * args.runs + r][:2] for i, c in enumerate(cases) for r in range(args.runs)}
    jobs = [(c, v, r) for c in cases for v in asked for r in range(args.runs)]
    results = Parallel(n_jobs=args.jobs)(delayed(one)(args.mode, c, v, r, histories.get((c, r)))
                                         for c, v, r in jobs)
    print(f"{args.mode}, {args.runs} runs per case")
    from parlance.learner.simulation import first_above

    print("| case | variant | q(ξ*) at end | runs < 0.5 at end | dips after 100 | max wrong q after 10 | "
          "median answers to q(ξ*) > 0.9 | CPU s/run |")
    print("|---|---|---|---|---|---|---|---|")
    dump = {}
    for c in cases:
        for v in asked:
            rows = [res for job, res in zip(jobs, results) if job[:2] == (c, v)]
            q = np.array([row[0] for row in rows])
            wrong = np.array([row[1] for row in rows])
            dips = f"{100 * (q[:, 100:] < 0.5).mean():.1f} %" if q.shape[1] > 100 else "–"
            print(f"| {c} {CASES[c]} | {v} | {q[:, -1].mean():.3f} | {(q[:, -1] < 0.5).sum()} | {dips} | "
                  f"{wrong[:, 10:].max():.2f} | {np.median(first_above(q, 0.9)):g} | "
                  f"{np.mean([row[2] for row in rows]):.1f} |", flush=True)
            dump[f"{c}|{v}"] = q.round(4).tolist()
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"mode": args.mode, "runs": args.runs, "q_true": dump}, f)


if __name__ == "__main__":
    main()
