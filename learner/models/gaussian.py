"""The Gaussian instruction model (the paper's classifier, III-A.4) and its conjugate prior.

The helpers work on stacks of Gaussians (leading axes: classes, meanings) so that the
vectorised engine (:mod:`learner.engines.gaussian`) and the one-model reference share them.
"""

from __future__ import annotations

import numpy as np


FLOOR = 0.1  # of the signals' average centred variance, added to the prior's diagonal


def gaussian_prior(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shrinkage target: the pooled mean and covariance of all signals, whatever their labels.

    It does not depend on any labelling, so every hypothesis is shrunk towards the same thing.
    It is a full matrix because speech signals are strongly correlated across base words (a
    long or loud word is far from all of them). The floor, a tenth of the signals' average
    centred variance, keeps it positive definite and on the signals' own scale from the second
    signal on; it depends on the spread alone, so shifting every feature changes nothing. (One
    signal, or identical ones, have no spread: the floor is then 0.1 in the features' units.)
    Measured on Fig. 4's 20 Gaussian runs (docs/design.md): a thousandth of the spread needed a
    median of 39 answers to q > 0.9, a tenth 31, three tenths 31; the old floor, a thousandth
    of the mean square (which DTW distances' large means made about a tenth of the spread), 36.
    """
    mean = X.mean(axis=0)
    Xc = X - mean
    cov = Xc.T @ Xc / len(X)
    spread = np.trace(cov) / len(mean)
    floor = FLOOR * (spread if spread > 0 else 1.0)
    return mean, cov + floor * np.eye(len(mean))


def gaussian_params(N, S, SS, prior_mean, prior_cov, kappa, nu, tied):
    """Shrunk weighted means and covariances from sufficient statistics.

    ``N`` (..., M), ``S`` (..., M, D), ``SS`` (..., M, D, D) are sums of w, w x and w x x^T.
    This is the posterior mean of a normal-inverse-Wishart prior centred on the pooled
    statistics with ``kappa`` pseudo-signals for the mean and ``nu`` for the covariance, so a
    meaning with no signal yet gets the pooled Gaussian and the covariance is full rank from
    the first signal on. With ``tied`` all meanings share one covariance.
    """
    mu = (S + kappa * prior_mean) / (N + kappa)[..., None]
    # scatter = SS + kappa m0 m0^T - (N + kappa) mu mu^T, built in place (this is the hot path).
    scatter = mu[..., :, None] * mu[..., None, :]
    scatter *= -(N + kappa)[..., None, None]
    scatter += SS
    scatter += kappa * np.outer(prior_mean, prior_mean)
    psi = nu * prior_cov
    if tied:
        cov = (psi + scatter.sum(axis=-3)) / (nu + N.sum(axis=-1))[..., None, None]
        cov = np.broadcast_to(cov[..., None, :, :], scatter.shape)
    else:
        scatter += psi
        scatter /= (nu + N)[..., None, None]
        cov = scatter
    return mu, cov


def gaussian_log_prior(mu, precision, logdet, prior_mean, prior_cov, kappa, nu, tied):
    """The log prior density (up to a constant) whose maximiser, with the data, is
    :func:`gaussian_params`: -nu/2 log|S| - nu/2 tr(Psi S^-1) - kappa/2 (mu - m0)^T S^-1 (mu - m0)
    per meaning (the covariance terms once when tied). Stacks (..., M, D[, D]) -> (...).

    It makes EM exactly monotone in the penalised evidence, which is what the learner
    maximises and scores, so that a hypothesis cannot win by shrinking a covariance onto a
    few signals.
    """
    r = mu - prior_mean
    mean_term = -0.5 * kappa * ((r[..., None, :] @ precision)[..., 0, :] * r).sum(axis=-1)
    trace = (precision * prior_cov).sum(axis=(-2, -1))  # tr(precision prior_cov), both symmetric
    cov_term = -0.5 * nu * (logdet + trace)
    if tied:
        return mean_term.sum(axis=-1) + cov_term[..., 0]
    return (mean_term + cov_term).sum(axis=-1)


def gaussian_log_density(X: np.ndarray, mu: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """log N(x_i | mu_j, cov_j), shape (n, M), by Cholesky (the plain reference way)."""
    n, d = X.shape
    out = np.empty((n, mu.shape[0]))
    for j in range(mu.shape[0]):
        L = np.linalg.cholesky(cov[j])
        y = np.linalg.solve(L, (X - mu[j]).T)
        out[:, j] = -0.5 * (np.sum(y * y, axis=0) + d * np.log(2 * np.pi)) - np.log(np.diag(L)).sum()
    return out


class GaussianModel:
    """One Gaussian per meaning: weighted mean and shrunk covariance (the paper's classifier).

    By default the meanings share one covariance (``tied``), estimated from every signal: a
    full 20-dimensional covariance per meaning is poorly determined from the few signals a
    meaning has early in teaching (4 meanings in guidance), and measured over seeded runs on
    the shipped speech database and on synthetic words, separate covariances made guidance
    runs end confidently wrong where tied ones learnt the task (see docs/design.md).
    ``nu`` (1 pseudo-signal) and ``kappa`` (0.01) are the prior's strengths.
    """

    def __init__(self, tied: bool = True, kappa: float = 0.01, nu: float = 1.0):
        self.tied = tied
        self.kappa = kappa
        self.nu = nu

    def fit(self, X: np.ndarray, W: np.ndarray) -> "GaussianModel":
        X = np.asarray(X, float)
        W = np.asarray(W, float)
        self.prior_mean_, self.prior_cov_ = gaussian_prior(X)
        N = W.sum(axis=0)
        S = W.T @ X
        SS = np.einsum("ij,id,ie->jde", W, X, X)
        self.means_, self.covariances_ = gaussian_params(
            N, S, SS, self.prior_mean_, self.prior_cov_, self.kappa, self.nu, self.tied)
        return self

    def log_likelihood(self, X: np.ndarray) -> np.ndarray:
        return gaussian_log_density(np.asarray(X, float), self.means_, self.covariances_)

    def log_prior(self) -> float:
        precision = np.linalg.inv(self.covariances_)
        logdet = np.linalg.slogdet(self.covariances_)[1]
        return float(gaussian_log_prior(self.means_, precision, logdet, self.prior_mean_,
                                        self.prior_cov_, self.kappa, self.nu, self.tied))
