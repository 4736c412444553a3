"""Every step's full-EM result (log-likelihoods, null, and the engine's scores, null, meanings,
weights, iterations) on 5 of the bench's seeded histories, hashed: run it in two trees and diff.

    OMP_NUM_THREADS=1 .venv/bin/python docs/results/emspeed/emsteps.py > emsteps-<commit>.txt
"""
import hashlib, sys, numpy as np
from threadpoolctl import threadpool_limits
from parlance.learner.bench import teaching_history
from parlance.learner.agent import Learner
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.posterior import TaskPosterior
threadpool_limits(1)
optimal = Learner().optimal
dig = lambda a: hashlib.sha256(np.ascontiguousarray(np.asarray(a, float)).tobytes()).hexdigest()[:16]
cases = [("fb", FEEDBACK, 0, 260, {}), ("fb7", FEEDBACK, 7, 200, {}), ("gd", GUIDANCE, 0, 160, {}),
         ("fb-unamb", FEEDBACK, 3, 150, dict(start="unambiguous")), ("gd-unamb", GUIDANCE, 4, 120, dict(start="unambiguous"))]
only = sys.argv[1].split(",") if len(sys.argv) > 1 else None
for name, frame, seed, n, opts in cases:
    if only and name not in only: continue
    steps, _ = teaching_history(n, seed=seed, frame=frame)
    tp = TaskPosterior(optimal, frame, em="full", score="batch", **opts)
    h = hashlib.sha256()
    for s in steps:
        tp.add_step(*s)
        ll = tp.log_likelihood()
        em = tp._scores()[3]
        parts = [ll, tp.null_log_likelihood()]
        if em is not None:
            parts += [em.scores, [em.null], em.meanings, em.weights, em.em_iterations]
        h.update("".join(dig(p) for p in parts).encode())
    print(name, h.hexdigest()[:16], flush=True)
