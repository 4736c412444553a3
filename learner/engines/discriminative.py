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

from collections.abc import Callable

import numpy as np
from scipy.special import logsumexp

from parlance.learner.em import normalise


_LOG2 = float(np.log(2.0))


def logsumexp_last(a: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """``scipy.special.logsumexp(a, axis=-1, keepdims=keepdims)`` to the bit, for two meanings
    in a few array passes (scipy's general algorithm takes about fifteen): scipy sums e^(a - max)
    over the entries below the maximum and adds log1p of it, plus log(number of maxima), to the
    maximum; where that is not finite it takes log(sum(e^a)) instead."""
    if a.shape[-1] != 2:
        return logsumexp(a, axis=-1, keepdims=keepdims)
    a0, a1 = a[..., 0], a[..., 1]
    top = np.maximum(a0, a1)
    with np.errstate(invalid="ignore", over="ignore"):
        out = np.where(a0 == a1, _LOG2 + top, np.log1p(np.exp(np.minimum(a0, a1) - top)) + top)
        bad = ~np.isfinite(out)
        if bad.any():
            with np.errstate(divide="ignore"):
                out[bad] = np.log(np.exp(a0[bad]) + np.exp(a1[bad]))
    return out[..., None] if keepdims else out


def em_scores(model, X: np.ndarray, fixed: tuple[np.ndarray, np.ndarray] | None,
              log_z: np.ndarray, weights: np.ndarray, *, em: str, tol: float,
              max_iter: int, keep: bool = False) -> tuple[np.ndarray, np.ndarray, int, Kept | None]:
    """Algorithm 1 per class, as :func:`learner.em.fit_em` does class by class, sharing the fits.
    ``log_z`` and ``weights`` (c, M, n) as in :func:`learner.engines.gaussian.em_scores`.
    Returns the scores, p(meaning | signal) under the final models (c, M, n), the number of
    distinct scikit-learn fits and, with ``keep``, the classes' final models (:class:`Kept`,
    refitted once: what focused EM scores the later signals with), else None."""
    M = log_z.shape[1]
    X_all = X if fixed is None else np.vstack([fixed[0], X])
    fixed_y = fixed[1].argmax(axis=1) if fixed is not None else np.zeros(0, np.int64)
    lz = log_z.transpose(0, 2, 1)                                 # (C, n, M), as fit_em gets it
    fits: dict[bytes, int] = {}                                   # labels -> row of table
    table = np.empty((16, len(X), M))                             # the fits' log likelihoods
    train = model.features(X_all, X_all)                          # the SVM's kernel, once
    test = train if fixed is None else model.features(X, X_all)  # no reused signals: the same

    def log_likelihoods(w: np.ndarray) -> np.ndarray:             # (c, n, M) -> (c, n, M)
        nonlocal table
        labels = w.argmax(axis=2)
        keys = [y.tobytes() for y in labels]
        new = {}                                                  # labels not fitted yet -> a class
        for c, key in enumerate(keys):
            if key not in fits and key not in new:
                new[key] = c
        if new:
            # In np.unique's (lexicographic) order: a batched fit (logistic regression's matrix
            # products) gives the same bits only for the same rows in the same order.
            rows = labels[list(new.values())]
            order = np.lexsort(rows.T[::-1])
            rows, new = rows[order], [list(new)[u] for u in order]
            full = np.hstack([np.broadcast_to(fixed_y, (len(rows), len(fixed_y))), rows])
            ll = model.log_likelihood_many(X_all, full, X, M, train, test)
            first = len(fits)
            if first + len(ll) > len(table):
                grown = np.empty((max(2 * len(table), first + len(ll)), *table.shape[1:]))
                grown[:first] = table[:first]
                table = grown
            table[first : first + len(ll)] = ll
            fits.update((key, first + u) for u, key in enumerate(new))
        return table[[fits[key] for key in keys]]

    def evidence(ll: np.ndarray, lz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 2 per class, and per signal log sum_j p(n | j) z_j: the next E-step's normaliser."""
        per_signal = logsumexp_last(ll + lz)
        return per_signal.sum(axis=1), per_signal

    with np.errstate(invalid="ignore"):
        w = np.nan_to_num(normalise(np.exp(lz)), nan=1.0 / M)    # EM from z each step
    ll = log_likelihoods(w)
    score, normaliser = evidence(ll, lz)
    if em == "full":
        active = np.flatnonzero(np.isfinite(score))
        for _ in range(max_iter):
            if not len(active):
                break
            a = ll[active] + lz[active]
            w[active] = np.exp(a - normaliser[active][:, :, None])      # E-step
            ll[active] = log_likelihoods(w[active])                         # M-step
            new, normaliser[active] = evidence(ll[active], lz[active])
            converged = np.abs(new - score[active]) < tol
            score[active] = new
            active = active[~converged]
    weights[:] = w.transpose(0, 2, 1)
    a = ll + lz
    with np.errstate(invalid="ignore"):
        meanings = np.nan_to_num(np.exp(a - normaliser[:, :, None]), nan=1.0 / M)
    kept = None
    if keep:   # each class's final model is the fit of its final labels
        labels, index = np.unique(w.argmax(axis=2), axis=0, return_inverse=True)
        full = np.hstack([np.broadcast_to(fixed_y, (len(labels), len(fixed_y))), labels])
        kept = Kept(model, model.fit_many(X_all, full, M, train), index.reshape(-1), X_all)
    return score, meanings.transpose(0, 2, 1), len(fits), kept


class Kept:
    """The classes' models at focused EM's refresh: ``fits`` the distinct ones, ``index`` each
    class's, fitted on ``X_fit``."""

    def __init__(self, model, fits, index: np.ndarray, X_fit: np.ndarray):
        self.model, self.fits, self.index, self.X_fit = model, fits, index, X_fit

    def take(self, parent: np.ndarray) -> "Kept":
        return Kept(self.model, self.fits, self.index[parent], self.X_fit)

    def window_scores(self, X: np.ndarray, log_z: np.ndarray) -> tuple[np.ndarray, Callable]:
        """Eq. 2 of the signals ``X`` (n, D) per class under its kept model, ``log_z`` (C, M, n)
        their z, and a function giving their p(meaning | signal) (C, M, n) under it."""
        ll = self.fits.log_likelihood(X, self.model.features(X, self.X_fit))[self.index]
        a = ll + log_z.transpose(0, 2, 1)
        per_signal = logsumexp_last(a)

        def meanings() -> np.ndarray:
            with np.errstate(invalid="ignore"):
                out = np.nan_to_num(np.exp(a - per_signal[:, :, None]), nan=1.0 / a.shape[2])
            return out.transpose(0, 2, 1)

        return per_signal.sum(axis=1), meanings
