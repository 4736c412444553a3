"""Batched small-matrix algebra for many Gaussians at once (numpy has no batched triangular solve)."""

from __future__ import annotations

import numpy as np


def precision_logdet(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse and log-determinant of a stack of SPD matrices (..., D, D), via Cholesky."""
    if cov.ndim == 2:
        return _precision_logdet_one(cov)
    shape = cov.shape
    d = shape[-1]
    L = np.linalg.cholesky(cov.reshape(-1, d, d))
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    inv = np.zeros_like(L)  # L^-1 by forward substitution, one row at a time for all matrices
    diag = np.diagonal(L, axis1=1, axis2=2)
    for k in range(d):
        row = -(L[:, k : k + 1, :k] @ inv[:, :k, :])[:, 0, :] if k else np.zeros((len(L), d))
        row[:, k] += 1.0
        inv[:, k, :] = row / diag[:, k, None]
    precision = np.matmul(inv.transpose(0, 2, 1), inv)
    return precision.reshape(shape), logdet.reshape(shape[:-2])


def _precision_logdet_one(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One matrix (a step's shared B of the tied engine, the null's covariance): the stack's
    operations on the same values without the stack's views, in half the time (the same
    numbers bit for bit, tests/learner/test_engine_speed.py)."""
    d = cov.shape[-1]
    L = np.linalg.cholesky(cov)
    diag = np.diagonal(L)
    logdet = 2.0 * np.log(diag).sum()
    inv = np.zeros_like(L)
    inv[0, 0] = 1.0 / diag[0]
    for k in range(1, d):
        row = -(L[k, :k] @ inv[:k])
        row[k] += 1.0
        np.divide(row, diag[k], out=inv[k])
    return inv.T @ inv, logdet


def quadratic_features(X: np.ndarray) -> np.ndarray:
    """Phi(x) = [1, x, x_i x_j (i <= j)]: Gaussian log-densities and weighted sufficient
    statistics of all signals both become one matrix product with Phi."""
    n, d = X.shape
    iu, ju = np.triu_indices(d)
    return np.concatenate([np.ones((n, 1)), X, X[:, iu] * X[:, ju]], axis=1)


def unpack_statistics(stats: np.ndarray, d: int):
    """(..., P) sums of w * Phi(x) -> N (...), S (..., D), SS (..., D, D)."""
    iu, ju = np.triu_indices(d)
    N = stats[..., 0]
    S = stats[..., 1 : 1 + d]
    SS = np.empty(stats.shape[:-1] + (d, d))
    SS[..., iu, ju] = stats[..., 1 + d :]
    SS[..., ju, iu] = stats[..., 1 + d :]
    return N, S, SS


def log_density_coefficients(mu: np.ndarray, precision: np.ndarray, logdet: np.ndarray) -> np.ndarray:
    """Theta such that Theta @ Phi(x) = log N(x | mu, precision^-1), for a stack of Gaussians."""
    d = mu.shape[-1]
    iu, ju = np.triu_indices(d)
    pmu = (precision @ mu[..., None])[..., 0]
    const = (mu * pmu).sum(axis=-1) + logdet + d * np.log(2 * np.pi)
    quad = precision[..., iu, ju] * np.where(iu == ju, 1.0, 2.0)
    return -0.5 * np.concatenate([const[..., None], -2.0 * pmu, quad], axis=-1)


def log_density_at(x: np.ndarray, mu: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """log N(x | mu, cov) of one point under a stack of Gaussians (..., D): Cholesky and one
    forward substitution, no inverse (the prequential score's whole cost). ``cov`` is one
    covariance per mean (..., D, D), or, for means (C, M, D) whose M share one (tied meanings),
    (C, D, D): each is then factored once, not M times (the same factors, so the same bits)."""
    shape = mu.shape[:-1]
    d = mu.shape[-1]
    if cov.ndim == mu.ndim:
        L = np.repeat(np.linalg.cholesky(cov), mu.shape[-2], axis=0)
    else:
        L = np.linalg.cholesky(cov.reshape(-1, d, d))
    r = (x - mu).reshape(-1, d)
    y = np.empty_like(r)
    for k in range(d):
        y[:, k] = (r[:, k] - np.einsum("bi,bi->b", L[:, k, :k], y[:, :k])) / L[:, k, k]
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    out = -0.5 * ((y * y).sum(axis=1) + logdet + d * np.log(2 * np.pi))
    return out.reshape(shape)
