"""The stored runs' steps (record.py) scored both ways, the default learner ("schwarz") and
``evidence="bayes"``: the same steps (the default learner's moves and the teacher's words),
belief after every answer.

    python docs/results/frame/evidence/fixed.py steps.npz OUT.csv [KAPPA0] [--variants schwarz,bayes,prequential]

(KAPPA0: learner.posterior.bayes.KAPPA0 for the "bayes" rows, default 1.)

Per run and evidence: answers after 10 at which a wrong task holds q >= 0.9, the first such
answer, the first answer with q(goal) >= 0.9, q(guidance) at the end; per answer in OUT.csv.
"""

from __future__ import annotations

import csv
import sys
import time
from dataclasses import replace

import numpy as np

from parlance.learner.agent import Learner
from parlance.learner.experiments.runner import limit_threads

sys.path.insert(0, __import__("os").path.dirname(__file__))
from record import config_of  # noqa: E402


VARIANTS = {"schwarz": {}, "bayes": {"evidence": "bayes"},
            "prequential": {"score": "prequential", "em": "none"}}


def belief_path(sas, signals, goal, evidence):
    learner = Learner(replace(config_of().learner, **VARIANTS[evidence]))
    rows = []
    for t, ((s, a, s2), x) in enumerate(zip(sas, signals)):
        learner.observe(int(s), int(a), int(s2), x, None)
        q = learner.posterior()
        top = int(np.argmax(q))
        rows.append((t + 1, q[goal], top, q[top], learner.frame_probabilities()["guidance"]))
    return rows


def main(argv):
    limit_threads()
    variants = ("schwarz", "bayes")
    if "--variants" in argv:
        i = argv.index("--variants")
        variants, argv = tuple(argv[i + 1].split(",")), argv[:i] + argv[i + 2:]
    d = np.load(argv[0])
    if len(argv) > 2:
        from parlance.learner.posterior import bayes
        bayes.KAPPA0 = float(argv[2])
    runs = sorted({int(k[1:].split("_")[0]) for k in d.files})
    with open(argv[1], "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["run", "evidence", "answer", "q_goal", "top", "q_top", "q_guidance"])
        for r in runs:
            goal = int(d[f"r{r}_goal"])
            for evidence in variants:
                t0 = time.process_time()
                rows = belief_path(d[f"r{r}_sas"], d[f"r{r}_signals"], goal, evidence)
                cpu = time.process_time() - t0
                for row in rows:
                    out.writerow([r, evidence, row[0], f"{row[1]:.4g}", row[2], f"{row[3]:.4g}", f"{row[4]:.4g}"])
                wrong = [a for a, qg, top, qt, _ in rows if a > 10 and top != goal and qt >= 0.9]
                learnt = next((a for a, qg, *_ in rows if qg >= 0.9), None)
                print(f"run {r} {evidence:8s} wrong-confident answers {len(wrong):3d} first "
                      f"{wrong[0] if wrong else '-'} | q(goal)>=0.9 first {learnt} | q(guidance) end "
                      f"{rows[-1][4]:.3g} | cpu {cpu:.1f}s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
