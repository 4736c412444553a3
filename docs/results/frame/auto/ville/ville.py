"""Identical words (separation 0): how far each frame's Bayes factor against the null rises.

    python docs/results/frame/auto/ville/ville.py run feedback 100 60 feedback.csv   # and guidance
    python docs/results/frame/auto/ville/ville.py summary feedback.csv guidance.csv

Run r is `run()` with SyntheticSource(separation=0, seed=1000 + r) and default_rng(1000 + r), the
learner's defaults for the frame inferred. Per answer, BF_f = mean over tasks of L(xi, f, mean
something) / L(mean nothing); a CSV row is one run: the highest log BF_f of each frame and the
answer where it was reached, the highest q(f) and the highest q of any task.

Why: with words that mean nothing the null is the truth, and a score whose hypotheses are
proper sequential forecasters (the prequential one: each answer is predicted before it is seen)
makes each BF_f a nonnegative martingale under it, so Ville's inequality bounds
P(sup_t BF_f >= c) <= 1/c, however good the score. q(f) > 0.9 needs q(f, mean something) > 0.8,
i.e. BF_f >= 8 at null_prior 0.5: a fair score may do so in up to 1/8 of a frame's runs.
"""

from __future__ import annotations

import csv
import math
import sys

import numpy as np

FIELDS = ["run", "sup_log_bf_feedback", "at_feedback", "sup_log_bf_guidance", "at_guidance",
          "max_q_feedback", "max_q_guidance", "max_q_top"]


def one_run(teacher: str, r: int, n: int) -> dict:
    from scipy.special import logsumexp

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, run
    from parlance.learner.teacher import SyntheticSource

    bf = {"feedback": [], "guidance": []}

    def each(learner, step):
        for name, tp in learner.frames.by_frame.items():
            if not tp.n_learnt:
                bf[name].append(0.0)
                continue
            a, null = tp.log_likelihood(), float(np.max(tp.null_log_likelihood()))
            bf[name].append(float(logsumexp(a) - np.log(len(a)) - null))

    res = run(RunConfig(LearnerConfig(frame="auto"), iterations=n, teacher_frame=teacher),
              SyntheticSource(separation=0.0, seed=1000 + r), np.random.default_rng(1000 + r),
              each_step=each)
    row = {"run": r, "max_q_top": f"{res.q_top.max():.4g}"}
    for name, values in bf.items():
        row[f"sup_log_bf_{name}"] = f"{max(values):.4f}"
        row[f"at_{name}"] = int(np.argmax(values)) + 1
        row[f"max_q_{name}"] = f"{res.q_frames[name].max():.4g}"
    return row


def summary(paths: list[str]) -> None:
    rows = [row for p in paths for row in csv.DictReader(open(p))]
    sups = [float(row[f"sup_log_bf_{f}"]) for row in rows for f in ("feedback", "guidance")]
    print(f"{len(rows)} runs, {len(sups)} frame-runs")
    print("| c | frame-runs with sup BF >= c | share | Ville's bound 1/c |\n|---|---|---|---|")
    for c in (2, 4, 8, 16, 32, 64, 128, 256):
        k = sum(s >= math.log(c) for s in sups)
        print(f"| {c} | {k} | {k / len(sups):.3f} | {1 / c:.3f} |")
    frames = [max(float(row["max_q_feedback"]), float(row["max_q_guidance"])) for row in rows]
    print(f"runs with some q(frame) > 0.9: {sum(q > 0.9 for q in frames)} of {len(rows)}; "
          f"highest q(frame) {max(frames):.3f}; highest q(task) {max(float(r['max_q_top']) for r in rows):.3f}")


if __name__ == "__main__":
    if sys.argv[1] == "run":
        teacher, runs, n, out = sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
        with open(out, "w", newline="") as f:
            w = csv.DictWriter(f, FIELDS)
            w.writeheader()
            for r in range(runs):
                w.writerow(one_run(teacher, r, n))
                f.flush()
    else:
        summary(sys.argv[2:])
