"""Focused EM against full EM on the same closed-loop sessions (docs/design.md, "Speed").

    python docs/results/em/focus_check.py WORDS RUNS [FRAME]

Run r (seeded by (1, r)) is taught by the default learner (focused EM) with the shipped speech
database, WORDS words per meaning, 150 steps; a full-EM posterior (``focus=None``) scores the
same steps. Prints, per run, the largest difference of q over every 5th step after step 50.
"""

from __future__ import annotations

import os
import sys


def main() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import numpy as np
    from threadpoolctl import threadpool_limits

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.posterior import TaskPosterior
    from parlance.learner.simulation import RunConfig, run
    from parlance.speech.source import DatabaseSource

    words, runs = int(sys.argv[1]), int(sys.argv[2])
    frame = sys.argv[3] if len(sys.argv) > 3 else "feedback"
    source = DatabaseSource.from_dir(None, replay=True)
    config = RunConfig(LearnerConfig(frame=frame), iterations=150, words_per_meaning=words)
    worst = 0.0
    with threadpool_limits(1):
        for r in range(runs):
            full, differences = None, []

            def compare(learner, step):
                nonlocal full
                if full is None:
                    full = TaskPosterior(learner.optimal, learner.frame, start=learner.config.em_start,
                                         focus=None)
                full.add_step(*step[:4], None)
                i = learner.n_steps - 1
                if i >= 50 and i % 5 == 0:
                    differences.append(float(np.abs(learner.posterior_.posterior() - full.posterior()).max()))

            run(config, source, np.random.default_rng((1, r)), each_step=compare)
            worst = max(worst, max(differences))
            print(f"{frame} {words} word(s) run {r}: max |q_focused - q_full| {max(differences):.1e}", flush=True)
    print(f"{frame} {words} word(s), {runs} runs: worst {worst:.1e}")


if __name__ == "__main__":
    main()
