"""Running sufficient statistics per class, for the one-step Gaussian models.

The paper's one step (``em="none"``) fits theta once from z, and the prequential score fits it
on the signals before each one: both need only each class's weighted sums (N, S, SS) of the
learnt signals, so a step costs the same however long the history. They are kept relative to
an origin (the first signal seen), which keeps the sums of x x^T well conditioned; log
densities do not depend on the origin.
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
        N, S, SS = np.zeros((1, m)), np.zeros((1, m, d)), np.zeros((1, m, d, d))
        if self.fixed is not None:
            Xf, Wf = self.fixed[0] - self.origin, self.fixed[1]
            N, S, SS = N + Wf.sum(0), S + Wf.T @ Xf, SS + np.einsum("ij,id,ie->jde", Wf, Xf, Xf)
        self.stats = tuple(np.repeat(a, n_classes, 0) for a in (N, S, SS))

    def add(self, x: np.ndarray, w: np.ndarray) -> None:
        """One learnt signal ``x`` with weights ``w`` (classes, M)."""
        self.ensure(x, len(w))
        N, S, SS = self.stats
        r = x - self.origin
        N += w
        S += w[:, :, None] * r
        SS += w[:, :, None, None] * np.outer(r, r)

    def params(self, prior_mean: np.ndarray, prior_cov: np.ndarray):
        """One-step means and covariances (relative to the origin) of every class's meanings."""
        return gaussian_params(*self.stats, prior_mean - self.origin, prior_cov,
                               self.kappa, self.nu, self.tied)

    def pooled_params(self, prior_mean: np.ndarray, prior_cov: np.ndarray):
        """One Gaussian for every signal (the null's): the sums over meanings, of any class."""
        N, S, SS = (s[:1].sum(axis=1, keepdims=True) for s in self.stats)
        return gaussian_params(N, S, SS, prior_mean - self.origin, prior_cov,
                               self.kappa, self.nu, True)
