"""Logistic regression on hard labels (III-A.4), all hypotheses of a step fitted at once."""

from __future__ import annotations

import numpy as np

from parlance.learner.models.discriminative import BinaryFits, _Discriminative


def _newton_logistic(X: np.ndarray, Y: np.ndarray, C: float, tol: float = 1e-10,
                     max_iter: int = 100) -> np.ndarray:
    """Binary L2 logistic regressions, one per row of ``Y`` (U, n) in {0, 1}, on shared signals
    ``X`` (n, D): the minimisers (U, D + 1), intercept last and unpenalised, of

        1/2 |w|^2 + C sum_i log(1 + exp(-(2 y_i - 1)(w . x_i + b)))

    which is scikit-learn's ``LogisticRegression(C=C)``. Damped Newton steps, all rows at once.
    """
    Xb = np.hstack([X, np.ones((len(X), 1))])
    U, P = len(Y), Xb.shape[1]
    pen = np.ones(P)
    pen[-1] = 0.0
    theta = np.zeros((U, P))

    def objective(th, y):
        z = th @ Xb.T
        return C * (np.logaddexp(0.0, z) - y * z).sum(axis=1) + 0.5 * (th * th * pen).sum(axis=1)

    f = objective(theta, Y)
    active = np.arange(U)
    for _ in range(max_iter):
        th = theta[active]
        p = 1.0 / (1.0 + np.exp(-(th @ Xb.T)))
        grad = C * (p - Y[active]) @ Xb + th * pen
        H = (Xb.T[None, :, :] * (C * p * (1.0 - p))[:, None, :]) @ Xb + np.diag(pen)
        step = np.linalg.solve(H, grad[..., None])[..., 0]
        t = np.ones(len(active))
        for _ in range(30):  # halve the step where it does not decrease the objective
            new = objective(th - t[:, None] * step, Y[active])
            worse = new > f[active] + 1e-12 * np.abs(f[active])
            if not worse.any():
                break
            t[worse] *= 0.5
        theta[active] = th - t[:, None] * step
        f[active] = new
        done = np.abs(t[:, None] * step).max(axis=1) < tol
        active = active[~done]
        if not len(active):
            break
    return theta


class _NewtonLogistic:
    """A binary logistic regression as scikit-learn's ``LogisticRegression(C)`` defines it,
    solved to machine precision by :func:`_newton_logistic` (more than one class: sklearn's)."""

    def __init__(self, C: float):
        self.C = C

    def fit(self, X: np.ndarray, y: np.ndarray) -> "_NewtonLogistic":
        self.classes_ = np.unique(y)
        if len(self.classes_) != 2:
            from sklearn.linear_model import LogisticRegression

            self._sklearn = LogisticRegression(C=self.C, solver="newton-cholesky", max_iter=200).fit(X, y)
            return self
        self._sklearn = None
        self.theta_ = _newton_logistic(X, (y == self.classes_[1]).astype(float)[None, :], self.C)[0]
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        if self._sklearn is not None:
            return self._sklearn.predict_proba(X)
        p = 1.0 / (1.0 + np.exp(-(X @ self.theta_[:-1] + self.theta_[-1])))
        return np.column_stack([1.0 - p, p])


class LogisticModel(_Discriminative):
    """Logistic regression on hard labels: scikit-learn's ``LogisticRegression(C)`` model.

    Two meanings (feedback) are solved by batched Newton steps (:func:`_newton_logistic`,
    tested against scikit-learn), which lets :meth:`log_likelihood_many` fit every hypothesis
    of a step at once; more meanings use scikit-learn's solver. ``exact_sklearn=True`` always
    fits scikit-learn's estimator (the same optimum, to its tolerance).
    """

    def __init__(self, C: float = 1.0, exact_sklearn: bool = False):
        self.C = C
        self.exact_sklearn = exact_sklearn

    def _make(self):
        if not self.exact_sklearn:
            return _NewtonLogistic(self.C)
        from sklearn.linear_model import LogisticRegression

        return LogisticRegression(C=self.C, solver="newton-cholesky", max_iter=200)

    def log_likelihood_many(self, X_fit: np.ndarray, labels: np.ndarray, X: np.ndarray,
                            n_meanings: int, features_fit=None, features=None) -> np.ndarray:
        if n_meanings != 2 or self.exact_sklearn:
            return super().log_likelihood_many(X_fit, labels, X, n_meanings, features_fit, features)
        return self.fit_many(X_fit, labels, n_meanings).log_likelihood(X, None)

    def fit_many(self, X_fit: np.ndarray, labels: np.ndarray, n_meanings: int, features_fit=None):
        if n_meanings != 2 or self.exact_sklearn:
            return super().fit_many(X_fit, labels, n_meanings, features_fit)
        return _NewtonFits(np.asarray(X_fit, float), labels, self.C)


class _NewtonFits(BinaryFits):
    """Binary logistic regressions, one per row of ``labels``, fitted at once, that score any
    signals later (:meth:`log_likelihood`, (U, n, 2))."""

    def __init__(self, X_fit: np.ndarray, labels: np.ndarray, C: float):
        super().__init__(labels)
        if len(self.both):
            self.theta = _newton_logistic(X_fit, labels[self.both].astype(float), C)

    def log_likelihood(self, X: np.ndarray, features=None) -> np.ndarray:
        X = np.asarray(X, float)
        return self._log_likelihood(
            lambda: 1.0 / (1.0 + np.exp(-(self.theta[:, :-1] @ X.T + self.theta[:, -1:]))), len(X))
