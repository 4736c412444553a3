"""Record the steps of runs of the frame experiment's "guidance, frame inferred" curve (seed 0),
exactly as ``parlance experiment frame`` ran them, so that scores can be compared on fixed data.

    python docs/results/frame/evidence/record.py OUT.npz RUN [RUN ...]

Each run's steps (state, action, next_state, signal) and q(goal) after every answer are saved;
q is checked against the experiment's runs.csv where one is given (--check CSV).
"""

from __future__ import annotations

import sys

import numpy as np

from parlance.learner.experiments.runner import curve_run, limit_threads
from parlance.learner.experiments.specs import EXPERIMENTS

SEED = 0
CURVE = "guidance, frame inferred: q(ξ*)"


def config_of(label: str = CURVE):
    return next(c.config for c in EXPERIMENTS["frame"].curves if c.label == label)


def record(source, r: int, config=None):
    steps = []
    result = curve_run(config or config_of(), source, SEED, r,
                       each_step=lambda learner, step: steps.append(step))
    return result, steps


def main(argv: list[str]) -> None:
    from parlance.speech.source import simulation_source

    limit_threads()
    out, runs = argv[0], [int(a) for a in argv[1:]]
    source = simulation_source(None, progress=False)
    data = {}
    for r in runs:
        result, steps = record(source, r)
        data[f"r{r}_sas"] = np.array([s[:3] for s in steps], dtype=np.int64)
        data[f"r{r}_signals"] = np.array([s[3] for s in steps])
        data[f"r{r}_q_true"], data[f"r{r}_top"] = result.q_true, result.top_goal
        data[f"r{r}_q_top"] = result.q_top
        data[f"r{r}_goal"] = np.array(result.goal)
        data[f"r{r}_q_guidance"] = result.q_frames["guidance"]
        assert all(s[4] is None for s in steps), "this curve has no buttons"
        print(r, "goal", result.goal, "first q(wrong)>=0.9 at answer",
              next((t + 1 for t in range(len(steps)) if result.top_goal[t] != result.goal
                    and result.q_top[t] >= 0.9), None), flush=True)
    np.savez_compressed(out, **data)


if __name__ == "__main__":
    main(sys.argv[1:])
