"""Both scores of the same fixed histories, kept per step for combining offline.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 nice -n 10 \\
        python docs/results/calibration/gate/histories.py CASE --runs 100 --answers 150 --out DIR

The histories are runs 0..N-1 of `parlance simulate OPTIONS --seed 1218` (targets_run.py's CASES),
taught in closed loop by the default learner before stop 32 (``plain``). Each history's steps are
then replayed by it (one Gaussian a meaning) and the units learner (``--score units``); after every answer
both learners' log evidence of every task with meaningful signals and without is kept
(DIR/CASE-RUN.npz: ``plain``, ``plain_null``, ``units``, ``units_null``, (answers, 624), the units learner's
``n_units`` after each answer, and ``goal``).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from targets_run import CASES, config_of  # noqa: E402

LEARNERS = {"plain": "--no-units-gate --no-em-restart", "units": "--score units"}   # plain: the default before stop 32


def scores(config, steps) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from parlance.learner.agent import Learner

    learner = Learner(config.learner)
    meaningful, meaningless, units = [], [], []
    for step in steps:
        learner.observe(*step)
        meaningful.append(learner.posterior_.log_likelihood())
        meaningless.append(learner.posterior_.null_log_likelihood())
        kept = getattr(learner.posterior_._prequential, "units", None)
        units.append(0 if kept is None else kept.n_units)
    return np.array(meaningful), np.array(meaningless), np.array(units)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", choices=list(CASES))
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--answers", type=int, default=150)
    parser.add_argument("--seed", type=int, default=1218)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args()

    from threadpoolctl import threadpool_limits

    from parlance.learner.simulation import run
    from parlance.speech.source import simulation_source

    source = simulation_source(None, progress=False)
    options = CASES[args.case].replace("--iterations 300", f"--iterations {args.answers}")
    configs = {name: config_of(f"{options} {extra}".strip()) for name, extra in LEARNERS.items()}
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = np.random.SeedSequence(args.seed).spawn(100)
    for i in range(args.first, args.first + args.runs):
        path = args.out / f"{args.case}-{i:03d}.npz"
        if path.exists():
            continue
        steps = []
        with threadpool_limits(1):
            r = run(configs["plain"], source, np.random.default_rng(seeds[i]),
                    each_step=lambda learner, step: steps.append(step))
            kept = {"goal": r.goal}
            for name, config in configs.items():
                kept[name], kept[f"{name}_null"], n_units = scores(config, steps)
            kept["n_units"] = n_units
        np.savez_compressed(path, **kept)
        print(f"{args.case} run {i} done", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
