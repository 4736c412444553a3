"""Full EM (gaussian.em_scores) of a reference commit's learner/engines/gaussian.py against this
tree's, in one process and interleaved, on the inputs of the bench's timed steps (every 5th step
of the windows `parlance bench learner` times for m = 50 and 100): on a loaded machine the two
see the same load, which alternate processes do not. CPU time; the outputs are checked equal.

    git archive d1719a9 learner | tar -x -C /tmp/ref-d1719a9
    OMP_NUM_THREADS=1 .venv/bin/python docs/results/emspeed/inprocess.py /tmp/ref-d1719a9 10
"""
import importlib.util
import pathlib
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from parlance.learner.agent import Learner
from parlance.learner.bench import _refresh_gap, teaching_history
from parlance.learner.engines import gaussian as new
from parlance.learner.frames import FEEDBACK
from parlance.learner.posterior import TaskPosterior

path = pathlib.Path(sys.argv[1]) / "learner" / "engines" / "gaussian.py"
spec = importlib.util.spec_from_file_location("reference_gaussian", path)
ref = importlib.util.module_from_spec(spec)
sys.modules["reference_gaussian"] = ref
spec.loader.exec_module(ref)
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 10
windows = [(51, 100), (101, 150)]

with threadpool_limits(1):
    steps, _ = teaching_history(100 + _refresh_gap(100) + 1)
    posterior = TaskPosterior(Learner().optimal, FEEDBACK, em="full", score="batch")
    inputs = {}
    for i, step in enumerate(steps):
        posterior.add_step(*step)
        n = i + 1
        if any(lo <= n <= hi for lo, hi in windows) and n % 5 == 0:
            plugin = posterior._plugin
            data = plugin._data(posterior.signals, posterior._origin, n)
            log_z = posterior._classes.log_z.view.copy()
            starts = plugin.starts.of(log_z)
            inputs[n] = (data, log_z, posterior._weights.view.copy(), (starts[0].copy(), None))

    def run(module, n):
        data, log_z, weights, starts = inputs[n]
        return module.em_scores(data, log_z, weights.copy(), tied=True, starts=starts)

    times = {n: ([], []) for n in inputs}
    for r in range(repeats):
        for n in inputs:
            a = time.process_time(); got_ref = run(ref, n); times[n][0].append(time.process_time() - a)
            a = time.process_time(); got_new = run(new, n); times[n][1].append(time.process_time() - a)
            if r == 0:
                assert all(np.array_equal(x, y) for x, y in zip(got_ref[:2], got_new[:2]))
                assert got_ref[2] == got_new[2]
for n, (t_ref, t_new) in times.items():
    print(f"n={n:3d} classes={len(inputs[n][1])}  reference {np.median(t_ref) * 1e3:6.2f} ms  "
          f"this tree {np.median(t_new) * 1e3:6.2f} ms  x{np.median(t_new) / np.median(t_ref):.3f}")
for lo, hi in windows:
    ns = [n for n in times if lo <= n <= hi]
    a = np.mean([np.median(times[n][0]) for n in ns]) * 1e3
    b = np.mean([np.median(times[n][1]) for n in ns]) * 1e3
    print(f"bench window m={lo - 1} (n = {lo}-{hi}): reference {a:.2f} ms, this tree {b:.2f} ms, x{b / a:.3f}")
