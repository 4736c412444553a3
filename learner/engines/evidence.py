"""The Bayesian evidence of a tied-covariance Gaussian instruction model, its parameters
integrated out (issue 24, issue 20 item 4): a score fair between two and four meanings.

The plug-in score (:mod:`learner.engines.gaussian`) maximises the parameters and pays the
Schwarz penalty 1/2 k log n for the (M - 1) D extra means over the null. That is the evidence's
large-n limit; at the 25-45 signals where the frame is decided it is far off, and unevenly:
a meaning's mean is paid for at log n, whatever few signals it was fitted on, so a four-meaning
frame (each meaning a quarter of the signals) is over-charged against a two-meaning one.

Here the parameters get a proper conjugate prior, the same for every hypothesis and the null:
Sigma ~ inverse-Wishart(Psi0, nu0), mu_j | Sigma ~ N(m0, Sigma / kappa0), one Sigma shared by
the meanings. Given labels (soft ones as expected counts) the evidence is closed form
(:func:`tied_log_marginal`); with the labels unknown the mixture's evidence is the
Cheeseman-Stutz approximation (:func:`cheeseman_stutz`): the labelled evidence at EM's
expected labels, corrected by how much the mixture's likelihood exceeds the labelled one at
the parameters. For the null (one meaning, no labels) it is exact. Each mean then costs
D/2 log((kappa0 + N_j) / kappa0): the signals *it* was fitted on, not all n.
"""

from __future__ import annotations

import numpy as np
from scipy.special import multigammaln

from parlance.learner.engines.common import evidence_and_weights


def default_prior(centre: np.ndarray, prior_cov: np.ndarray, kappa0: float,
                  nu0: float | None = None) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(m0, Psi0, kappa0, nu0): nu0 = D + 2 (the least with a finite mean covariance) and Psi0
    so that E[Sigma] = the pooled covariance the plug-in prior shrinks to."""
    d = len(centre)
    nu0 = float(d + 2) if nu0 is None else float(nu0)
    if nu0 <= d - 1:
        raise ValueError(f"nu0 must exceed D - 1 = {d - 1} for a proper prior, got {nu0}")
    return centre, (nu0 - d - 1) * prior_cov if nu0 > d + 1 else prior_cov, float(kappa0), nu0


def _posterior(X, W, m0, kappa0):
    """Per class and meaning N, the posterior means and the labelled scatter Psi_n - Psi0."""
    N = W.sum(axis=2)                                            # (c, M)
    S = W @ X                                                    # (c, M, D)
    k = N + kappa0
    mean = (S + kappa0 * m0) / k[:, :, None]
    T = np.einsum("cn,nd->cdn", W.sum(axis=1), X) @ X            # sum_i (sum_j w_ij) x_i x_i^T
    # scatter + shrinkage = sum_j [sum_i w x x^T + kappa0 m0 m0^T - k_j mean_j mean_j^T]
    A = T + kappa0 * W.shape[1] * np.outer(m0, m0) - np.einsum("cm,cmd,cme->cde", k, mean, mean)
    return N, k, mean, A


def tied_log_marginal(X: np.ndarray, W: np.ndarray, prior) -> np.ndarray:
    """log of the integral over (mu, Sigma) of prod_i prod_j N(x_i | mu_j, Sigma)^W_cji under
    the prior, per class: ``X`` (n, D), ``W`` (c, M, n) labels (soft: expected counts)."""
    m0, psi0, kappa0, nu0 = prior
    n_total = W.sum(axis=(1, 2))                                 # (c,)
    d = X.shape[1]
    _, k, _, A = _posterior(X, W, m0, kappa0)
    nu_n = nu0 + n_total
    logdet0 = np.linalg.slogdet(psi0)[1]
    logdet_n = np.linalg.slogdet(psi0 + A)[1]
    return (-0.5 * n_total * d * np.log(np.pi)
            + 0.5 * d * np.log(kappa0 / k).sum(axis=1)
            + 0.5 * nu0 * logdet0 - 0.5 * nu_n * logdet_n
            + multigammaln(nu_n / 2, d) - multigammaln(nu0 / 2, d))


def _mode(X, W, prior):
    """The posterior mode of (mu, Sigma) given labels W: means (c, M, D), precision, logdet."""
    m0, psi0, kappa0, nu0 = prior
    N, _, mean, A = _posterior(X, W, m0, kappa0)
    d, M = X.shape[1], W.shape[1]
    cov = (psi0 + A) / (nu0 + N.sum(axis=1) + d + 1 + M)[:, None, None]
    precision = np.linalg.inv(cov)
    return mean, precision, np.linalg.slogdet(cov)[1]


def _log_densities(X, mean, precision, logdet):
    """log N(x_i | mu_j, Sigma) (c, M, n)."""
    c, M, d = mean.shape
    r = (X[None, None, :, :] - mean[:, :, None, :]).reshape(c, -1, d)   # (c, M n, D)
    maha = ((r @ precision) * r).sum(axis=2).reshape(c, M, -1)
    return -0.5 * (maha + logdet[:, None, None] + X.shape[1] * np.log(2 * np.pi))


def cheeseman_stutz(X: np.ndarray, log_z: np.ndarray, W: np.ndarray, prior) -> np.ndarray:
    """The mixture's log evidence log int prod_i sum_j N(x_i | theta_j) z_ij p(theta) per class,
    by Cheeseman-Stutz at the expected labels ``W`` (c, M, n) (EM's weights): the labelled
    evidence plus log p(X | theta^) - log p(X, W | theta^), theta^ the labelled posterior's mode
    (the z's of the labelled terms cancel). Exact when the labels are certain and agree with z."""
    mean, precision, logdet = _mode(X, W, prior)
    ll = _log_densities(X, mean, precision, logdet)              # (c, M, n)
    mixture, _ = evidence_and_weights(ll + log_z)                # (c, n)
    with np.errstate(invalid="ignore"):
        labelled = np.where(W > 0, W * ll, 0.0).sum(axis=(1, 2))
    return tied_log_marginal(X, W, prior) + mixture.sum(axis=1) - labelled


def null_log_evidence(X: np.ndarray, prior) -> float:
    """The null's evidence (one meaning, every signal): exact, no labels to guess."""
    return float(tied_log_marginal(X, np.ones((1, 1, len(X))), prior)[0])
