"""Replay run R of Fig. 6's ε-greedy curve for T steps, then print EM's score per iteration
from z for the taught task and for the most likely one.

    python docs/results/em/em_trajectory.py R T          # e.g. 12 100, or 15 250

docs/design.md ("What goes wrong in long guidance runs") quotes its output: where the taught
task needs more than the learner's 5 iterations to overtake a wrong one.
"""

from __future__ import annotations

import os
import sys


def score_trajectory(X, Z, iterations: int, start: str = "z") -> list[float]:
    """EM's penalised evidence of one hypothesis (signals X, z times known likelihoods Z) from
    theta^0 (fitted on z, or on its unambiguous rows) and after each of ``iterations``
    iterations, uncapped: learner.em's single-model EM, one score per step."""
    import numpy as np

    from parlance.learner.em import e_step, log_evidence, normalise
    from parlance.learner.engines.common import unambiguous
    from parlance.learner.models import GaussianModel

    log_z, w, model, scores = np.log(Z), normalise(Z), GaussianModel(), []
    if start == "unambiguous":
        w = w * unambiguous(w, axis=1)[:, None]
    for _ in range(iterations + 1):
        model.fit(X, w)
        ll = model.log_likelihood(X)
        scores.append(log_evidence(ll, log_z) + model.log_prior())
        w = e_step(ll, log_z)
    return scores


def main() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from dataclasses import replace

    import numpy as np

    from parlance.learner.experiments.runner import curve_run
    from parlance.learner.experiments.specs import EXPERIMENTS
    from parlance.speech.source import DatabaseSource

    r, steps = int(sys.argv[1]), int(sys.argv[2])
    config = next(c for c in EXPERIMENTS["fig6"].curves if c.label == "ε-greedy").config
    learners = []  # the session's learner (the same one each step), read after its T steps
    goal = curve_run(replace(config, iterations=steps), DatabaseSource.from_dir(None, replay=True), 0, r, key=config,
                     each_step=lambda learner, _: learners.append(learner)).goal
    learner = learners[-1]
    q = learner.posterior()
    best = int(np.argmax(q))
    print(f"run {r}, step {steps}: taught task {goal} ({learner.world.render(goal)}) q = {q[goal]:.3f}; "
          f"most likely {best} ({learner.world.render(best)})")
    print(f"optimal actions at the taught goal (left, right, grasp, release): {learner.optimal[goal, goal].astype(int)}")
    tp = learner.posterior_
    X = tp.signals
    for k in dict.fromkeys((goal, best)):
        scores = score_trajectory(X, tp.hypothesis_z(k, learnt=True), 59)
        print(f"hypothesis {k}: score from z, then after 1..11 iterations " + " ".join(f"{s:.0f}" for s in scores[:12])
              + f"; after 60: {scores[-1]:.1f}")


if __name__ == "__main__":
    main()
