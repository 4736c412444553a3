"""Compare EM variants (start, iteration cap) on the experiments' heaviest Gaussian cases.

    python scripts/compare_em.py [--runs 10] [--jobs 2]

The table in docs/design.md ("EM: from z each step, capped") came from this script. Each run is
the experiment runner's own run r (same start, goal, words and randomness as
`parlance experiment`), with only the learner's EM options changed. It prints the mean q(ξ*)
at the measured iteration, how many runs end below 0.5, the share of steps after step 100
whose q(ξ*) is below 0.5 (the dips), and CPU seconds per run.
"""

from __future__ import annotations

import argparse
import functools
import os
import time

VARIANTS = {
    "z, 5 iterations (default)": dict(warm_start=False, max_iter=5),
    "better of z and warm, 5": dict(warm_start=True, max_iter=5),
    "z, 10 iterations": dict(warm_start=False, max_iter=10),
    "z, 20 iterations": dict(warm_start=False, max_iter=20),
}
CASES = (("table1", "Gaussian, 6 words"), ("fig7", "full EM, 20% mistakes"), ("fig6", "ε-greedy"))


def one_run(options: dict, experiment: str, label: str, r: int):
    import learner.agent
    import learner.posterior
    from learner.experiments.runner import Task, simulate
    from learner.experiments.specs import EXPERIMENTS
    from speech.source import DatabaseSource

    # The learner builds its posterior by this name: give it the variant's options.
    learner.agent.TaskPosterior = functools.partial(learner.posterior.TaskPosterior, **options)
    curve = next(c for c in EXPERIMENTS[experiment].curves if c.label == label)
    clock = time.process_time()
    _, q, _ = simulate(Task((label,), (curve.config,), r, 0), DatabaseSource.from_dir(None))
    return q[label], time.process_time() - clock


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=-1)
    parser.add_argument("--variants", default=";".join(VARIANTS), help="names separated by semicolons")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import numpy as np
    from joblib import Parallel, delayed

    asked = [v.strip() for v in args.variants.split(";") if v.strip()]
    unknown = [v for v in asked if v not in VARIANTS]
    if unknown or not asked:
        parser.error(f"unknown variant(s) {unknown}: use names from {list(VARIANTS)}, separated by ';'")
    variants = [v for v in VARIANTS if v in asked]
    jobs = [(v, e, label, r) for v in variants for e, label in CASES for r in range(args.runs)]
    results = Parallel(n_jobs=args.jobs)(delayed(one_run)(VARIANTS[v], e, label, r) for v, e, label, r in jobs)
    print("| EM variant | " + " | ".join(f"{e} {label}" for e, label in CASES) + " |")
    print("|---" * (len(CASES) + 1) + "|")
    for v in variants:
        cells = []
        for e, label in CASES:
            rows = [res for job, res in zip(jobs, results) if job[:3] == (v, e, label)]
            q = np.stack([values for values, _ in rows])
            cpu = np.mean([seconds for _, seconds in rows])
            dips = (q[:, 100:] < 0.5).mean() if q.shape[1] > 100 else float("nan")
            cells.append(f"q({q.shape[1]}) {q[:, -1].mean():.2f} ({(q[:, -1] < 0.5).sum()} below 0.5; "
                         f"{100 * dips:.0f} % of steps after 100 below 0.5), {cpu:.1f} s")
        print(f"| {v} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
