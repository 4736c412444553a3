"""Exploration: runs from random starts of a goal at distance D (or r: random), one line a run
(seed, start, goal, first answer past 0.9, first answer of a stall, q at 150, seconds).

    python docs/results/stall/explore.py SELECTION[+g] FIRST LAST D|r db|synthetic
"""
import sys, time
import numpy as np
from parlance.learner.agent import LearnerConfig
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SyntheticSource
sel = sys.argv[1]; n0, n = int(sys.argv[2]), int(sys.argv[3]); dist = sys.argv[4]; src_name = sys.argv[5]
guard = sel.endswith("+g"); sel = sel.removesuffix("+g")
if src_name == "db":
    from parlance.speech.source import DatabaseSource
    src = DatabaseSource.from_dir(None)
else:
    src = SyntheticSource(seed=0)
cfg = RunConfig(LearnerConfig(action_selection=sel, stall_guard=guard), iterations=150,
                goal_distance=None if dist == "r" else int(dist))
def stalls(q_top):
    for t in range(len(q_top) - 39):
        w = q_top[t:t+40]
        if (w > 0.1).all() and (w < 0.9).all() and w.max() - w.min() < 0.01:
            return t
    return None
for seed in range(n0, n):
    rng = np.random.default_rng([seed, 99])
    t0 = time.time()
    r = run(cfg, src, rng)
    hit = np.flatnonzero(r.q_true > 0.9)
    print(seed, r.start, r.goal, hit[0] + 1 if len(hit) else None, stalls(r.q_top),
          "%.3f %.1f" % (r.q_true[-1], time.time() - t0), flush=True)
