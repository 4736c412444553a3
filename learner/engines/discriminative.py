"""EM with a scikit-learn model (SVM, logistic regression) for every class at once.

A discriminative model sees only the thresholded labels y = argmax W (the paper's hard
threshold, II-A), so its fit, and hence p(n | z, theta), is a function of y alone: classes
whose labels coincide, at any EM iteration, share one scikit-learn fit. Each distinct label
vector of a step is fitted once, all on one precomputed kernel matrix
(:meth:`learner.models.discriminative._Discriminative.features`); the E-steps are vectorised
over classes. Its likelihood is p(z | n) / p(z) = p(n | z) / p(n), so the null hypothesis (no
meaning: p(n | z) = p(n)) scores 0 per signal.
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from parlance.learner.em import normalise


def em_scores(model, X: np.ndarray, fixed: tuple[np.ndarray, np.ndarray] | None,
              log_z: np.ndarray, weights: np.ndarray, *, em: str, tol: float,
              max_iter: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Algorithm 1 per class, as :func:`learner.em.fit_em` does class by class, sharing the fits.
    ``log_z`` and ``weights`` (c, M, n) as in :func:`learner.engines.gaussian.em_scores`.
    Returns the scores, p(meaning | signal) under the final models (c, M, n) and the number of
    distinct scikit-learn fits."""
    M = log_z.shape[1]
    X_all = X if fixed is None else np.vstack([fixed[0], X])
    fixed_y = fixed[1].argmax(axis=1) if fixed is not None else np.zeros(0, np.int64)
    lz = log_z.transpose(0, 2, 1)                                 # (C, n, M), as fit_em gets it
    fits: dict[bytes, np.ndarray] = {}
    train, test = model.features(X_all, X_all), model.features(X, X_all)  # the SVM's kernel, once

    def log_likelihoods(w: np.ndarray) -> np.ndarray:             # (c, n, M) -> (c, n, M)
        labels, inverse = np.unique(w.argmax(axis=2), axis=0, return_inverse=True)
        new = [u for u, y in enumerate(labels) if y.tobytes() not in fits]
        if new:
            full = np.hstack([np.broadcast_to(fixed_y, (len(new), len(fixed_y))), labels[new]])
            ll = model.log_likelihood_many(X_all, full, X, M, train, test)
            for u, values in zip(new, ll):
                fits[labels[u].tobytes()] = values
        return np.stack([fits[y.tobytes()] for y in labels])[inverse.ravel()]

    def evidence(ll: np.ndarray, lz: np.ndarray) -> np.ndarray:  # Eq. 2 per class
        return logsumexp(ll + lz, axis=2).sum(axis=1)

    with np.errstate(invalid="ignore"):
        w = np.nan_to_num(normalise(np.exp(lz)), nan=1.0 / M)    # EM from z each step
    ll = log_likelihoods(w)
    score = evidence(ll, lz)
    if em == "full":
        active = np.flatnonzero(np.isfinite(score))
        for _ in range(max_iter):
            if not len(active):
                break
            a = ll[active] + lz[active]
            w[active] = np.exp(a - logsumexp(a, axis=2, keepdims=True))   # E-step
            ll[active] = log_likelihoods(w[active])                         # M-step
            new = evidence(ll[active], lz[active])
            converged = np.abs(new - score[active]) < tol
            score[active] = new
            active = active[~converged]
    weights[:] = w.transpose(0, 2, 1)
    a = ll + lz
    with np.errstate(invalid="ignore"):
        meanings = np.nan_to_num(np.exp(a - logsumexp(a, axis=2, keepdims=True)), nan=1.0 / M)
    return score, meanings.transpose(0, 2, 1), len(fits)
