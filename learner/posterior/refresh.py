"""Focused EM: the refresh schedule that keeps a long session's step cheap.

Full EM over every class costs O(c M n D) a step, so it grows with the history. Once the
classes have separated nearly all of them sit far below the best. So every class runs full
EM at every step up to FOCUS_FROM learnt signals, and then only at *refreshes*
(:func:`refresh_point`); between refreshes each class keeps the parameters of the last refresh
and adds the later signals' evidence under them, a lower bound of its EM score, and only the
classes near the best run full EM (:meth:`FocusedEM.scores`). The refreshes happen at fixed
step counts, so the scores are a function of the steps alone: a replay gives the same belief.
:class:`FocusedFits` is the same for a discriminative model (SVM, logistic regression): the learner's
default (``LearnerConfig.discriminative_focus``) since stop 30.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from parlance.learner.engines import discriminative, gaussian

FOCUS_NATS = 30.0   # full EM only for the classes within this of the best (a mass ratio of 1e-13)
FOCUS_FROM = 50     # learnt signals before which every class runs full EM at every step
FIT_FOCUS_NATS = 20.0   # the same for a discriminative model's refits (FocusedFits: why 20)


def refresh_point(n: int) -> int:
    """The latest step count <= n at which every class runs full EM (focused EM, below): every
    step up to FOCUS_FROM, then at gaps of an eighth of the history (at least 25), so that the
    cost of the refreshes, spread over the steps between them, does not grow with the history."""
    if n < FOCUS_FROM:
        return n
    r = FOCUS_FROM
    while True:
        nxt = r + max(25, r // 8)
        if nxt > n:
            return r
        r = nxt


def near_best(total: np.ndarray, nats: float) -> np.ndarray:
    return total >= total[np.isfinite(total)].max() - nats


class FocusedEM:
    """The last refresh's full EM (a cache of a function of the steps, reindexed when the
    classes split) and the focused scores between refreshes."""

    def __init__(self, focus: float, tied: bool):
        self.focus, self.tied = focus, tied
        self._refreshed = None   # (n, params, scores, meanings) of the last full EM at a refresh
        self._means = None       # gaussian.mean_terms of its parameters (tied), once it is asked
        self._kept = None        # the per-signal log evidence of the signals since, under them

    def take(self, parent: np.ndarray) -> None:
        if self._refreshed is not None:
            n, params, scores, meanings = self._refreshed
            self._refreshed = (n, tuple(p[parent] for p in params), scores[parent], meanings[parent])
        if self._means is not None:
            self._means = tuple(t[parent] for t in self._means)
        if self._kept is not None:
            self._kept = self._kept[parent]

    def due(self, n: int) -> bool:
        """Whether ``n`` learnt signals are past a refresh, so that focus applies."""
        return refresh_point(n) < n

    def store(self, n: int, params: tuple, scores: np.ndarray, meanings: np.ndarray) -> None:
        """Full EM ran on all ``n`` signals: at a refresh point, that is the refresh."""
        if n >= FOCUS_FROM:
            self._refreshed, self._means, self._kept = (n, params, scores.copy(), meanings.copy()), None, None

    def scores(self, data: gaussian.GaussianData, data_at, log_z: np.ndarray, weights: np.ndarray,
               log_other: np.ndarray, em,
               starts: tuple) -> tuple[np.ndarray, Callable, list[int]]:
        """Full EM for the classes that matter, a lower bound for the others: the scores, a
        function giving the p(meaning | signal) and the weights of every class (built when asked:
        two (C, M, n) arrays that the score itself does not need, nor a frame far below the best),
        and EM's active classes per iteration.

        Every class keeps the parameters of the last refresh (every class's full EM at
        :func:`refresh_point`) and adds the later signals' evidence under them; that is a lower
        bound of its EM score. The classes whose bound is within ``focus`` nats of the best
        then run full EM on every signal, as without focus; the others, whose mass is below
        e^-focus of the best's, keep the bound. A long session's step then costs EM for a few
        classes, not for all. The refresh is recomputed (``data_at(r)``: the first r signals) if
        the steps were added without scoring, so a replay gives the same belief.

        The bound can be loose: EM from theta^0 on all the signals may find a better optimum than
        the refresh's parameters (with 6 words per meaning q moved by 5e-3). So the classes that
        were within twice ``focus`` of the best at the refresh run full EM too, whatever their
        bound says now (a class 33 nats below at the refresh came within 8 of the best 21
        signals later while its bound fell to 159 below).

        ``starts`` (:class:`.batch.Starts`) is where EM starts for every class and signal. Early
        in a session every class is often within twice ``focus`` of the best at the refresh:
        all then run full EM and no bound is computed.
        """
        from_z, included = starts
        r = refresh_point(log_z.shape[2])
        if self._refreshed is None or self._refreshed[0] != r:
            scores_r, meanings_r, _, params_r = em(
                data_at(r), log_z[:, :, :r], weights[:, :, :r].copy(),
                (from_z[:, :, :r], None if included is None else included[:, :r]))
            self._refreshed, self._means, self._kept = (r, params_r, scores_r, meanings_r), None, None
        _, params_r, scores_r, meanings_r = self._refreshed
        wide = near_best(log_other + scores_r, 2 * self.focus)
        if wide.all():  # full EM writes into the weights it starts from: a copy (the caller's are read-only)
            weights = weights.copy()
            scores, meanings, iterations, _ = em(data, log_z, weights, starts)
            return scores, lambda: (meanings, weights), iterations
        window = gaussian.GaussianData(data.X[r:], None, data.centre, data.prior_cov, data.kappa,
                                       data.nu, data.n_meanings)
        if self.tied and self._means is None:  # the same at every step until the next refresh
            self._means = gaussian.mean_terms(*params_r[:2])
        added, meanings_w, self._kept = gaussian.window_scores(window, params_r, log_z[:, :, r:],
                                                               self.tied, self._means, self._kept)
        scores = scores_r + added
        focused = near_best(log_other + scores, self.focus) | wide
        focus, rest = np.flatnonzero(focused), np.flatnonzero(~focused)
        w_focus = weights[focus]
        scores[focus], meanings_focus, iterations, _ = em(
            data, log_z[focus], w_focus,
            (from_z[focus], None if included is None else included[focus]))

        return scores, Deferred(log_z.shape, focus, meanings_focus, w_focus, rest, meanings_r,
                                meanings_w), iterations


class Deferred:
    """Focused EM's p(meaning | signal) and weights of every class, built when called (the
    score needs neither): the focused classes' from their EM, the others' the bound's."""

    def __init__(self, shape, focus, meanings_focus, w_focus, rest, meanings_r, meanings_w):
        self.shape, self.focus, self.meanings_focus, self.w_focus = shape, focus, meanings_focus, w_focus
        self.rest, self.meanings_r, self.meanings_w = rest, meanings_r, meanings_w

    def __call__(self) -> tuple[np.ndarray, np.ndarray]:
        meanings, weights = np.empty(self.shape), np.empty(self.shape)
        meanings[self.focus], weights[self.focus] = self.meanings_focus, self.w_focus
        rest = self.rest    # the rest keep the bound
        bound = np.concatenate([self.meanings_r[rest], self.meanings_w()[rest]], axis=2)
        meanings[rest], weights[rest] = bound, bound
        return meanings, weights

    def rows(self, rows: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """(the meanings of the classes ``rows`` (sorted) if all are focused, else None; which
        are), without building the others'."""
        at = np.minimum(np.searchsorted(self.focus, rows), len(self.focus) - 1)
        focused = self.focus[at] == rows
        return (self.meanings_focus[at] if focused.all() else None), focused


class FocusedFits:
    """Focused EM for a discriminative model (SVM, logistic regression; ``discriminative_focus``):
    :class:`FocusedEM`'s refresh schedule. A class's parameters at a refresh are the model
    fitted on its final labels (:class:`.discriminative.Kept`); the later signals add their
    evidence under it, p(n | z) / p(n) of the kept model, until the next refresh. The classes
    within ``focus`` nats of the best, now by that estimate or at the refresh, refit every
    distinct label vector as without focus.

    Hard labels make EM no likelihood ascent, so the estimate bounds nothing, and a kept model
    scores the later signals out of sample where a refit scores them in sample: full EM can
    beat it by 20 nats after 25 signals, so :class:`FocusedEM`'s 30 nats and its wide rule
    (twice that at the refresh) leave every SVM class focused (their scores are flat). With
    FIT_FOCUS_NATS (20, also at the refresh) on fig4's SVM runs 0 and 1 (seed 0) three
    quarters of the classes keep the estimate after answer 50; the nearest of them was 8 nats
    below the best by full EM, and the belief over classes moved by at most 3e-4 (total
    variation) at any step (docs/results/svmfocus). The estimate errs low, so between refreshes
    the best classes' q errs high: on Table I's SVM 3 words runs q(goal) was higher, never
    lower, at some answers of 7 runs in 20 (by up to 0.31, answer 72 of run 16); each refresh
    returns to full EM's belief."""

    def __init__(self, focus: float = FIT_FOCUS_NATS):
        self.focus = focus
        self._refreshed = None   # (n, scores, meanings, Kept) of the last full EM at a refresh

    def take(self, parent: np.ndarray) -> None:
        if self._refreshed is not None:
            n, scores, meanings, kept = self._refreshed
            self._refreshed = (n, scores[parent], meanings[parent], kept.take(parent))

    def due(self, n: int) -> bool:
        return refresh_point(n) < n

    def keeps(self, n: int) -> bool:
        """Whether full EM on ``n`` signals is a refresh, whose models are kept."""
        return n >= FOCUS_FROM and refresh_point(n) == n

    def store(self, n: int, scores: np.ndarray, meanings: np.ndarray, kept) -> None:
        self._refreshed = (n, scores.copy(), meanings, kept)

    def scores(self, em, X: np.ndarray, log_z: np.ndarray, weights: np.ndarray,
               log_other: np.ndarray) -> tuple[np.ndarray, Callable, int]:
        """The scores, a function giving every class's p(meaning | signal) and weights (as
        :meth:`FocusedEM.scores`), and the distinct fits of this step. ``em(X, log_z, weights,
        keep)`` is :func:`.discriminative.em_scores` on those signals."""
        r = refresh_point(log_z.shape[2])
        if self._refreshed is None or self._refreshed[0] != r:   # steps added without scoring
            scores_r, meanings_r, _, kept = em(X[:r], log_z[:, :, :r], np.empty(log_z[:, :, :r].shape), True)
            self.store(r, scores_r, meanings_r, kept)
        _, scores_r, meanings_r, kept = self._refreshed
        wide = near_best(log_other + scores_r, self.focus)
        if wide.all():
            scores, meanings, fits, _ = em(X, log_z, weights, False)
            return scores, lambda: (meanings, weights), fits
        added, meanings_w = kept.window_scores(X[r:], log_z[:, :, r:])
        scores = scores_r + added
        focused = near_best(log_other + scores, self.focus) | wide
        focus, rest = np.flatnonzero(focused), np.flatnonzero(~focused)
        w_focus = weights[focus]
        scores[focus], meanings_focus, fits, _ = em(X, log_z[focus], w_focus, False)
        return scores, Deferred(log_z.shape, focus, meanings_focus, w_focus, rest, meanings_r,
                                meanings_w), fits
