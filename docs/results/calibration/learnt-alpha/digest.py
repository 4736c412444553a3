"""Issue 20's mistake targets with the teacher's error rate learnt in the score (a report).

    parlance simulate --mistakes 0.1 --iterations 300 --learn-reliability --runs 100 --seed 1218 --jobs 1 --json m10.json
    parlance simulate --mistakes 0.2 --iterations 300 --learn-reliability --runs 100 --seed 1218 --jobs 1 --json m20.json
    python docs/results/calibration/learnt-alpha/digest.py m10.json m10.csv   # and m20

Runs 0-99 are those of calibration/targets' mistakes10 / mistakes20 cases (same seed, same
SeedSequence children), there with the rates fixed. One CSV row a run: first answer with
q(goal) > 0.9, confident steps after answer 10, of them on the taught task, whether it flipped.
"""

import csv
import json
import sys

import numpy as np

from parlance.learner import calibration

d = json.load(open(sys.argv[1]))
q_true, q_top, top = (np.array(d[k]) for k in ("q_true", "q_top", "top_goal"))
right = top == np.array(d["goals"])[:, None]
flips = calibration.flips(q_top, right)
with open(sys.argv[2], "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["run", "goal", "first_above_0.9", "confident_steps_after10", "right_confident_steps_after10", "flip"])
    for r in range(len(q_true)):
        above = q_true[r] > calibration.LEVEL
        conf = q_top[r, calibration.AFTER:] >= calibration.LEVEL
        w.writerow([r, d["goals"][r], int(above.argmax()) + 1 if above.any() else "", int(conf.sum()),
                    int((conf & right[r, calibration.AFTER:]).sum()), int(flips[r])])
