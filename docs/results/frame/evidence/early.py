"""Median q(the teacher's frame) at answers 5..40, default (BASELINE) against bayes (closed/).

    python docs/results/frame/evidence/early.py [FOLDER LABEL]   # default: closed bayes
"""

import csv
import sys

import numpy as np

BASELINE = "/work/main/docs/results/frame/fresh/runs.csv"


def load(path):
    rows = {}
    for r in csv.DictReader(open(path, newline="")):
        rows.setdefault(r["curve"], []).append([float(r[k]) for k in r if k.startswith("q")])
    return {k: np.array(v) for k, v in rows.items()}


here = __import__("os").path.dirname(__file__) or "."
folder, label = sys.argv[1:3] if len(sys.argv) > 2 else (f"{here}/closed", "bayes")
for curve in ("feedback, frame inferred: q(feedback)", "guidance, frame inferred: q(guidance)"):
    print(curve)
    for name, data in (("default", load(BASELINE)), (label, load(f"{folder}/runs.csv"))):
        v = data[curve]
        print(f"  {name:8s} median at answers 5/10/15/20/30/40:",
              " ".join(f"{np.median(v[:, t - 1]):.3g}" for t in (5, 10, 15, 20, 30, 40)),
              "| runs with q < 0.1 at some answer in 5..40:", int((v[:, 4:40] < 0.1).any(axis=1).sum()))
