"""The prequential score (``score="prequential"``): each learnt signal is scored by the one-step
Gaussian model fitted on the signals *before* it,

    log L_k = sum_i log sum_j p(n_i | j, theta_k(n_1 .. n_{i-1})) z_ij^k,

so a hypothesis gains only by predicting what it has not seen yet, and it needs no penalty
against the null. The terms are summed as the signals arrive (a signal's term never changes
afterwards), from each class's running statistics (:mod:`.statistics`).
"""

from __future__ import annotations

import numpy as np

from parlance.learner import linalg
from parlance.learner.engines.common import logsumexp_meanings
from parlance.learner.models import gaussian_prior
from parlance.learner.posterior.statistics import RunningStatistics


class PrequentialScore:
    """Per class the running sum of the prequential terms, and the null's (one Gaussian for
    every learnt signal, scored the same way)."""

    def __init__(self, null: bool):
        self.null = null
        self.sums = np.zeros(1)
        self.null_sum = 0.0

    def take(self, parent: np.ndarray) -> None:
        self.sums = self.sums[parent]

    def add(self, x: np.ndarray, z: np.ndarray, stats: RunningStatistics, earlier: np.ndarray | None) -> None:
        """Score the new signal ``x`` (its z per class (C, M)) before it joins ``stats``;
        ``earlier`` holds the signals before it (and the reused ones), or None if there are none."""
        terms, null_term = self._terms(x, z, stats, earlier)
        self.sums = self.sums + terms
        self.null_sum += null_term

    def scores(self, signals: np.ndarray, log_z: np.ndarray) -> tuple[np.ndarray, float]:
        """Per class the sum of the terms so far, and the null's (kept as the signals came)."""
        return self.sums, self.null_sum

    def _terms(self, x, z, stats, earlier) -> tuple[np.ndarray, float]:
        """log sum_j p(x | j, theta_before) z_j for every class, and the null's log p(x | theta_before)."""
        if earlier is None:
            return np.zeros(len(z)), 0.0  # no model yet: p(x | j) is the same for every j and hypothesis
        stats.ensure(x, len(z))
        prior_mean, prior_cov = gaussian_prior(earlier)
        mu, cov = stats.params(prior_mean, prior_cov)
        ll = linalg.log_density_at(x - stats.origin, mu, cov[:, 0] if stats.tied else cov)  # (C, M)
        with np.errstate(divide="ignore"):
            a = ll + np.log(z)
        null = 0.0
        if self.null:
            mu0, cov0 = stats.pooled_params(prior_mean, prior_cov)
            null = float(linalg.log_density_at(x - stats.origin, mu0, cov0)[0, 0])
        return logsumexp_meanings(a[:, :, None])[:, 0], null
