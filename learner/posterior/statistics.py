"""Running sufficient statistics per class, for the one-step Gaussian models.

The paper's one step (``em="none"``) fits theta once from z, and the prequential score fits it
on the signals before each one: both need only each class's weighted sums (N, S, SS) of the
learnt signals, so a step costs the same however long the history. They are kept relative to
an origin (the first signal seen), which keeps the sums of x x^T well conditioned; log
densities do not depend on the origin.

SS is symmetric to the bit (w r_a r_b = w r_b r_a) when every term is a learnt signal's, so
with tied meanings and no reused signals it is kept as its upper triangle (``packed``): half
the memory and arithmetic of a step, the same numbers. A reused session's sums (an einsum)
are not symmetric to the bit, so they keep the full matrices.

With ``low_rank`` (tied meanings; the frame-inferred learner sets it) no class keeps an SS at
all: every signal's weights sum to one over meanings, so sum_j SS_j is the same sum of r r^T
for every class, kept once (``pooled``), and a class's scatter is that less a rank-M term of its
means (:func:`learner.posterior.prequential.low_rank_log_densities`). The same numbers up to
rounding, not to the bit.
"""

from __future__ import annotations

import numpy as np

from parlance.learner.models import gaussian_params


class RunningStatistics:
    """Per class the sums (N, S, SS) of w, w x and w x x^T from the origin, the reused session's
    labelled signals ``fixed`` included."""

    def __init__(self, n_meanings: int, fixed: tuple[np.ndarray, np.ndarray] | None,
                 kappa: float, nu: float, tied: bool):
        self.n_meanings, self.fixed = n_meanings, fixed
        self.kappa, self.nu, self.tied = kappa, nu, tied
        self.packed = tied and fixed is None
        self.low_rank = False  # set before the first signal, with tied meanings (above)
        self.pooled: tuple[float, np.ndarray, np.ndarray] | None = None  # n, sum r, sum r r^T
        self.stats: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.origin: np.ndarray | None = None

    def take(self, parent: np.ndarray) -> None:
        if self.stats is not None:
            self.stats = tuple(s[parent] for s in self.stats)

    def ensure(self, x: np.ndarray, n_classes: int) -> None:
        if self.stats is not None:
            return
        self.origin = (self.fixed[0][0] if self.fixed is not None else x).copy()
        m, d = self.n_meanings, x.size
        self.packed = self.packed and not self.low_rank  # low_rank keeps no per-class SS
        self._upper = np.triu_indices(d)
        N, S = np.zeros((1, m)), np.zeros((1, m, d))
        SS = np.zeros((1, m, len(self._upper[0])) if self.packed else (1, m, d, d))
        if self.fixed is not None:
            Xf, Wf = self.fixed[0] - self.origin, self.fixed[1]
            N, S, SS = N + Wf.sum(0), S + Wf.T @ Xf, SS + np.einsum("ij,id,ie->jde", Wf, Xf, Xf)
        if self.low_rank:
            self.pooled = (float(N.sum()), S.sum(axis=(0, 1)), SS.sum(axis=(0, 1)))
            SS = np.zeros((1, m, 0))
        self.stats = tuple(np.repeat(a, n_classes, 0) for a in (N, S, SS))

    def add(self, x: np.ndarray, w: np.ndarray) -> None:
        """One learnt signal ``x`` with weights ``w`` (classes, M)."""
        self.ensure(x, len(w))
        N, S, SS = self.stats
        r = x - self.origin
        N += w
        S += w[:, :, None] * r
        if self.low_rank:
            n, s, ss = self.pooled
            self.pooled = (n + 1.0, s + r, ss + np.outer(r, r))
        elif self.packed:
            SS += w[:, :, None] * (r[self._upper[0]] * r[self._upper[1]])
        else:
            SS += w[:, :, None, None] * np.outer(r, r)

    def params(self, prior_mean: np.ndarray, prior_cov: np.ndarray):
        """One-step means and covariances (relative to the origin) of every class's meanings."""
        if self.packed:
            mu, cov = self.tied_params(prior_mean, prior_cov)
            return mu, np.broadcast_to(cov[:, None], mu.shape + mu.shape[-1:])
        return gaussian_params(*self.stats, prior_mean - self.origin, prior_cov,
                               self.kappa, self.nu, self.tied)

    def tied_params(self, prior_mean: np.ndarray, prior_cov: np.ndarray):
        """Means (C, M, D) and each class's one covariance (C, D, D), with tied meanings: the
        arithmetic of :func:`learner.models.gaussian_params` on the upper triangles."""
        if not self.packed:
            mu, cov = self.params(prior_mean, prior_cov)
            return mu, cov[:, 0]
        N, S, SS = self.stats
        m0, kappa, iu, ju = prior_mean - self.origin, self.kappa, *self._upper
        mu = (S + kappa * m0) / (N + kappa)[..., None]
        scatter = np.take(mu, iu, axis=-1)  # mu_a mu_b (take: much faster than indexing)
        scatter *= np.take(mu, ju, axis=-1)
        scatter *= -(N + kappa)[..., None]
        scatter += SS
        scatter += (kappa * np.outer(m0, m0))[iu, ju]
        cov = self._unpack(scatter.sum(axis=-2))
        cov = (self.nu * prior_cov + cov) / (self.nu + N.sum(axis=-1))[..., None, None]
        return mu, cov

    def pooled_params(self, prior_mean: np.ndarray, prior_cov: np.ndarray):
        """One Gaussian for every signal (the null's): the sums over meanings, of any class."""
        if self.low_rank:
            n, s, ss = self.pooled
            N, S, SS = np.array([[n]]), s[None, None], ss[None, None]
        else:
            N, S, SS = (s[:1].sum(axis=1, keepdims=True) for s in self.stats)
        if self.packed:
            SS = self._unpack(SS)
        return gaussian_params(N, S, SS, prior_mean - self.origin, prior_cov,
                               self.kappa, self.nu, True)

    def _unpack(self, upper: np.ndarray) -> np.ndarray:
        iu, ju = self._upper
        full = np.empty(upper.shape[:-1] + (len(self.origin),) * 2)
        full[..., iu, ju] = upper
        full[..., ju, iu] = upper
        return full
