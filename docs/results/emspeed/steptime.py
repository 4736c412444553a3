"""CPU time (process_time) of one full-EM update, and with ``q`` of the reliability query after
it, at the bench's sizes and over the bench's steps (a refresh cycle), medians: on a loaded
machine CPU time moves far less than the wall clock. Run it alternately in two trees.

    OMP_NUM_THREADS=1 .venv/bin/python docs/results/emspeed/steptime.py 50,100 q
"""
import sys, time, numpy as np
from threadpoolctl import threadpool_limits
from parlance.learner.bench import teaching_history, _refresh_gap
from parlance.learner.agent import Learner
from parlance.learner.frames import FEEDBACK
from parlance.learner.posterior import TaskPosterior
sizes = [int(x) for x in sys.argv[1].split(",")]
query = len(sys.argv) > 2 and sys.argv[2] == "q"
timed = {m: max(5, _refresh_gap(m)) for m in sizes}
steps, _ = teaching_history(sizes[-1] + timed[sizes[-1]] + 1)
optimal = Learner().optimal
clock = time.process_time
out = []
with threadpool_limits(1):
    fast = TaskPosterior(optimal, FEEDBACK, em="full", score="batch")
    done = 0
    for m in sizes:
        while done < m:
            fast.add_step(*steps[done]); done += 1
        fast.log_likelihood()
        ts, qs = [], []
        for _ in range(timed[m]):
            a = clock(); fast.add_step(*steps[done]); fast.log_likelihood(); ts.append(clock() - a)
            if query:
                a = clock(); fast.reliability(); fast.mistake_probabilities(); qs.append(clock() - a)
            done += 1
        out.append(f"m={m} step {np.median(ts)*1e3:.2f}" + (f" query {np.median(qs)*1e3:.2f}" if query else ""))
print(" | ".join(out))
