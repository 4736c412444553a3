"""An RBF support vector machine with Platt's probabilities (III-A.4: sigma = 1000, C = 0.1)."""

from __future__ import annotations

import numpy as np

from parlance.learner.models import libsvm
from parlance.learner.models.discriminative import BinaryFits, _Discriminative


def platt_sigmoid(F: np.ndarray, positive: np.ndarray, max_iter: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Platt's sigmoid P(positive | f) = 1 / (1 + exp(A f + B)) for every row of decision values
    ``F`` (U, n) with labels ``positive`` (U, n) bool, by the Newton method with backtracking of
    Lin, Lin and Weng (2007), on Platt's smoothed targets (N+ + 1) / (N+ + 2) and 1 / (N- + 2)."""
    n_pos = positive.sum(axis=1, keepdims=True)
    n_neg = positive.shape[1] - n_pos
    T = np.where(positive, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    A = np.zeros(len(F))
    B = np.log((n_neg[:, 0] + 1.0) / (n_pos[:, 0] + 1.0))

    def objective(a, b, f, t, u):               # u = 1 - t; also returns z, the next step's
        z = a[:, None] * f + b[:, None]          # -log p = log(1 + e^z), -log(1 - p) = log(1 + e^-z)
        soft = np.logaddexp(0.0, -np.abs(z))     # both from one log1p(e^-|z|): see _softplus_pair
        up, down = _softplus_pair(z, soft)
        return (t * up + u * down).sum(axis=1), z

    # The rows still iterating, each with its own state, taken out as the rows converge.
    rows, a, b, f, t, u = np.arange(len(F)), A.copy(), B.copy(), F, T, 1.0 - T
    value, z = objective(a, b, f, t, u)
    for _ in range(max_iter):
        p = 1.0 / (1.0 + np.exp(z))               # P(positive)
        d1, d2 = t - p, p * (1.0 - p)
        g1, g2 = (d1 * f).sum(axis=1), d1.sum(axis=1)
        df = d2 * f
        h11, h22, h21 = (df * f).sum(axis=1) + 1e-12, d2.sum(axis=1) + 1e-12, df.sum(axis=1)
        det = h11 * h22 - h21 * h21
        dA, dB = -(h22 * g1 - h21 * g2) / det, -(-h21 * g1 + h11 * g2) / det
        gd = g1 * dA + g2 * dB
        step = np.ones(len(rows))
        new, z = objective(a + dA, b + dB, f, t, u)
        for _ in range(30):  # backtrack where the sufficient decrease fails
            bad = new >= value + 1e-4 * step * gd
            if not bad.any():
                break
            step[bad] *= 0.5
            new[bad], z[bad] = objective(a[bad] + step[bad] * dA[bad], b[bad] + step[bad] * dB[bad],
                                         f[bad], t[bad], u[bad])
        a, b, value = a + step * dA, b + step * dB, new   # z is the new point's already
        done = (np.abs(g1) < 1e-5) & (np.abs(g2) < 1e-5) | (step < 1e-9)
        if done.any():
            A[rows[done]], B[rows[done]] = a[done], b[done]
            keep = ~done
            rows, a, b, f, t, u, value, z = (x[keep] for x in (rows, a, b, f, t, u, value, z))
        if not len(rows):
            break
    A[rows], B[rows] = a, b                      # rows that ran out of iterations
    return A, B


def _softplus_pair(z: np.ndarray, soft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.logaddexp(0, z) and np.logaddexp(0, -z) to the bit from ``soft`` = np.logaddexp(0, -|z|):
    numpy's logaddexp(0, x) is x + log1p(e^-x) for x > 0 and log1p(e^x) otherwise (log 2 at 0),
    so both share one exponential and one logarithm, half the objective's cost."""
    return np.where(z > 0, soft + z, soft), np.where(z < 0, soft - z, soft)


def _decision(fitted, K: np.ndarray) -> np.ndarray:
    """libsvm's binary decision value f(x) = sum_i alpha_i y_i K(x, x_i) - rho (> 0: the first class)."""
    support, _, _, dual, intercept = fitted[:5]
    return K[:, support] @ dual[0] + intercept[0]


class _PlattSVC:
    """An SVM with Platt's probabilities, on scikit-learn's libsvm with a precomputed kernel.

    Two classes: one libsvm solve, then Platt's sigmoid (:func:`platt_sigmoid`) fitted on the
    training decision values, as Platt (1999) allows, with his smoothed targets against the
    bias. scikit-learn's ``SVC(probability=True)`` fits the sigmoid on 5-fold cross-validated
    decision values instead: six solves per fit, and the learner fits hundreds of SVMs per step
    (the cost that made the paper's authors drop the SVM). More classes: libsvm's own
    (cross-validated, pairwise-coupled) probabilities. libsvm is called directly, with SVC's
    arguments: SVC's input checks cost more than the solve on these small problems.
    """

    def __init__(self, C: float, random_state: int):
        self.C, self.random_state = C, random_state

    def fit(self, K: np.ndarray, y: np.ndarray) -> "_PlattSVC":
        self.classes_, yi = np.unique(y, return_inverse=True)
        binary = len(self.classes_) == 2
        self._fitted = libsvm.fit(K, yi, self.C, not binary, self.random_state)
        if binary:
            A, B = platt_sigmoid(_decision(self._fitted, K)[None, :], (yi == 1)[None, :])
            self._sigmoid = (A[0], B[0])
        return self

    def predict_proba(self, K: np.ndarray) -> np.ndarray:
        if len(self.classes_) == 2:
            A, B = self._sigmoid
            p = 1.0 / (1.0 + np.exp(A * _decision(self._fitted, K) + B))
            return np.column_stack([1.0 - p, p])
        return libsvm.predict_proba(self._fitted, K)


class _PlattFits(BinaryFits):
    """Binary Platt SVMs, one per row of ``labels`` on one kernel ``K``, that score any signals
    later (:meth:`log_likelihood`: ``fit(...).log_likelihood`` of each, as (U, n, 2))."""

    def __init__(self, K: np.ndarray, labels: np.ndarray, C: float, random_state: int):
        super().__init__(labels)
        if len(self.both):
            self.fits = [libsvm.fit(K, labels[u], C, False, random_state) for u in self.both]
            self.F = np.stack([_decision(f, K) for f in self.fits])
            self.A, self.B = platt_sigmoid(self.F, labels[self.both] == 1)

    def log_likelihood(self, X: np.ndarray, Kx: np.ndarray, on_fit: bool = False) -> np.ndarray:
        """``Kx`` the kernel between the signals and the fitted ones; ``on_fit``: they are the
        fitted signals (their decision values are the fit's)."""
        def p():
            Fx = self.F if on_fit else np.stack([_decision(f, Kx) for f in self.fits])
            return 1.0 / (1.0 + np.exp(self.A[:, None] * Fx + self.B[:, None]))

        return self._log_likelihood(p, len(Kx))


class SVMModel(_Discriminative):
    """An RBF support vector machine with Platt-scaled probabilities (scikit-learn's libsvm).

    The paper's sigma = 1000 and C = 0.1 were chosen for its raw DTW distances, whose spread
    is of the order of sigma. Restated for any feature scale: gamma = 1 / (2 sigma^2) with
    sigma^2 = D * Var(X) / 2, which is scikit-learn's ``gamma="scale"`` (the kernel width
    follows the overall spread of the signals), and C = 0.1 as in the paper.

    The SVM is given the RBF kernel matrix precomputed, which is the same SVM as
    ``kernel="rbf"`` (to rounding) and lets all hypotheses of a step share one kernel matrix
    (:meth:`features`). Probabilities are Platt's, fitted on the training decision values
    (:class:`_PlattSVC`); ``exact_sklearn=True`` fits scikit-learn's ``SVC(probability=True)``
    instead, whose sigmoid is cross-validated (about ten times slower).
    """

    def __init__(self, C: float = 0.1, gamma: str | float = "scale", random_state: int = 0,
                 exact_sklearn: bool = False):
        self.C = C
        self.gamma = gamma
        self.random_state = random_state
        self.exact_sklearn = exact_sklearn

    def _gamma(self, X_fit: np.ndarray) -> float:
        if self.gamma != "scale":
            return float(self.gamma)
        var = X_fit.var()
        return 1.0 / (X_fit.shape[1] * var) if var != 0 else 1.0  # as scikit-learn's "scale"

    def features(self, X: np.ndarray, X_fit: np.ndarray) -> np.ndarray:
        """The RBF kernel between ``X`` and the training signals ``X_fit``."""
        from sklearn.metrics.pairwise import rbf_kernel

        return rbf_kernel(np.asarray(X, float), np.asarray(X_fit, float), gamma=self._gamma(X_fit))

    def log_likelihood_many(self, X_fit: np.ndarray, labels: np.ndarray, X: np.ndarray,
                            n_meanings: int, features_fit=None, features=None) -> np.ndarray:
        if n_meanings != 2 or self.exact_sklearn:
            return super().log_likelihood_many(X_fit, labels, X, n_meanings, features_fit, features)
        K = self.features(X_fit, X_fit) if features_fit is None else features_fit
        Kx = self.features(X, X_fit) if features is None else features
        return self.fit_many(X_fit, labels, n_meanings, K).log_likelihood(X, Kx, on_fit=Kx is K)

    def fit_many(self, X_fit: np.ndarray, labels: np.ndarray, n_meanings: int, features_fit=None):
        if n_meanings != 2 or self.exact_sklearn:
            return super().fit_many(X_fit, labels, n_meanings, features_fit)
        K = self.features(X_fit, X_fit) if features_fit is None else features_fit
        return _PlattFits(K, labels, self.C, self.random_state)

    def _make(self):
        if not self.exact_sklearn:
            return _PlattSVC(self.C, self.random_state)
        from sklearn.svm import SVC

        return SVC(C=self.C, kernel="precomputed", probability=True, random_state=self.random_state)
