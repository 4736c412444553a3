"""Is the noise's lost null the prior's doing or Cheeseman-Stutz's? The collapsed variational
bound ELBO(W) = log p(X | W soft counts) + sum W log z + H(W) is a strict LOWER bound of the
exact evidence sum_L p(L | z) p(X | L) (labels and parameters integrated out); where it beats
the exact null, the exact evidence under this prior does too.

    python docs/results/frame/evidence/elbo.py [KAPPA0 ...]
"""

import sys

import numpy as np

from parlance.learner.engines import evidence
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import bayes
from parlance.learner.posterior import TaskPosterior
from parlance.learner.world import default_world

sys.path.insert(0, __import__("os").path.dirname(__file__))
from noise import noise_steps  # noqa: E402

optimal = optimal_actions(default_world())
for kappa0 in [float(a) for a in sys.argv[1:]] or [1.0]:
    for frame in (FEEDBACK, GUIDANCE):
        for seed in range(3):
            tp = noise_steps(TaskPosterior(optimal, frame, start="unambiguous"), seed, 25)
            X = tp.signals
            prior = bayes.prior_of(X, kappa0)
            W = tp._scores()[3].meanings
            log_z = tp._classes.log_z.view
            with np.errstate(invalid="ignore", divide="ignore"):
                elbo = (evidence.tied_log_marginal(X, W, prior)
                        + np.where(W > 0, W * log_z, 0).sum(axis=(1, 2))
                        - np.where(W > 0, W * np.log(W), 0).sum(axis=(1, 2)))
            cs = evidence.cheeseman_stutz(X, log_z, W, prior)
            null = evidence.null_log_evidence(X, prior)
            print(f"kappa0={kappa0} {frame.name:9s} seed {seed}: best class ELBO - null {elbo.max() - null:7.1f}, "
                  f"CS - null {cs.max() - null:7.1f}, classes with ELBO > null {int((elbo > null).sum())}/{len(elbo)}")
