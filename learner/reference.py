"""The plain reference: Algorithm 2 as a loop over every hypothesis, refitting from scratch.

This is how the original code works (every hypothesis's classifier refitted every step).
It is slow and obviously correct; the tests and ``parlance bench learner`` compare the
vectorised :class:`learner.posterior.TaskPosterior` with it. Like the fast path, full EM
starts each step from z, and with ``warm_start`` (Gaussian) from the better of z and the
weights the hypothesis ended the previous step with.
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from parlance.learner.em import fit_em, normalise
from parlance.learner.frames import Frame, known_signal_likelihood
from parlance.learner.models import make_model
from parlance.learner.posterior import null_penalty


class ReferencePosterior:
    def __init__(self, optimal: np.ndarray, frame: Frame, classifier: str = "gaussian",
                 em: str = "full", score: str = "batch", alpha: float = 0.1,
                 button_error: float = 0.1, model_params: dict | None = None,
                 tol: float = 1e-3, max_iter: int = 5, warm_start: bool = False, start: str = "z",
                 null: bool = True):
        self.optimal, self.frame, self.classifier, self.em, self.score = optimal, frame, classifier, em, score
        self.start, self.null = start, null
        self.alpha, self.button_error, self.model_params = alpha, button_error, dict(model_params or {})
        self.tol, self.max_iter, self.warm_start = tol, max_iter, warm_start
        self._warm = warm_start and classifier == "gaussian" and em == "full"
        self.steps: list[tuple] = []
        self.weights = [np.zeros((0, len(frame.meanings))) for _ in range(optimal.shape[0])]
        self._prequential = np.zeros(optimal.shape[0])  # running sum, and how many signals it covers
        self._scored = 1

    def add_step(self, state, action, next_state, signal=None, button=None) -> None:
        self.steps.append((state, action, next_state, signal, button))
        if self._warm and any(st[3] is not None for st in self.steps):
            # EM is warm-started at every step, as in the fast path: each step's EM starts
            # from the weights the previous step's ended with, and a query starts from them too.
            self.weights = self._scores()[1]

    def log_likelihood(self) -> np.ndarray:
        """log L_k for every hypothesis, each refitted from scratch on all the steps."""
        return self._scores()[0]

    def _z(self, k: int) -> np.ndarray:
        table = self.frame.code_table(self.alpha)
        z = np.empty((len(self.steps), len(self.frame.meanings)))
        for i, (s, a, s2, _, button) in enumerate(self.steps):
            z[i] = table[self.frame.codes(self.optimal[k : k + 1], s, a, s2)[0]]
            if button is not None:
                z[i] *= known_signal_likelihood(self.frame, button, self.button_error)
        return z

    def _scores(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """log L_k of every hypothesis and the EM weights each ended with (the warm start of
        the next step); the prequential running sums advance over the signals not yet scored."""
        words = [i for i, st in enumerate(self.steps) if st[3] is not None]
        other = [i for i in range(len(self.steps)) if i not in set(words)]
        X = np.array([self.steps[i][3] for i in words], dtype=float)
        out = np.empty(self.optimal.shape[0])
        weights = list(self.weights)
        for k in range(self.optimal.shape[0]):
            z = self._z(k)
            total = float(np.log(z[other].sum(axis=1)).sum())
            if words and self.score == "batch":
                init = None
                if self._warm:
                    init = np.vstack([self.weights[k], normalise(z[words[len(self.weights[k]):]])])
                _, weights[k], ev = fit_em(self._model(), X, z[words], em=self.em, tol=self.tol,
                                           max_iter=self.max_iter, init=init, start=self.start)
                total += ev
            elif words:  # prequential: each new signal scored by the one-step model of those before it
                for t in range(self._scored, len(words)):
                    model = self._model().fit(X[:t], normalise(z[words[:t]]))
                    ll = model.log_likelihood(X[t : t + 1])[0]
                    with np.errstate(divide="ignore"):
                        self._prequential[k] += float(logsumexp(ll + np.log(z[words[t]])))
                total += self._prequential[k]
            out[k] = total
        self._scored = max(self._scored, len(words))
        if self.null and words and self.score == "batch":
            out -= null_penalty(self.classifier, len(self.frame.meanings), X.shape[1], len(words),
                                self.model_params.get("tied", True))
        return out, weights

    def null_log_likelihood(self) -> np.ndarray:
        """log L(xi_k, the words mean nothing): every step's known evidence under xi_k, and one
        model for every word."""
        words = [st[3] for st in self.steps if st[3] is not None]
        out = np.array([float(np.log(self._z(k).sum(axis=1)).sum()) for k in range(self.optimal.shape[0])])
        if not words or self.classifier != "gaussian":
            return out  # a discriminative model's p(n | z) / p(n) is 1 without meaning
        X = np.array(words, dtype=float)
        if self.score == "prequential":
            for t in range(1, len(X)):
                model = self._model().fit(X[:t], np.ones((t, 1)))
                out += float(model.log_likelihood(X[t : t + 1])[0, 0])
            return out
        model = self._model().fit(X, np.ones((len(X), 1)))
        return out + float(model.log_likelihood(X)[:, 0].sum() + model.log_prior())

    def posterior(self) -> np.ndarray:
        """q over the tasks, summed over whether the words mean something (prior ``1/2``)."""
        ll = self.log_likelihood()
        if not self.null or not any(st[3] is not None for st in self.steps):
            q = np.exp(ll - ll.max())
            return q / q.sum()
        null = self.null_log_likelihood()
        top = max(ll.max(), null.max())
        q = np.exp(ll - top) + np.exp(null - top)
        return q / q.sum()

    def _model(self):
        return make_model(self.classifier, **self.model_params)
