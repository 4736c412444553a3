"""bench learner's auto-default row alone, for alternating processes on a loaded machine: the
known frame's full-EM update and the frame-inferred default (AUTO_SCORE), timed interleaved step
by step on bench's history (learner/bench.py _auto_rows, without its other beliefs: each frame
alone and each frame's own focus cost minutes a run under load), with wall and CPU (process
time) medians. Under load a step longer than the scheduler's slice is preempted, so its wall
time is mostly waiting: the CPU column is the step's cost. The history is cached in /tmp (the
same on both sides: it is made by the known frame's learner, bit-identical on both).

usage: python docs/results/bench/auto_default_pairs.py feedback|guidance   (m = 400, 1000)
"""
import os, pickle, sys, time
import numpy as np
from threadpoolctl import threadpool_limits
from parlance.learner import bench
from parlance.learner.agent import AUTO_SCORE, Learner
from parlance.learner.frame_posterior import FramePosterior
from parlance.learner.frames import FRAMES, FEEDBACK, GUIDANCE
from parlance.learner.posterior import TaskPosterior
name = sys.argv[1]; frame = GUIDANCE if name == "guidance" else FEEDBACK
sizes = [400, 1000]; repeats = 5
timed = {m: max(repeats, bench._refresh_gap(m)) for m in sizes}
path = f"/tmp/pq3/history-{name}.pkl"
if os.path.exists(path):
    steps = pickle.load(open(path, "rb"))
else:
    steps, _ = bench.teaching_history(sizes[-1] + timed[sizes[-1]] + 1, frame=frame)
    pickle.dump(steps, open(path, "wb"))
optimal = Learner().optimal
with threadpool_limits(1):
    beliefs = {"known": TaskPosterior(optimal, frame, em="full", score="batch"),
               "auto-default": FramePosterior(optimal, FRAMES, **AUTO_SCORE)}
    done = 0
    for m in sizes:
        while done < m:
            for b in beliefs.values():
                b.add_step(*steps[done])
            done += 1
        for b in beliefs.values():
            b.posterior()
        wall = {k: [] for k in beliefs}; cpu = {k: [] for k in beliefs}
        for _ in range(timed[m]):
            for k, b in beliefs.items():
                t, c = time.perf_counter(), time.process_time()
                b.add_step(*steps[done]); b.posterior()
                wall[k].append((time.perf_counter() - t) * 1e3); cpu[k].append((time.process_time() - c) * 1e3)
            done += 1
        w = {k: float(np.median(v)) for k, v in wall.items()}; c = {k: float(np.median(v)) for k, v in cpu.items()}
        print(f"{name} m={m} steps={timed[m]} wall: auto {w['auto-default']:.2f} known {w['known']:.2f} x{w['auto-default']/w['known']:.2f} | "
              f"cpu: auto {c['auto-default']:.2f} known {c['known']:.2f} x{c['auto-default']/c['known']:.2f} | "
              f"load {os.getloadavg()[0]:.1f}", flush=True)
