"""Words that mean nothing (20-dim standard normal signals, random moves): how much mass the
null keeps, per evidence and kappa0 (learner.posterior.bayes.KAPPA0), after n answers.

    python docs/results/frame/evidence/noise.py [SEEDS]
"""

import sys

import numpy as np

from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior, bayes
from parlance.learner.world import default_world

optimal, next_state = optimal_actions(default_world()), default_world().next_state


def noise_steps(tp, seed, n, each=None):
    """n random moves answered with standard-normal words; ``each(t, tp)`` after every one."""
    rng = np.random.default_rng(seed)
    s = int(rng.integers(624))
    for t in range(n):
        a = int(rng.integers(4))
        x = int(next_state[s, a])
        tp.add_step(s, a, x, rng.normal(size=20))
        s = x
        if each is not None:
            each(t + 1, tp)
    return tp


def main(seeds):
    for evidence, kappa0 in (("schwarz", None), ("bayes", 1.0), ("bayes", 0.1), ("bayes", 0.01)):
        if kappa0 is not None:
            bayes.KAPPA0 = kappa0
        for frame in (FEEDBACK, GUIDANCE):
            null = {10: [], 25: [], 50: []}
            for seed in seeds:
                tp = TaskPosterior(optimal, frame, start="unambiguous", evidence=evidence)
                noise_steps(tp, seed, 50, lambda t, tp: t in null and null[t].append(tp.null_probability()))
            print(f"{evidence:8s} kappa0={kappa0} {frame.name:9s} q(null) median over {len(seeds)} seeds "
                  "at n=10/25/50: " + " ".join(f"{np.median(v):.3g}" for v in null.values()), flush=True)


if __name__ == "__main__":
    main(range(int(sys.argv[1]) if len(sys.argv) > 1 else 3))
