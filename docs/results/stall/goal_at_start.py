"""The reading's check (issue 21): runs whose goal is the start state, synthetic words.

    python docs/results/stall/goal_at_start.py SELECTION[+g] RUNS [ITERATIONS]

One line a run: seed, start (= goal), the first answer with q(goal) > 0.9, the first answer of a
stall (40 answers with the top q in (0.1, 0.9) moving < 0.01), q at the end, seconds. "+g": with
the stall guard (the option did not exist at 0e60e30, where the two committed outputs were made:
goal-at-start-egreedy-0e60e30.txt, goal-at-start-uncertainty-0e60e30.txt, 60 runs, 150 answers).
"""
import sys, time
import numpy as np
from parlance.learner.agent import LearnerConfig
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SyntheticSource

sel = sys.argv[1]; n = int(sys.argv[2]); it = int(sys.argv[3]) if len(sys.argv) > 3 else 150
src = SyntheticSource(seed=0)
guard = sel.endswith("+g"); sel = sel.removesuffix("+g")
cfg = RunConfig(LearnerConfig(action_selection=sel, stall_guard=guard), iterations=it)
def stalls(q_top):
    # 40 answers in a row with top q in (0.1,0.9) moving < 0.01
    n = len(q_top)
    for t in range(n - 39):
        w = q_top[t:t+40]
        if (w > 0.1).all() and (w < 0.9).all() and w.max() - w.min() < 0.01:
            return t
    return None
for seed in range(n):
    rng = np.random.default_rng(seed)
    start = int(rng.integers(624))
    t0 = time.time()
    r = run(cfg, src, rng, start=start, goal=start)
    hit = np.flatnonzero(r.q_true > 0.9)
    print(seed, start, "first>0.9:", hit[0] + 1 if len(hit) else None, "stall at", stalls(r.q_top),
          "q_end %.3f top %.3f" % (r.q_true[-1], r.q_top[-1]), "%.1fs" % (time.time() - t0), flush=True)
