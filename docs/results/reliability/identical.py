"""Seeded simulated runs (simulate's seeds), printed as hashes of every per-answer array: run in
two trees (main, and main with the reliability) to show that their runs are bit-identical.

    .venv/bin/python docs/results/reliability/identical.py > identical.txt
"""
import hashlib
import sys

import numpy as np

import parlance.learner
from parlance.learner.agent import LearnerConfig
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SyntheticSource
from parlance.speech.source import simulation_source

print(parlance.learner.__file__, file=sys.stderr)
h = lambda a: hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]
seeds = np.random.SeedSequence(0).spawn(3)
cases = [("feedback m0.2 speech", RunConfig(LearnerConfig(), iterations=60, mistakes=0.2), "speech"),
         ("guidance buttons0.3 synthetic", RunConfig(LearnerConfig(frame="guidance"), iterations=60,
                                                     mistakes=0.1, buttons=0.3), "synthetic")]
for name, config, src in cases:
    source = simulation_source(None, progress=False) if src == "speech" else SyntheticSource(separation=4.0)
    for r, s in enumerate(seeds):
        res = run(config, source, np.random.default_rng(s))
        print(name, r, res.goal, h(res.q_true), h(res.q_top), h(res.top_goal), h(res.q_unknown), h(res.actions))
