"""Gaussian EM to convergence for a few classes with a tied covariance: what the robot reports
of the teacher (:mod:`learner.posterior.reliability`) reads the most likely classes' meanings
from it, after every answer.

The tied engine's M- and E-steps (:func:`.gaussian.tied_engine`: the covariance by Woodbury
from one shared D x D inverse, the same penalised evidence, EM's test on it) written for a
stack of a few classes: the engine's machinery for hundreds of classes (deferred scores,
indexing the active ones) costs more than the arithmetic of one class, an iteration a third
of the engine's. The numbers are the engine's to rounding (tests/learner/test_reliability.py).
"""

from __future__ import annotations

import numpy as np


def converge(data, log_z: np.ndarray, weights: np.ndarray, score: np.ndarray, tol: float,
             max_iter: int) -> np.ndarray:
    """p(meaning | signal) (c, M, n) where EM stops that goes on from ``weights`` (c, M, n), the
    E-step of a fit whose penalised evidence was ``score`` (c,): a class stops once it moves by
    less than ``tol``, or after ``max_iter`` more iterations (as :func:`.gaussian.em_scores`).
    ``data``: a :class:`.gaussian.GaussianData` without fixed signals."""
    X, m0, psi, kappa, nu = data.X, data.centre, data.prior_cov, data.kappa, data.nu
    n, d = X.shape
    M = data.n_meanings
    T = X.T @ X if data.scatter is None else data.scatter
    B = nu * psi + M * kappa * np.outer(m0, m0) + T
    inv, logdet_b = np.linalg.inv(B), np.linalg.slogdet(B)[1]
    Xt, T_flat, psi_flat, kappa_m0 = X.T, T.ravel(), psi.ravel(), kappa * m0
    diagonal = (slice(None), np.arange(M), np.arange(M))

    def fit(W, lz):   # the M-step on W, then the E-step: (the next weights, the score)
        N = W.sum(axis=2)                                          # (c, M)
        w = N + kappa
        mu = (W @ X + kappa_m0) / w[:, :, None]                    # (c, M, D)
        V = mu @ inv                                               # B^-1 mu_j
        K = -(V @ mu.transpose(0, 2, 1))
        K[diagonal] += 1.0 / w
        s = nu + N.sum(axis=1)
        precision = (inv + V.transpose(0, 2, 1) @ np.linalg.solve(K, V)) * s[:, None, None]
        logdet = logdet_b + np.log(w).sum(axis=1) + np.linalg.slogdet(K)[1] - d * np.log(s)
        b = mu @ precision
        joint = b @ Xt - 0.5 * (b * mu).sum(axis=2)[:, :, None] + lz
        top = joint.max(axis=1, keepdims=True)
        e = np.exp(joint - top)
        total = e.sum(axis=1, keepdims=True)
        r = mu - m0                                                # the prior (tied: Σ once)
        c = len(W)
        score = ((np.log(total) + top).sum(axis=(1, 2))
                 - 0.5 * ((precision.reshape(c, -1) @ T_flat) + n * (logdet + d * np.log(2 * np.pi)))
                 - 0.5 * kappa * ((r @ precision) * r).sum(axis=(1, 2))
                 - 0.5 * nu * (logdet + precision.reshape(c, -1) @ psi_flat))
        return e / total, score

    meanings, out = weights, weights.copy()
    active = np.arange(len(weights))
    for _ in range(max_iter):
        nxt, new = fit(meanings, log_z)
        going = np.abs(new - score) >= tol
        out[active[~going]] = nxt[~going]
        if not going.any():
            return out
        active, meanings, score, log_z = active[going], nxt[going], new[going], log_z[going]
    out[active] = meanings
    return out
