"""Step time of the word-units score against the default learner, interleaved in one process.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 nice -n 10 \\
        python docs/results/calibration/units/speed.py [--sizes 50,100,200,400,1000] [--steps 9]

One history of 1000 + steps answers (run 0 of `parlance simulate --words-per-meaning 6 --seed
1218 --no-units-gate --no-em-restart`, the default learner before stop 32, so all learners see the
same steps); at each m both
posteriors (known frame: the default full EM, batch score; and --score units) are brought to m
steps, then the next ``steps`` updates (add_step and the log likelihoods, what a step costs) are
timed alternately. Medians in ms; the ratio is units / default. Timings under load are noisy:
compare the ratio, not the absolute figures. "default" is the plug-in EM without the units' gate
(as it was when this was written); "gated" is it with the gate (LearnerConfig.units_gate, open
for six words: docs/results/calibration/gate).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="50,100,200,400,1000")
    parser.add_argument("--steps", type=int, default=9)
    args = parser.parse_args()
    sizes = sorted(int(m) for m in args.sizes.split(","))

    from threadpoolctl import threadpool_limits

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.frames import get_frame
    from parlance.learner.posterior import TaskPosterior
    from parlance.learner.simulation import RunConfig, run
    from parlance.speech.source import simulation_source

    with threadpool_limits(1):
        steps = []
        run(RunConfig(LearnerConfig(units_gate=None, em_restart=False), iterations=sizes[-1] + args.steps, words_per_meaning=6),
            simulation_source(None, progress=False), np.random.default_rng(np.random.SeedSequence(1218).spawn(1)[0]),
            each_step=lambda learner, step: steps.append(step))
        config = {"default": LearnerConfig(em_restart=False, units_gate=None), "units": LearnerConfig(score="units"),
                  "gated": LearnerConfig(em_restart=False)}   # gated: the default's units gate, open here
        belief = {}
        for name, c in config.items():
            belief[name] = TaskPosterior(belief_optimal(), get_frame("feedback"), classifier=c.classifier, em=c.em,
                                         score=c.score, start=c.em_start, max_iter=c.em_max_iter, tol=c.em_tol,
                                         units_gate=c.units_gate if c.score == "batch" else None)
        done = 0
        print(f"{'m':>5} {'default ms':>11} {'units ms':>9} {'units/default':>14} {'units':>6} {'gated ms':>9} {'open':>5}")
        for m in sizes:
            while done < m:
                for b in belief.values():
                    b.add_step(*steps[done])
                done += 1
            for b in belief.values():
                b.log_likelihood()
            times = {name: [] for name in belief}
            for k in range(args.steps):
                for name, b in belief.items():
                    t = time.perf_counter()
                    b.add_step(*steps[done + k])
                    b.log_likelihood()
                    times[name].append((time.perf_counter() - t) * 1e3)
            done += args.steps
            med = {name: float(np.median(t)) for name, t in times.items()}
            print(f"{m:5d} {med['default']:11.2f} {med['units']:9.2f} {med['units'] / med['default']:14.2f} "
                  f"{belief['units']._prequential.units.n_units:6d} {med['gated']:9.2f} "
                  f"{str(belief['gated']._units.open):>5}", flush=True)
    return 0


def belief_optimal():
    from parlance.learner.planning import optimal_actions
    from parlance.learner.world import default_world

    return optimal_actions(default_world())


if __name__ == "__main__":
    sys.exit(main())
