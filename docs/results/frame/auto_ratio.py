"""The frame inferred against the frame known, step by step in one loop on bench learner's history:
`parlance bench learner`'s gaussian-em-auto row without its other rows (each frame alone, each
frame's own focus: minutes a run under load), so that repeats fit in a loaded session.

usage: python docs/results/frame/auto_ratio.py feedback|guidance 400,1000
"""
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits
from parlance.learner import bench
from parlance.learner.agent import Learner
from parlance.learner.frame_posterior import FramePosterior
from parlance.learner.frames import FRAMES
from parlance.learner.posterior import TaskPosterior
fname = sys.argv[1]; sizes = [int(x) for x in sys.argv[2].split(",")]
frame = FRAMES[fname]
timed = {m: bench._refresh_gap(m) for m in sizes}
steps, _ = bench.teaching_history(sizes[-1] + timed[sizes[-1]] + 1, frame=frame)
optimal = Learner().optimal
opts = dict(em="full", score="batch")
with threadpool_limits(1):
    known = TaskPosterior(optimal, frame, **opts); auto = FramePosterior(optimal, FRAMES, **opts)
    done = 0
    for m in sizes:
        while done < m:
            known.add_step(*steps[done]); auto.add_step(*steps[done]); done += 1
        known.posterior(); auto.posterior()
        tk, ta = [], []
        for _ in range(timed[m]):
            s = steps[done]
            t = time.perf_counter(); known.add_step(*s); known.posterior(); tk.append(time.perf_counter() - t)
            t = time.perf_counter(); auto.add_step(*s); auto.posterior(); ta.append(time.perf_counter() - t)
            done += 1
        k, a = 1e3 * np.median(tk), 1e3 * np.median(ta)
        print(f"{fname:9s} m={m:4d} known {k:6.2f} auto {a:6.2f} x{a/k:.2f}", flush=True)
