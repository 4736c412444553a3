"""The frame-known curves with the prequential score (score=prequential, em=none), the fair
reference for closed-prequential's ratios: per run the first answer with q(ξ*) > 0.9.

    python docs/results/frame/evidence/known_prequential.py OUT.csv RUNS
"""

import csv
import sys
from dataclasses import replace

import numpy as np

from parlance.learner.experiments.runner import curve_run, limit_threads
from parlance.learner.experiments.specs import EXPERIMENTS

limit_threads()
from parlance.speech.source import simulation_source  # noqa: E402

out, runs = sys.argv[1], int(sys.argv[2])
source = simulation_source(None, progress=False)
curves = {c.label: c for c in EXPERIMENTS["frame"].curves}
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["frame", "run", "first_q_true_above_0.9", "wrong_confident_after10"])
    for frame in ("guidance", "feedback"):
        base = curves[f"{frame}, frame known: q(ξ*)"].config
        config = replace(base, learner=replace(base.learner, score="prequential", em="none"))
        firsts = []
        for r in range(runs):
            res = curve_run(config, source, 0, r, key=base)
            hit = np.flatnonzero(res.q_true > 0.9)
            first = int(hit[0]) + 1 if len(hit) else ""
            wrong = int(((res.top_goal != res.goal) & (res.q_top >= 0.9))[10:].sum())
            w.writerow([frame, r, first, wrong])
            f.flush()
            firsts.append(first if first != "" else np.inf)
        print(frame, "known, prequential: median answers to q(ξ*) > 0.9", np.median(firsts),
              f"({np.isfinite(firsts).sum()}/{runs} got there)", flush=True)
