"""The cost of the learnt reliability: one learner update (a step in, log L out) with the fixed
and the learnt rates on the bench's history, timed step by step in the same process (medians).

    PYTHONPATH=$PWD python docs/results/reliability/cost.py 50,100,200 20
"""

import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from learner.bench import teaching_history
from learner.frames import FEEDBACK
from learner.planning import optimal_actions


def main(sizes, steps):
    from learner.posterior import TaskPosterior

    history, _ = teaching_history(max(sizes) + steps + 1)
    optimal = optimal_actions()
    with threadpool_limits(1):
        posteriors = {name: TaskPosterior(optimal, FEEDBACK, start="unambiguous", learn_reliability=learn)
                      for name, learn in (("fixed", False), ("learnt", True))}
        done = 0
        for m in sizes:
            times = {name: [] for name in posteriors}
            while done < m:
                for tp in posteriors.values():
                    tp.add_step(*history[done])
                done += 1
            for _ in range(steps):
                for name, tp in posteriors.items():
                    t = time.perf_counter()
                    tp.add_step(*history[done])
                    tp.log_likelihood()
                    times[name].append((time.perf_counter() - t) * 1e3)
                done += 1
            fixed, learnt = (float(np.median(times[n])) for n in ("fixed", "learnt"))
            print(f"m={m:4d}  fixed {fixed:8.2f} ms  learnt {learnt:8.2f} ms  ratio {learnt / fixed:5.2f}"
                  f"  (medians of {steps} steps each, interleaved)", flush=True)


if __name__ == "__main__":
    main([int(s) for s in sys.argv[1].split(",")], int(sys.argv[2]))
