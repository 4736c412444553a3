"""``evidence="bayes"``: the plug-in score's Schwarz penalty replaced by the evidence with the
Gaussian's parameters integrated out (:mod:`learner.engines.evidence`), for every class and
for the null, under one proper prior (issue 24; issue 20 item 4).

Why. At 25-45 guidance words the teacher has mostly named one action: EM's meaning counts of
the true (task, guidance) are like (1, 4, 22, 1), and the Schwarz penalty charges each of the
three rare meanings' means D/2 log n = 10 log 28 = 33 nats, as if all n signals had fitted
it. A two-meaning feedback labelling of the same words pays once. Measured on the five runs
of docs/results/frame/evidence: the true hypothesis's fitted log-likelihood beats the wrong
feedback one's by 29-50 nats, the penalties differ by 67-76, and the wrong frame wins. The
evidence charges a mean D/2 log((kappa0 + N_j) / kappa0), the signals it was fitted on.

The prior: ``KAPPA0`` = 1, the unit-information prior (a mean's prior is worth one signal) that
the Schwarz penalty itself approximates at large n (Kass and Wasserman 1995), so at large n
nothing changes but a constant; nu0 = D + 2 and E[Sigma] the pooled covariance (the shrinkage
target the plug-in prior uses), the same for every hypothesis and the null.
"""

from __future__ import annotations

import numpy as np

from parlance.learner.engines import evidence
from parlance.learner.models import gaussian_prior

EVIDENCES = ("schwarz", "bayes")
KAPPA0 = 1.0


def check(evidence_name: str, *, classifier: str, em: str, score: str, fixed, tied: bool) -> None:
    if evidence_name not in EVIDENCES:
        raise ValueError(f"unknown evidence '{evidence_name}': use {' or '.join(EVIDENCES)}")
    if evidence_name == "bayes" and not (classifier == "gaussian" and em == "full"
                                         and score == "batch" and fixed is None and tied):
        raise ValueError("the Bayesian evidence is defined for the tied Gaussian with full EM, "
                         "the batch score and no adapted reused model")


def prior_of(X: np.ndarray, kappa0: float = KAPPA0):
    return evidence.default_prior(*gaussian_prior(X), kappa0)


def scores(X: np.ndarray, log_z: np.ndarray, meanings: np.ndarray,
           kappa0: float | None = None) -> tuple[np.ndarray, float]:
    """Per class the mixture's log evidence at EM's final labels ``meanings`` (c, M, n), and the
    null's exact one, on one scale (``kappa0`` default: KAPPA0, read at the call)."""
    prior = prior_of(X, KAPPA0 if kappa0 is None else kappa0)
    return evidence.cheeseman_stutz(X, log_z, meanings, prior), evidence.null_log_evidence(X, prior)
