"""noise.py's check for the existing prequential score (score="prequential", em="none"), which
scores each signal by the model of the signals before it (no label chosen in sample), and the
same for the frame posterior (both frames, one null).

    python docs/results/frame/evidence/noise_prequential.py [SEEDS]
"""

import sys

import numpy as np

from parlance.learner.frame_posterior import FramePosterior
from parlance.learner.frames import FEEDBACK, FRAMES, GUIDANCE
from parlance.learner.posterior import TaskPosterior

sys.path.insert(0, __import__("os").path.dirname(__file__))
from noise import noise_steps, optimal  # noqa: E402

seeds = range(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
options = dict(start="unambiguous", score="prequential", em="none")
for frame in (FEEDBACK, GUIDANCE, None):
    null = {10: [], 25: [], 50: []}
    for seed in seeds:
        tp = (TaskPosterior(optimal, frame, **options) if frame is not None
              else FramePosterior(optimal, FRAMES, **options))
        noise_steps(tp, seed, 50, lambda t, tp: t in null and null[t].append(tp.null_probability()))
    name = frame.name if frame is not None else "auto"
    print(f"prequential {name:9s} q(null) median over {len(seeds)} seeds at n=10/25/50: "
          + " ".join(f"{np.median(v):.3g}" for v in null.values()), flush=True)
