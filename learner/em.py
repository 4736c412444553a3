"""EM for one task hypothesis (Algorithm 1, Eq. 2-4), the plain single-model version.

The vectorised engine in :mod:`learner.posterior` runs the same iterations for all
hypotheses at once; this module is its specification and its reference in the tests.
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from parlance.learner.engines.common import unambiguous


def log_evidence(ll: np.ndarray, log_z: np.ndarray) -> float:
    """Eq. 2 in log space: sum_i log sum_j p(n_i | j, theta) z_ij."""
    return float(logsumexp(ll + log_z, axis=1).sum())


def e_step(ll: np.ndarray, log_z: np.ndarray) -> np.ndarray:
    """w_ij proportional to p(n_i | j, theta^t) z_ij."""
    a = ll + log_z
    return np.exp(a - logsumexp(a, axis=1, keepdims=True))


def normalise(z: np.ndarray) -> np.ndarray:
    return z / z.sum(axis=-1, keepdims=True)


def fit_em(model, X: np.ndarray, z: np.ndarray, em: str = "full", tol: float = 1e-3,
           max_iter: int = 5, n_fixed: int = 0, init: np.ndarray | None = None,
           start: str = "z"):
    """Fit ``model`` to signals ``X`` (n, D) given meaning priors ``z`` (n, M) (Algorithm 1).

    ``em="none"`` is the paper's one step: theta fitted once from z. ``em="full"`` fits theta^0
    on z normalised (``start="z"``) or on its unambiguous rows only (``start="unambiguous"``), or,
    when it scores better, on the weights ``init``, then alternates E (Eq. 3) and M (Eq. 4)
    steps until the penalised log evidence changes by less than ``tol``, at most ``max_iter`` times.

    The first ``n_fixed`` rows are labelled data (a reused session's): the model is fitted on
    them too, but their weights stay as given and they are not scored.

    Returns the fitted model, the weights it was last fitted on (for the other rows) and
    their penalised log evidence.
    """
    if em not in ("full", "none"):
        raise ValueError(f"unknown EM option '{em}': use 'full' or 'none'")
    fixed_w, X_new = z[:n_fixed], X[n_fixed:]
    with np.errstate(divide="ignore"):
        log_z = np.log(z[n_fixed:])
    first = normalise(z[n_fixed:])
    fit_first = first  # what theta^0 is fitted on when EM starts from z
    if em == "full" and start == "unambiguous":
        fit_first = first * unambiguous(first, axis=1)[:, None]
    starts = [first]
    if init is not None and em == "full":
        starts.append(np.asarray(init, float))
    best = None
    for w in starts:  # keep the start of highest penalised evidence (the first on ties)
        model.fit(X, np.vstack([fixed_w, fit_first if w is first else w]))
        ll = model.log_likelihood(X_new)
        score = log_evidence(ll, log_z) + model.log_prior()
        if best is None or score > best[2]:
            best = (w, ll, score)
    w, ll, score = best
    if len(starts) > 1 and w is not starts[-1]:
        model.fit(X, np.vstack([fixed_w, fit_first if w is first else w]))
    if em == "full":
        for _ in range(max_iter):
            w = e_step(ll, log_z)
            model.fit(X, np.vstack([fixed_w, w]))
            ll = model.log_likelihood(X_new)
            new = log_evidence(ll, log_z) + model.log_prior()
            converged = abs(new - score) < tol
            score = new
            if converged:
                break
    return model, w, score
