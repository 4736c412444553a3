"""Fixed share's rate compared on fixed data: the steps of the default learner's own runs, scored
again with each rate (the standard: variants on the same data before the closed loop).

    python docs/results/frame/auto/share/fixed.py feedback 20 100 0,0.01,0.003,0.001 > feedback.jsonl
    python docs/results/frame/auto/share/fixed.py guidance 20 100 0,0.01,0.003,0.001 > guidance.jsonl
    python docs/results/frame/auto/share/fixed.py feedback:40,guidance 20 150 0,0.01,0.003,0.001 > switch.jsonl
    python docs/results/frame/auto/share/summary.py feedback.jsonl guidance.jsonl switch.jsonl

Run r is run r of `parlance simulate --frame auto --teacher-frame TEACHER --runs 20 --seed 0`
(the simulation set, fresh takes) under the learner's defaults; its steps are then replayed into
a learner with each rate. One JSON line a run: per rate the first answer with q(goal) > 0.9,
the answers after 10 where a wrong task has q >= 0.9, whether it ends so, q(goal) and q(frame)
at the end.
"""
import sys, json, argparse
import numpy as np
from parlance.learner.agent import LearnerConfig, Learner
from parlance.learner.simulation import run, RunConfig
from parlance.learner.cli import _source
teacher, runs, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rates = [float(x) for x in sys.argv[4].split(",")]
source = _source(argparse.Namespace(speech_dir=None, replay=False, synthetic=None))
out = []
for r in range(runs):
    steps = []
    res = run(RunConfig(LearnerConfig(frame="auto"), iterations=n, teacher_frame=teacher), source,
              np.random.default_rng(np.random.SeedSequence(0).spawn(runs)[r]), each_step=lambda l, s: steps.append(s))
    row = {"run": r, "goal": res.goal}
    for g in rates:
        L = Learner(LearnerConfig(frame="auto", frame_switch=g))
        qg, qtop, top = [], [], []
        for s in steps:
            L.observe(*s)
            q = L.posterior(); qg.append(float(q[res.goal])); top.append(int(q.argmax())); qtop.append(float(q.max()))
        qg, qtop, top = map(np.array, (qg, qtop, top))
        row[str(g)] = {"first": int(np.argmax(qg > 0.9)) + 1 if (qg > 0.9).any() else None,
                       "wrong_after10": int(((qtop >= 0.9) & (top != res.goal))[10:].sum()),
                       "end_wrong": bool(qtop[-1] >= 0.9 and top[-1] != res.goal), "q_end": qg[-1],
                       "frame_end": L.frame_probabilities()}
    out.append(row); print(json.dumps(row), flush=True)
