"""The plug-in EM score (``score="batch"``, the paper's): each class's theta_k is fitted on all
the learnt signals by EM (Algorithm 1, Eq. 3 and 4), and the same signals score it,

    log L_k = sum_i log sum_j p(n_i | j, theta_k) z_ij^k + log p(theta_k)     (Eq. 2, 5, 6)

EM runs each step from theta^0 (``start``: fitted on z as Algorithm 2 says, or on the steps
whose z names one meaning) and stops when no score changes by more than ``tol``, or after
``max_iter`` iterations; ``em="none"`` is the paper's one step (theta fitted once from z).
``warm`` also tries, for the Gaussian, the weights each class ended the previous step with and
keeps the better start. The engines (:mod:`learner.engines`) do the work for all classes at
once; long sessions focus EM on the classes near the best (:mod:`.refresh`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from parlance.learner.engines import discriminative, gaussian, gaussian_few
from parlance.learner.models import gaussian_prior, make_model
from parlance.learner.posterior.refresh import FocusedEM, FocusedFits
from parlance.learner.posterior.statistics import RunningStatistics

RESTART_CLASSES = 1           # the report's classes also restarted from the signals' groups,
GROUPS_TOL, GROUPS_ITER = 1e-3, 0     # and the groups' EM (:meth:`PluginEM.converged_meanings`)
RESTART_AGREEING = False      # also the classes whose fit assigns every signal as the groups do
SCORE_RESTART_NATS = 30.0     # em_restart: the score's classes within this of the best (refresh.FOCUS_NATS),
SCORE_RESTART_TOP = 8         # at most this many, go on with EM and also run it from the signals' groups,
SCORE_RESTART_ITER = 50       # for up to this many iterations (:meth:`PluginEM._restarted`)
SCORE_RESUME, SCORE_GROUPS = True, True
SCORE_GROUPS_GATE = None      # a share: the groups start only when the best class's fit hears as many mistakes


@dataclass
class EMScores:
    """One update's plug-in scores per class (C,): ``scores`` (without the steps whose signal
    is not learnt, and without the null's penalty), the null's score of the learnt signals,
    p(meaning | signal) under each class's final model and the weights it was fitted on
    (both (C, M, n)), EM's active classes per iteration and the discriminative fits. Focused EM
    gives those two as ``deferred``, a function called the first time either is asked for."""

    scores: np.ndarray
    null: float
    _meanings: np.ndarray | None
    _weights: np.ndarray | None
    em_iterations: list[int]
    fits: int | None = None
    deferred: Callable[[], tuple[np.ndarray, np.ndarray]] | None = None

    @property
    def meanings(self) -> np.ndarray:
        return self._built()[0]

    @property
    def weights(self) -> np.ndarray:
        return self._built()[1]

    def meanings_of(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the meanings of the classes ``rows`` (sorted), a copy; whether each is this step's
        EM from its start), not building the other classes' where focused EM can say them."""
        if self.deferred is not None and hasattr(self.deferred, "rows"):
            meanings, fresh = self.deferred.rows(rows)
            if meanings is not None:
                return meanings, fresh
            return self.meanings[rows], fresh
        return self.meanings[rows], np.ones(len(rows), bool)

    def _built(self) -> tuple[np.ndarray, np.ndarray]:
        if self.deferred is not None:
            (self._meanings, self._weights), self.deferred = self.deferred(), None
        return self._meanings, self._weights


def heard_mistakes(weights: np.ndarray, log_z: np.ndarray) -> float:
    """The share of the signals a class's fit (weights (M, n)) hears as meanings its z does not
    favour: its teacher's mistakes, as that fit believes."""
    return float((weights * (log_z < log_z.max(axis=0) - 1e-9)).sum() / max(weights.shape[1], 1))


class Restarted:
    """An update's meanings and weights with the classes ``rows`` (sorted) replaced by the
    better fit EM reached going on or from the signals' groups (:meth:`PluginEM._restarted`),
    built when asked."""

    def __init__(self, em: EMScores, rows: np.ndarray, meanings: np.ndarray):
        self.em, self.restarted, self.meanings = em, rows, meanings

    def __call__(self) -> tuple[np.ndarray, np.ndarray]:
        meanings, weights = self.em._built()   # this update's own arrays: written in place
        meanings[self.restarted], weights[self.restarted] = self.meanings, self.meanings
        return meanings, weights

    def rows(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        meanings, fresh = self.em.meanings_of(rows)
        at = np.searchsorted(self.restarted, rows)
        hit = (at < len(self.restarted)) & (self.restarted[np.minimum(at, len(self.restarted) - 1)] == rows)
        meanings[hit] = self.meanings[at[hit]]
        return meanings, fresh


class Starts:
    """Where each class's EM starts, per learnt signal: z normalised, and with
    ``start="unambiguous"`` whether z names one meaning (:func:`.gaussian.start_weights`,
    :func:`.gaussian.start_included`). Both are functions of each signal's column of log z
    alone, so each column is computed once, when its signal arrives, and the columns are
    reindexed when the classes split (a cache of a function of the steps)."""

    def __init__(self, unambiguous: bool):
        self.unambiguous = unambiguous
        self.n = 0                   # the columns computed
        self.from_z = None           # (classes, M, capacity)
        self.included = None         # (classes, capacity), with start="unambiguous"

    def take(self, parent: np.ndarray) -> None:
        if self.from_z is not None:
            self.from_z = self.from_z[parent]
            if self.included is not None:
                self.included = self.included[parent]

    def of(self, log_z: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(start weights (C, M, n), included (C, n) or None) of the classes' ``log_z`` (C, M, n)."""
        C, M, n = log_z.shape
        if self.from_z is None or len(self.from_z) != C or n < self.n:
            self.n, self.from_z = 0, np.empty((C, M, max(16, n)))
            self.included = np.empty((C, self.from_z.shape[2]), bool) if self.unambiguous else None
        if n > self.from_z.shape[2]:
            grown = np.empty((C, M, max(n, 2 * self.from_z.shape[2])))
            grown[:, :, : self.n] = self.from_z[:, :, : self.n]
            self.from_z = grown
            if self.included is not None:
                grown_b = np.empty((C, grown.shape[2]), bool)
                grown_b[:, : self.n] = self.included[:, : self.n]
                self.included = grown_b
        if n > self.n:
            columns = log_z[:, :, self.n : n]
            self.from_z[:, :, self.n : n] = gaussian.start_weights(columns)
            if self.included is not None:
                self.included[:, self.n : n] = gaussian.start_included(columns)
            self.n = n
        return self.from_z[:, :, :n], None if self.included is None else self.included[:, :n]


class SharedSignals:
    """What posteriors that take the same steps (:class:`learner.frame_posterior.FramePosterior`'s
    frames) compute alike from the learnt signals: their data relative to the origin, the prior
    they give, their scatter, and the null's score. The same signals, origin and prior give the
    same numbers, so the first posterior to ask at a signal count computes them for all."""

    def __init__(self):
        self._key = None             # (signal count, the last signal, the origin) of what is kept
        self._kept: dict = {}

    def get(self, X: np.ndarray, origin: np.ndarray, name, compute):
        """``compute()``, once per signal count (and per ``name``) for these signals."""
        key = self._key
        if key is None or key[0] != len(X) or not (np.array_equal(key[1], X[-1])
                                                    and np.array_equal(key[2], origin)):
            self._key, self._kept = (len(X), X[-1].copy(), origin.copy()), {}
        if name not in self._kept:
            self._kept[name] = compute()
        return self._kept[name]


class PluginEM:
    """Configured once per posterior; :meth:`scores` is a function of the steps it is given
    (and of the refresh cache, itself a function of the steps)."""

    def __init__(self, classifier: str, em: str, model_params: dict, fixed, *, tol: float,
                 max_iter: int, start: str, warm: bool, null: bool, focus: float | None,
                 tied: bool, kappa: float, nu: float, n_meanings: int,
                 discriminative_focus: bool = False, restart: bool = False):
        self.classifier, self.em, self.model_params, self.fixed = classifier, em, model_params, fixed
        self.tol, self.max_iter, self.start, self.warm, self.null = tol, max_iter, start, warm, null
        self.tied, self.kappa, self.nu, self.n_meanings = tied, kappa, nu, n_meanings
        self.focused = None if focus is None else FocusedEM(focus, tied)
        self.focused_fits = (FocusedFits() if discriminative_focus and focus is not None
                             and classifier != "gaussian" and em == "full" else None)
        self.starts = Starts(start == "unambiguous")
        self.restart = restart and classifier == "gaussian" and em == "full" and fixed is None and not warm
        self.shared: SharedSignals | None = None   # set by a FramePosterior for its frames
        self._data_kept = ((0, None, None), None)   # (signal count, last signal, origin), data

    def take(self, parent: np.ndarray) -> None:
        self.starts.take(parent)
        if self.focused is not None:
            self.focused.take(parent)
        if self.focused_fits is not None:
            self.focused_fits.take(parent)

    def new_model(self):
        return make_model(self.classifier, **self.model_params)

    def _data(self, X: np.ndarray, origin: np.ndarray, r: int) -> gaussian.GaussianData:
        """The first ``r`` learnt signals (and the reused ones) with the prior they give."""
        Xr = X[:r]

        def signals():
            every = Xr if self.fixed is None else np.vstack([self.fixed[0], Xr])
            prior_mean, prior_cov = gaussian_prior(every)
            Xo = Xr - origin
            return Xo, prior_mean - origin, prior_cov, Xo.T @ Xo

        shared = self.shared is not None and self.fixed is None and r == len(X)
        Xo, centre, prior_cov, scatter = (self.shared.get(X, origin, "signals", signals) if shared
                                          else signals())
        fixed = None if self.fixed is None else (self.fixed[0] - origin, self.fixed[1])
        return gaussian.GaussianData(Xo, fixed, centre, prior_cov, self.kappa, self.nu,
                                     self.n_meanings, scatter)

    def _null(self, data: gaussian.GaussianData, X: np.ndarray, origin: np.ndarray) -> float:
        """The null's score of every learnt signal (the same for every frame: no meanings)."""
        if not self.null:
            return 0.0
        if self.shared is None or self.fixed is not None:
            return gaussian.null_score(data)
        return self.shared.get(X, origin, ("null", data.kappa, data.nu),
                               lambda: gaussian.null_score(data))

    def converged_meanings(self, X: np.ndarray, origin: np.ndarray, log_z: np.ndarray,
                           max_iter: int = 100, tol: float = 1e-6,
                           resume: tuple[np.ndarray, np.ndarray] | None = None,
                           restart: np.ndarray | None = None) -> np.ndarray:
        """p(meaning | signal) (c, M, n) after full Gaussian EM run to convergence for the
        classes of ``log_z``: what the robot reports of the teacher is read from it
        (:mod:`.reliability`). ``resume``: (the meanings, the scores) where this step's EM from
        ``start`` stopped (the score's), to go on from there rather than start again (the same
        iterations: :mod:`.gaussian_few` for a tied covariance). ``restart``: the classes'
        masses; the RESTART_CLASSES most likely run EM from the signals' own groups too
        (:func:`.gaussian_few.groups`, mapped to the meanings each class's z favours), each
        keeping the fit of higher evidence: from its start EM can stop where the task's
        mistakes are heard as right answers (20 % mistakes, fresh takes: 79 nats below, 20 of
        30 counted; docs/results/reliability). Touches no cache: the score is unchanged."""
        key, data = self._data_kept
        if not (key[0] == len(X) and np.array_equal(key[1], X[-1]) and np.array_equal(key[2], origin)):
            data = self._data(X, origin, len(X))   # not the signals :meth:`scores` last had
        shared = gaussian_few.prepare(data) if self.tied and self.fixed is None else None
        if resume is None:
            meanings, evidence = self._converged(data, log_z, self.start, None, tol, max_iter)
        else:   # the score's EM ran max_iter of the iterations (the slow classes')
            meanings, evidence = self._converged(data, log_z, "z", resume, tol,
                                                 max_iter - self.max_iter, shared)
        if restart is not None and self.fixed is None and len(X) >= self.n_meanings:
            some = np.sort(np.argsort(-restart, kind="stable")[:RESTART_CLASSES])
            meanings[some], _ = self._from_groups(data, log_z[some], meanings[some], evidence[some], tol,
                                                  max_iter, shared, agreeing=RESTART_AGREEING)
        return meanings

    def _from_groups(self, data, log_z: np.ndarray, fits: np.ndarray, evidence: np.ndarray, tol: float,
                     max_iter: int, shared: tuple | None,
                     agreeing: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(fits, evidence) of the classes of ``log_z``, each replaced (in place) by the fit EM
        reaches from the signals' own groups (:func:`.gaussian_few.groups`, mapped to the
        meanings the class's z favours) where that fit's evidence is higher; without
        ``agreeing``, the classes whose fit labels every signal as the groups do are skipped
        (EM from there ends there)."""
        start = gaussian_few.mapped(gaussian_few.groups(data, self.n_meanings, GROUPS_TOL, GROUPS_ITER, shared),
                                    log_z)
        parts = (np.arange(len(start)) if agreeing
                 else np.flatnonzero((start.argmax(axis=1) != fits.argmax(axis=1)).any(axis=1)))
        if len(parts):
            other, other_evidence = self._converged(
                data, log_z[parts], "z", (start[parts], np.full(len(parts), np.inf)), tol, max_iter, shared,
                until=fits[parts])
            won = other_evidence > evidence[parts]
            fits[parts[won]], evidence[parts[won]] = other[won], other_evidence[won]
        return fits, evidence

    def _converged(self, data, log_z: np.ndarray, start: str, resume, tol: float,
                   max_iter: int, shared: tuple | None = None,
                   until: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(meanings, penalised evidence) of EM to convergence, going on from ``resume`` (the
        weights, their fit's evidence) for ``max_iter`` more iterations, or from ``start``;
        ``shared``: :func:`.gaussian_few.prepare` of ``data``; ``until``: as
        :func:`.gaussian_few.converge`'s (the engine's EM, where it runs, goes on)."""
        if resume is not None and self.tied and self.fixed is None:
            meanings, evidence = gaussian_few.converge(data, log_z, *resume, tol, max_iter, shared, until)
            if np.isfinite(meanings).all():
                return meanings, evidence
        if resume is not None:
            max_iter -= 1   # the engine refits the first from the meanings
        evidence, meanings, _, _ = gaussian.em_scores(
            data, log_z, np.empty(log_z.shape), tied=self.tied, start=start, tol=tol,
            max_iter=max_iter, starts=None if resume is None else (resume[0], None))
        return meanings, evidence

    def scores(self, X: np.ndarray, origin: np.ndarray, log_z: np.ndarray, weights: np.ndarray,
               log_other: np.ndarray, stats: RunningStatistics | None) -> EMScores:
        """``X`` the learnt signals (n, D), ``log_z`` (C, M, n), ``weights`` (C, M, n) the weights
        EM may start from (the previous step's, with ``warm``; left as they are: copied for the
        engines that write into them, not for focused EM, which copies only its classes'),
        ``log_other`` the classes' other evidence (which decides where EM focuses)."""
        focused = (self.classifier == "gaussian" and self.em == "full" and self.focused is not None
                   and self.focused.due(len(X)))
        if not focused:
            weights = weights.copy()
        if self.classifier != "gaussian":
            return self._discriminative(X, log_z, weights, log_other)
        n = len(X)
        data_at = lambda r: self._data(X, origin, r)

        def em(data, log_z_, weights_, starts_):
            return gaussian.em_scores(data, log_z_, weights_, tied=self.tied, start=self.start,
                                      warm=self.warm, tol=self.tol, max_iter=self.max_iter,
                                      starts=starts_)

        data = data_at(n)
        self._data_kept = ((n, X[-1].copy(), origin.copy()), data)   # for converged_meanings
        null = self._null(data, X, origin)
        if self.em == "none":
            every = X if self.fixed is None else np.vstack([self.fixed[0], X])
            mu, cov = stats.params(*gaussian_prior(every))
            scores, meanings = gaussian.one_step_scores(data, log_z, mu, cov, self.tied)
            return EMScores(scores, null, meanings, weights, [])
        starts = self.starts.of(log_z)
        if focused:
            scores, deferred, iterations = self.focused.scores(data, data_at, log_z, weights,
                                                               log_other, em, starts)
            return self._restarted(EMScores(scores, null, None, None, iterations, deferred=deferred),
                                   data, log_z, log_other)
        scores, meanings, iterations, params = em(data, log_z, weights, starts)
        if self.focused is not None:
            self.focused.store(n, params, scores, meanings)
        return self._restarted(EMScores(scores, null, meanings, weights, iterations), data, log_z, log_other)

    def _restarted(self, em: EMScores, data: gaussian.GaussianData, log_z: np.ndarray,
                   log_other: np.ndarray) -> EMScores:
        """With ``restart`` (``LearnerConfig.em_restart``): the classes within SCORE_RESTART_NATS
        of the best (at most SCORE_RESTART_TOP) go on with EM from where this step's capped EM
        stopped (SCORE_RESUME) and run it from the signals' own groups too (SCORE_GROUPS:
        :func:`.gaussian_few.groups`, each group given the meaning the class's z favours), each
        for up to SCORE_RESTART_ITER iterations, and keep the fit of highest evidence. Capped at
        ``max_iter`` from its start, the taught task's EM can stop tens of nats short, and from
        that start it can settle where the task's mistakes are heard as right answers (20 %
        mistakes: 79 nats below, docs/results/reliability); a task that calls them right then
        holds the belief (docs/results/calibration/restart). A function of the steps: the groups
        are of the signals, the classes chosen by this step's scores; the refresh
        (:mod:`.refresh`) keeps EM's capped fits."""
        C = len(em.scores)
        if not self.restart or log_z.shape[2] < self.n_meanings or not C:
            return em
        total = log_other + em.scores
        order = np.argsort(-total, kind="stable")[:SCORE_RESTART_TOP]
        some = np.sort(order[total[order] >= total[order[0]] - SCORE_RESTART_NATS])
        shared = gaussian_few.prepare(data) if self.tied else None
        meanings, _ = em.meanings_of(some)
        best, evidence = meanings, em.scores[some].copy()
        if SCORE_RESUME:   # EM goes on from where it stopped
            best, evidence = self._converged(data, log_z[some], "z", (meanings, evidence), self.tol,
                                             SCORE_RESTART_ITER, shared)
            evidence = np.maximum(evidence, em.scores[some])   # EM only climbs (but for rounding)
        if SCORE_GROUPS and (SCORE_GROUPS_GATE is None or heard_mistakes(
                best[np.searchsorted(some, order[0])], log_z[order[0]]) >= SCORE_GROUPS_GATE):
            best, evidence = self._from_groups(data, log_z[some], best, evidence, self.tol, SCORE_RESTART_ITER,
                                               shared)
        better = evidence > em.scores[some]
        if not better.any():
            return em
        scores = em.scores.copy()
        scores[some[better]] = evidence[better]
        return EMScores(scores, em.null, None, None, em.em_iterations, em.fits,
                        deferred=Restarted(em, some[better], best[better]))

    def _discriminative(self, X, log_z, weights, log_other) -> EMScores:
        """SVM or logistic regression (p(n | z) / p(n) = 1 without meaning: the null scores 0),
        with ``discriminative_focus`` focused after FOCUS_FROM signals (:class:`.FocusedFits`)."""
        model = self.new_model()

        def em(X_, log_z_, weights_, keep):
            return discriminative.em_scores(model, X_, self.fixed, log_z_, weights_, em=self.em,
                                            tol=self.tol, max_iter=self.max_iter, keep=keep)

        focused = self.focused_fits
        if focused is not None and focused.due(len(X)):
            scores, deferred, fits = focused.scores(em, X, log_z, weights, log_other)
            return EMScores(scores, 0.0, None, None, [], fits, deferred=deferred)
        keep = focused is not None and focused.keeps(len(X))
        scores, meanings, fits, kept = em(X, log_z, weights, keep)
        if keep:
            focused.store(len(X), scores, meanings, kept)
        return EMScores(scores, 0.0, meanings, weights, [], fits)
