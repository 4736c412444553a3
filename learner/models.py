"""Instruction models p(n | z, theta) (II-A, III-A.4), one small protocol for all.

Every model is configured in ``__init__``, learns in ``fit(X, W)`` from soft labels ``W``
(weights per signal and meaning: the EM weights) and answers ``log_likelihood(X)``: the log of
p(n_i | z = j, theta) per signal and meaning, up to a constant per signal.

A constant per signal never changes the comparison between task hypotheses: every hypothesis
scores the same signals, so the constant multiplies every likelihood L_k = prod_i ... by the
same factor prod_i c(n_i), which the normalisation of q cancels. That is what lets the
discriminative models use p(z | n) / p(z) = p(n | z) / p(n) as their likelihood.
"""

from __future__ import annotations

import warnings
from typing import Protocol

import numpy as np

LOG_FLOOR = np.log(1e-12)


class InstructionModel(Protocol):
    def fit(self, X: np.ndarray, W: np.ndarray) -> "InstructionModel": ...

    def log_likelihood(self, X: np.ndarray) -> np.ndarray: ...

    def log_prior(self) -> float:
        """log p(theta) of the fitted parameters (0 for models fitted by plain likelihood)."""
        ...


# --- Gaussian --------------------------------------------------------------------------------

def gaussian_prior(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shrinkage target: the pooled mean and per-dimension variance of all signals.

    It does not depend on any labelling, so every hypothesis is shrunk towards the same thing.
    The floor, a thousandth of the signals' mean square, keeps it positive definite and on
    the signals' own scale from the very first signal on.
    """
    mean = X.mean(axis=0)
    var = X.var(axis=0)
    return mean, var + 1e-3 * (var.mean() + np.mean(mean**2)) + 1e-12


def gaussian_params(N, S, SS, prior_mean, prior_var, kappa, nu, tied):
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
    psi = np.diag(nu * prior_var)
    if tied:
        cov = (psi + scatter.sum(axis=-3)) / (nu + N.sum(axis=-1))[..., None, None]
        cov = np.broadcast_to(cov[..., None, :, :], scatter.shape)
    else:
        scatter += psi
        scatter /= (nu + N)[..., None, None]
        cov = scatter
    return mu, cov


def gaussian_log_prior(mu, precision, logdet, prior_mean, prior_var, kappa, nu, tied):
    """The log prior density (up to a constant) whose maximiser, with the data, is
    :func:`gaussian_params`: -nu/2 log|S| - nu/2 tr(Psi S^-1) - kappa/2 (mu - m0)^T S^-1 (mu - m0)
    per meaning (the covariance terms once when tied). Stacks (..., M, D[, D]) -> (...).

    It makes EM exactly monotone in the penalised evidence, which is what the learner
    maximises and scores, so that a hypothesis cannot win by shrinking a covariance onto a
    few signals.
    """
    r = mu - prior_mean
    mean_term = -0.5 * kappa * np.einsum("...d,...de,...e->...", r, precision, r)
    trace = np.einsum("...dd,d->...", precision, prior_var)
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
    """One Gaussian per meaning, weighted mean and shrunk covariance (the paper's choice)."""

    def __init__(self, tied: bool = False, kappa: float = 0.01, nu: float = 20.0):
        self.tied = tied
        self.kappa = kappa
        self.nu = nu

    def fit(self, X: np.ndarray, W: np.ndarray) -> "GaussianModel":
        X = np.asarray(X, float)
        W = np.asarray(W, float)
        self.prior_mean_, self.prior_var_ = gaussian_prior(X)
        N = W.sum(axis=0)
        S = W.T @ X
        SS = np.einsum("ij,id,ie->jde", W, X, X)
        self.means_, self.covariances_ = gaussian_params(
            N, S, SS, self.prior_mean_, self.prior_var_, self.kappa, self.nu, self.tied)
        return self

    def log_likelihood(self, X: np.ndarray) -> np.ndarray:
        return gaussian_log_density(np.asarray(X, float), self.means_, self.covariances_)

    def log_prior(self) -> float:
        precision = np.linalg.inv(self.covariances_)
        logdet = np.linalg.slogdet(self.covariances_)[1]
        return float(gaussian_log_prior(self.means_, precision, logdet, self.prior_mean_,
                                        self.prior_var_, self.kappa, self.nu, self.tied))


# --- Discriminative models -------------------------------------------------------------------

class _Discriminative:
    """Shared by SVM and logistic regression: hard labels in, p(z | n) / p(z) out.

    Neither model takes soft labels, so, as the paper says, the EM weights are thresholded:
    each signal gets the meaning of highest weight. A meaning with no signal, or a fit with a
    single meaning, carries no information: its likelihood is the constant 1.
    """

    def _make(self):  # pragma: no cover - overridden
        raise NotImplementedError

    def fit(self, X: np.ndarray, W: np.ndarray) -> "_Discriminative":
        X = np.asarray(X, float)
        W = np.asarray(W, float)
        self.n_meanings_ = W.shape[1]
        y = W.argmax(axis=1)
        self.classes_ = np.unique(y)
        self.prior_ = np.bincount(y, minlength=self.n_meanings_) / len(y)
        self.estimator_ = None
        if len(self.classes_) >= 2:
            est = self._make()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    est.fit(X, y)
                    self.estimator_ = est
                except ValueError:  # too few signals for the probability calibration
                    self.estimator_ = None
        return self

    def log_prior(self) -> float:
        return 0.0

    def log_likelihood(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, float)
        out = np.zeros((len(X), self.n_meanings_))
        if self.estimator_ is None:
            return out
        proba = self.estimator_.predict_proba(X)
        cols = self.estimator_.classes_
        out[:, cols] = np.maximum(np.log(np.maximum(proba, 1e-12)), LOG_FLOOR) - np.log(self.prior_[cols])
        return out


class SVMModel(_Discriminative):
    """scikit-learn's SVC, RBF kernel, Platt-scaled probabilities.

    The paper's sigma = 1000 and C = 0.1 were chosen for its raw DTW distances, whose spread
    is of the order of sigma. Restated for any feature scale: gamma = 1 / (2 sigma^2) with
    sigma^2 = D * Var(X) / 2, which is scikit-learn's ``gamma="scale"`` (the kernel width
    follows the overall spread of the signals), and C = 0.1 as in the paper.
    """

    def __init__(self, C: float = 0.1, gamma: str | float = "scale", random_state: int = 0):
        self.C = C
        self.gamma = gamma
        self.random_state = random_state

    def _make(self):
        from sklearn.svm import SVC

        return SVC(C=self.C, kernel="rbf", gamma=self.gamma, probability=True,
                   random_state=self.random_state)


class LogisticModel(_Discriminative):
    """scikit-learn's logistic regression on hard labels."""

    def __init__(self, C: float = 1.0):
        self.C = C

    def _make(self):
        from sklearn.linear_model import LogisticRegression

        return LogisticRegression(C=self.C, max_iter=200)


CLASSIFIERS = {"gaussian": GaussianModel, "svm": SVMModel, "logreg": LogisticModel}


def make_model(name: str, **params) -> InstructionModel:
    try:
        return CLASSIFIERS[name](**params)
    except KeyError:
        raise ValueError(f"unknown classifier '{name}': use one of {', '.join(CLASSIFIERS)}") from None
