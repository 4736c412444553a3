"""Gaussian EM's iterations over a stack of classes (Algorithm 1), each fit's score computed in
full only where it is returned or could change a decision.

EM stops a class once its penalised evidence moves by less than ``tol``, and returns the score
of its last fit. An earlier fit's exact score costs a logarithm per signal and class and the
prior's D x D products, a third of a tied fit at 50-150 signals, yet all it does is decide
whether the class goes on; an estimate decides that as well wherever it is clearly on one side:
the logarithms' sum as the logarithm of their product, and the prior from products EM has
anyway, each with a bound of its distance from the exact score (a thousand times the worst
rounding of either computation). Where a step is within the bounds of ``tol`` both exact scores
are computed, and a class that stops gets its exact score: every decision and every returned
number is that of the exact scores, bit for bit (tests/learner/test_engine_speed.py).
"""

from __future__ import annotations

import numpy as np

SAFETY = 1e3   # the bound over the worst rounding error of the exact and of the estimated score
EPS = float(np.finfo(float).eps)


class Score:
    """One fit's scores of its classes: ``estimate`` (c,), ``bound`` (c,) with
    |exact - estimate| <= bound (0 where the estimate is the exact score), ``exact(rows)``."""

    def __init__(self, estimate: np.ndarray, bound: np.ndarray | None = None, exact=None,
                 rows: np.ndarray | None = None):
        self.estimate, self.bound, self._exact, self._rows = estimate, bound, exact, rows

    def exact(self, rows: np.ndarray) -> np.ndarray:
        if self.bound is None:
            return self.estimate[rows]
        return self._exact(rows if self._rows is None else self._rows[rows])

    def take(self, keep: np.ndarray) -> "Score":
        """The scores of the classes ``keep`` (indices or a mask) selects."""
        if self.bound is None:
            return Score(self.estimate[keep])
        rows = np.flatnonzero(keep) if keep.dtype == bool else keep
        return Score(self.estimate[rows], self.bound[rows], self._exact,
                     rows if self._rows is None else self._rows[rows])

    def settled(self) -> "Score":
        """The exact scores where the estimate or its bound is not finite (they decide which
        classes iterate at all)."""
        if self.bound is None:
            return self
        odd = np.flatnonzero(~np.isfinite(self.estimate + self.bound))
        if not len(odd):
            return self
        estimate, bound = self.estimate.copy(), self.bound.copy()
        estimate[odd], bound[odd] = self.exact(odd), 0.0
        return Score(estimate, bound, self._exact, self._rows)


def deferred(sum_top: np.ndarray, abs_top: np.ndarray, top: np.ndarray, total: np.ndarray,
             log_prior: tuple, n_meanings: int) -> Score:
    """The score of a fit whose E-step left each signal's best log joint ``top`` and total
    ``total`` (its log evidence is log total + top), without their logarithms: their sum is
    the logarithm of their product, within n eps of it (the exact pairwise sum is too).
    ``log_prior`` is the engine's (estimate, magnitude, exact(rows)) of the rest."""
    c, n = len(total), total.shape[-1]
    flat = total.reshape(c, n)
    per = max(1, int(1000 // np.log2(max(n_meanings, 2))))  # totals <= M: products < 2^1000
    log_sum = np.log(np.prod(flat[:, :per], axis=1))
    for start in range(per, n, per):
        log_sum += np.log(np.prod(flat[:, start : start + per], axis=1))
    prior_estimate, prior_magnitude, prior_exact = log_prior
    estimate = sum_top + log_sum
    estimate += prior_estimate
    magnitude = abs_top + prior_magnitude
    magnitude += n * np.log(n_meanings) + 1.0
    bound = magnitude * (SAFETY * EPS * (n + 16))

    def exact(rows):  # the exact fit's operations on these classes' rows (rows are independent)
        evidence = (np.log(total[rows]) + top[rows]).reshape(len(rows), -1).sum(axis=1)
        return evidence + prior_exact(rows)

    return Score(estimate, bound, exact)


def decide(new: Score, old: Score, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Which classes go on (|exact new - exact old| >= tol, EM's test) and the scores to keep:
    exact where a class stops, the estimate where it goes on (a later fit replaces it)."""
    step = np.abs(new.estimate - old.estimate)
    if new.bound is None and old.bound is None:
        return step >= tol, new.estimate
    slack = (0.0 if new.bound is None else new.bound) + (0.0 if old.bound is None else old.bound)
    keep, stop = step - slack >= tol, step + slack < tol
    values = new.estimate.copy()
    unsure = np.flatnonzero(~(keep | stop))
    if len(unsure):
        exact_new = new.exact(unsure)
        keep[unsure] = np.abs(exact_new - old.exact(unsure)) >= tol
        values[unsure] = exact_new
    stop = np.flatnonzero(stop)
    if len(stop):
        values[stop] = new.exact(stop)
    return keep, values


def every(fit, log_z, weights, nxt, score: Score, params, tol, max_iter):
    """The EM iterations while every class is active (the arrays are whole, not indexed).
    ``fit(W, log_z, final)`` -> (next weights, :class:`Score`, params), exact when final."""
    iterations = []
    values = score.estimate
    for k in range(max_iter):
        iterations.append(len(values))
        fitted_on = nxt                                                        # E-step
        final = k == max_iter - 1
        nxt, new, params = fit(nxt, log_z, final)                              # M-step
        if final:
            values = new.estimate
            weights[:] = fitted_on
            break
        keep, values = decide(new, score, tol)
        score = new
        if not keep.all():
            weights[:] = fitted_on
            active = np.flatnonzero(keep)
            return some(fit, log_z, weights, nxt, nxt[active], values, score.take(active),
                        params, active, tol, max_iter - k - 1, iterations)
    return values, nxt, iterations, params


def some(fit, log_z, weights, meanings, nxt, values, score: Score, params, active, tol,
         max_iter, iterations):
    """The EM iterations of the ``active`` classes (``nxt`` their next weights, ``score``
    their last scores). A class's weights, meanings and parameters are written once, from
    its last fit (when it stops, or at the last iteration)."""
    lz = log_z[active]
    for k in range(max_iter):
        if not len(active):
            break
        iterations.append(len(active))
        fitted_on = nxt                                                        # E-step
        final = k == max_iter - 1
        nxt, new, fitted = fit(nxt, lz, final)                                 # M-step
        if final:
            values[active] = new.estimate
            _last(active, slice(None), weights, fitted_on, meanings, nxt, params, fitted)
            break
        keep, values[active] = decide(new, score, tol)
        stop = np.flatnonzero(~keep)
        score = new
        if len(stop):
            _last(active[stop], stop, weights, fitted_on, meanings, nxt, params, fitted)
            active, nxt, lz, score = active[keep], nxt[keep], lz[keep], new.take(keep)
    return values, meanings, iterations, params


def _last(rows, of, weights, fitted_on, meanings, nxt, params, fitted):
    """The classes ``rows`` (``of`` this fit's) stop: what they were fitted on, their weights
    and their parameters."""
    weights[rows] = fitted_on[of]
    meanings[rows] = nxt[of]
    for p, p_new in zip(params, fitted):
        p[rows] = p_new[of]
