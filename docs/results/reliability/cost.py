"""The cost of the teacher's reliability on the bench's history (`parlance bench learner`'s):
per step, one learner update (a step in, log L out) with the fixed rates (the default), the
query the server makes after it (``reliability()`` and ``mistake_probabilities()``), and the
update with the rates learnt in the score (``learn_reliability``), timed step by step in one
process, interleaved (medians).

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/reliability/cost.py 10,50,100,200,400 15
"""

import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from parlance.learner.bench import teaching_history
from parlance.learner.frames import FEEDBACK
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior


def _ms(f) -> float:
    t = time.perf_counter()
    f()
    return (time.perf_counter() - t) * 1e3


def main(sizes, steps):
    history, _ = teaching_history(max(sizes) + steps + 1)
    optimal = optimal_actions()
    with threadpool_limits(1):
        fixed = TaskPosterior(optimal, FEEDBACK, start="unambiguous")
        learnt = TaskPosterior(optimal, FEEDBACK, start="unambiguous", learn_reliability=True)
        done = 0
        for m in sizes:
            times = {"update": [], "query": [], "learnt": []}
            while done < m:
                for tp in (fixed, learnt):
                    tp.add_step(*history[done])
                done += 1
            for _ in range(steps):
                step = history[done]
                times["update"].append(_ms(lambda: (fixed.add_step(*step), fixed.log_likelihood())))
                times["query"].append(_ms(lambda: (fixed.reliability(), fixed.mistake_probabilities())))
                times["learnt"].append(_ms(lambda: (learnt.add_step(*step), learnt.log_likelihood())))
                done += 1
            med = {k: float(np.median(v)) for k, v in times.items()}
            print(f"m={m:4d}  update {med['update']:8.2f} ms  query {med['query']:8.2f} ms "
                  f"(x{med['query'] / med['update']:.2f})  learnt update {med['learnt']:8.2f} ms "
                  f"(x{med['learnt'] / med['update']:.2f})  classes {fixed.n_classes}"
                  f"  (medians of {steps} steps, interleaved)", flush=True)


if __name__ == "__main__":
    main([int(s) for s in sys.argv[1].split(",")], int(sys.argv[2]))
