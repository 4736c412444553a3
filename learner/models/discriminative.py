"""What SVM and logistic regression share: hard labels in, p(z | n) / p(z) out (II-A, III-A.4)."""

from __future__ import annotations

import copy
import warnings

import numpy as np

LOG_FLOOR = np.log(1e-12)


def _trusted_input():
    """scikit-learn without its per-call checks of parameters and finiteness: the learner fits
    hundreds of small models per step on signals it has already checked, and those checks
    cost more than the fits (the same model comes out)."""
    import sklearn

    return sklearn.config_context(assume_finite=True, skip_parameter_validation=True)


class _Discriminative:
    """Shared by SVM and logistic regression: hard labels in, p(z | n) / p(z) out.

    Neither model takes soft labels, so, as the paper says, the EM weights are thresholded:
    each signal gets the meaning of highest weight. A meaning with no signal, or a fit with a
    single meaning, carries no information: its likelihood is the constant 1.

    ``features(X, X_fit)`` is what the scikit-learn estimator sees of signals ``X`` when it is
    fitted on ``X_fit`` (the signals themselves, or the SVM's kernel). Many models fitted on the
    same signals (one per task hypothesis) can compute it once and pass it as ``features`` to
    :meth:`fit` and :meth:`log_likelihood`, which then give exactly what they give without it.
    """

    def _make(self):  # pragma: no cover - overridden
        raise NotImplementedError

    def features(self, X: np.ndarray, X_fit: np.ndarray) -> np.ndarray:
        return np.asarray(X, float)

    def fit(self, X: np.ndarray, W: np.ndarray, features: np.ndarray | None = None) -> "_Discriminative":
        X = np.asarray(X, float)
        W = np.asarray(W, float)
        self.n_meanings_ = W.shape[1]
        self.X_fit_ = X
        y = W.argmax(axis=1)
        self.classes_ = np.unique(y)
        self.prior_ = np.bincount(y, minlength=self.n_meanings_) / len(y)
        self.estimator_ = None
        if len(self.classes_) >= 2:
            est = self._make()
            with warnings.catch_warnings(), _trusted_input():
                warnings.simplefilter("ignore")
                try:
                    est.fit(self.features(X, X) if features is None else features, y)
                    self.estimator_ = est
                except ValueError:  # too few signals for the probability calibration
                    self.estimator_ = None
        return self

    def log_prior(self) -> float:
        return 0.0

    def log_likelihood_many(self, X_fit: np.ndarray, labels: np.ndarray, X: np.ndarray,
                            n_meanings: int, features_fit=None, features=None) -> np.ndarray:
        """``fit(X_fit, one-hot labels[u]).log_likelihood(X)`` for every row u of ``labels``
        (U, n_fit) at once, shape (U, n, M): one model per task hypothesis of a step."""
        return self.fit_many(X_fit, labels, n_meanings, features_fit).log_likelihood(X, features)

    def fit_many(self, X_fit: np.ndarray, labels: np.ndarray, n_meanings: int, features_fit=None):
        """The models of :meth:`log_likelihood_many`, kept to score other signals later (focused
        EM's refresh: :class:`learner.posterior.refresh.FocusedFits`)."""
        eye = np.eye(n_meanings)
        return _Fits([copy.copy(self).fit(X_fit, eye[y], features=features_fit) for y in labels],
                     n_meanings)

    def log_likelihood(self, X: np.ndarray, features: np.ndarray | None = None) -> np.ndarray:
        X = np.asarray(X, float)
        out = np.zeros((len(X), self.n_meanings_))
        if self.estimator_ is None:
            return out
        with _trusted_input():
            proba = self.estimator_.predict_proba(self.features(X, self.X_fit_) if features is None else features)
        cols = self.estimator_.classes_
        out[:, cols] = np.maximum(np.log(np.maximum(proba, 1e-12)), LOG_FLOOR) - np.log(self.prior_[cols])
        return out


class _Fits:
    """Fitted models, one per label vector: their log likelihoods of signals (U, n, M)."""

    def __init__(self, models: list, n_meanings: int):
        self.models, self.n_meanings = models, n_meanings

    def log_likelihood(self, X: np.ndarray, features: np.ndarray | None = None) -> np.ndarray:
        out = np.empty((len(self.models), len(X), self.n_meanings))
        for u, model in enumerate(self.models):
            out[u] = model.log_likelihood(X, features=features)
        return out


class BinaryFits:
    """Two-meaning models fitted at once, one per row of ``labels`` (U, n_fit): what they share.
    A row with one meaning only carries no information and scores 0; the others' p(meaning 1 |
    signal) becomes :meth:`_log_likelihood`, floored and divided by the row's prior."""

    def __init__(self, labels: np.ndarray):
        self.n_fits, self.n_fit = labels.shape
        self.ones = labels.sum(axis=1)
        self.both = np.flatnonzero((self.ones > 0) & (self.ones < self.n_fit))

    def _log_likelihood(self, p, n: int) -> np.ndarray:
        """(U, n, 2) from ``p()``, p(meaning 1) (len(both), n), asked only if some row has both."""
        out = np.zeros((self.n_fits, n, 2))
        both, ones = self.both, self.ones
        if len(both):
            p = p()
            proba = np.stack([1.0 - p, p], axis=2)
            prior = np.stack([1.0 - ones[both] / self.n_fit, ones[both] / self.n_fit], axis=1)
            out[both] = (np.maximum(np.log(np.maximum(proba, 1e-12)), LOG_FLOOR)
                         - np.log(prior)[:, None, :])
        return out
