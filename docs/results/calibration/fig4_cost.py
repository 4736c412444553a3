"""CPU seconds of fig4's runs 0-1 per classifier, fresh takes against replayed, one process.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python docs/results/calibration/fig4_cost.py
"""
import time, sys
from parlance.learner.experiments.runner import curve_run, limit_threads
from parlance.learner.experiments.specs import EXPERIMENTS
from parlance.speech.source import simulation_source
from threadpoolctl import threadpool_limits
limit_threads()
fresh = simulation_source(None, progress=False)
shipped = simulation_source("shipped", replay=True, progress=False)
with threadpool_limits(1):
    for c in EXPERIMENTS["fig4"].curves:
        for name, src in (("fresh", fresh), ("replayed", shipped)):
            for r in (0, 1):
                t = time.process_time(); curve_run(c.config, src, 0, r)
                print(f"{c.label:20s} {name:8s} run {r}: {time.process_time()-t:6.1f} CPU s", flush=True)
