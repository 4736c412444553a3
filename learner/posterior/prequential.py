"""The prequential score (``score="prequential"``): each learnt signal is scored by the one-step
Gaussian model fitted on the signals *before* it,

    log L_k = sum_i log sum_j p(n_i | j, theta_k(n_1 .. n_{i-1})) z_ij^k,

so a hypothesis gains only by predicting what it has not seen yet, and it needs no penalty
against the null. The terms are summed as the signals arrive (a signal's term never changes
afterwards), from each class's running statistics (:mod:`.statistics`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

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
        if stats.low_rank:
            ll = low_rank_log_densities(x, stats, prior_mean, prior_cov)
        else:
            mu, cov = (stats.tied_params if stats.tied else stats.params)(prior_mean, prior_cov)
            ll = linalg.log_density_at(x - stats.origin, mu, cov)  # (C, M)
        with np.errstate(divide="ignore"):
            a = ll + np.log(z)
        null = 0.0
        if self.null:
            mu0, cov0 = stats.pooled_params(prior_mean, prior_cov)
            if stats.low_rank:  # one Gaussian: one triangular solve, not the loop over rows
                L = np.linalg.cholesky(cov0[0, 0])
                y = solve_triangular(L, x - stats.origin - mu0[0, 0], lower=True, check_finite=False)
                null = float(-0.5 * (y @ y + 2.0 * np.log(np.diagonal(L)).sum() + x.size * np.log(2 * np.pi)))
            else:
                null = float(linalg.log_density_at(x - stats.origin, mu0, cov0)[0, 0])
        return logsumexp_meanings(a[:, :, None])[:, 0], null


def low_rank_log_densities(x: np.ndarray, stats: RunningStatistics, prior_mean: np.ndarray,
                           prior_cov: np.ndarray) -> np.ndarray:
    """log N(x | mu_cj, Sigma_c) (C, M) of tied meanings from the pooled scatter, without a
    (C, D, D) stack: (nu + n) Sigma_c = A - U_c U_c^T, A = nu Psi + sum_i r_i r_i^T + M kappa
    m0 m0^T the same for every class and U_c's columns sqrt(N_j + kappa) mu_j, so one Cholesky
    of A and, per class, the Woodbury identity and the determinant lemma on M x M matrices."""
    N, S, _ = stats.stats
    n, _, scatter = stats.pooled
    m0, kappa = prior_mean - stats.origin, stats.kappa
    C, M, D = S.shape
    L = np.linalg.cholesky(stats.nu * prior_cov + scatter + M * kappa * np.outer(m0, m0))
    root = np.sqrt(N + kappa)[..., None]
    U = (S + kappa * m0) / root                                   # columns of U_c, (C, M, D)
    V = solve_triangular(L, U.reshape(-1, D).T, lower=True, check_finite=False).T.reshape(C, M, D)
    Y = solve_triangular(L, x - stats.origin, lower=True, check_finite=False) - V / root
    G = np.eye(M) - V @ V.transpose(0, 2, 1)                      # I - U^T A^-1 U
    P = V @ Y.transpose(0, 2, 1)                                  # (C, l, j): V_l . y_j
    quad = (Y * Y).sum(axis=-1) + (P * np.linalg.solve(G, P)).sum(axis=1)
    s = stats.nu + n
    logdet = 2.0 * np.log(np.diagonal(L)).sum() + np.linalg.slogdet(G)[1] - D * np.log(s)
    return -0.5 * (s * quad + logdet[:, None] + D * np.log(2 * np.pi))
