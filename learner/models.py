"""Instruction models p(n | z, theta) (II-A, III-A.4), one small protocol for all.

Every model is configured in ``__init__``, learns in ``fit(X, W)`` from soft labels ``W``
(weights per signal and meaning: the EM weights) and answers ``log_likelihood(X)``: the log of
p(n_i | z = j, theta) per signal and meaning, up to a constant per signal.

A constant per signal never changes the comparison between task hypotheses: every hypothesis
scores the same signals, so the constant multiplies every likelihood L_k = prod_i ... by the
same factor prod_i c(n_i), which the normalisation of q cancels. That is what lets the
discriminative models use p(z | n) / p(z) = p(n | z) / p(n) as their likelihood.
"""

from __future__ import annotations

import copy
import functools
import warnings
from typing import Protocol

import numpy as np

LOG_FLOOR = np.log(1e-12)


class InstructionModel(Protocol):
    def fit(self, X: np.ndarray, W: np.ndarray) -> "InstructionModel": ...

    def log_likelihood(self, X: np.ndarray) -> np.ndarray: ...

    def log_prior(self) -> float:
        """log p(theta) of the fitted parameters (0 for models fitted by plain likelihood)."""
        ...


# --- Gaussian --------------------------------------------------------------------------------

def gaussian_prior(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shrinkage target: the pooled mean and covariance of all signals, whatever their labels.

    It does not depend on any labelling, so every hypothesis is shrunk towards the same thing.
    It is a full matrix because speech signals are strongly correlated across base words (a
    long or loud word is far from all of them). The floor, a thousandth of the signals' mean
    square, keeps it positive definite and on the signals' own scale from the first signal on.
    """
    mean = X.mean(axis=0)
    Xc = X - mean
    cov = Xc.T @ Xc / len(X)
    floor = 1e-3 * (np.trace(cov) / len(mean) + np.mean(mean**2)) + 1e-12
    return mean, cov + floor * np.eye(len(mean))


def gaussian_params(N, S, SS, prior_mean, prior_cov, kappa, nu, tied):
    """Shrunk weighted means and covariances from sufficient statistics.

    ``N`` (..., M), ``S`` (..., M, D), ``SS`` (..., M, D, D) are sums of w, w x and w x x^T.
    This is the posterior mean of a normal-inverse-Wishart prior centred on the pooled
    statistics with ``kappa`` pseudo-signals for the mean and ``nu`` for the covariance, so a
    meaning with no signal yet gets the pooled Gaussian and the covariance is full rank from
    the first signal on. With ``tied`` all meanings share one covariance.
    """
    mu = (S + kappa * prior_mean) / (N + kappa)[..., None]
    # scatter = SS + kappa m0 m0^T - (N + kappa) mu mu^T, built in place (this is the hot path).
    scatter = mu[..., :, None] * mu[..., None, :]
    scatter *= -(N + kappa)[..., None, None]
    scatter += SS
    scatter += kappa * np.outer(prior_mean, prior_mean)
    psi = nu * prior_cov
    if tied:
        cov = (psi + scatter.sum(axis=-3)) / (nu + N.sum(axis=-1))[..., None, None]
        cov = np.broadcast_to(cov[..., None, :, :], scatter.shape)
    else:
        scatter += psi
        scatter /= (nu + N)[..., None, None]
        cov = scatter
    return mu, cov


def gaussian_log_prior(mu, precision, logdet, prior_mean, prior_cov, kappa, nu, tied):
    """The log prior density (up to a constant) whose maximiser, with the data, is
    :func:`gaussian_params`: -nu/2 log|S| - nu/2 tr(Psi S^-1) - kappa/2 (mu - m0)^T S^-1 (mu - m0)
    per meaning (the covariance terms once when tied). Stacks (..., M, D[, D]) -> (...).

    It makes EM exactly monotone in the penalised evidence, which is what the learner
    maximises and scores, so that a hypothesis cannot win by shrinking a covariance onto a
    few signals.
    """
    r = mu - prior_mean
    mean_term = -0.5 * kappa * ((r[..., None, :] @ precision)[..., 0, :] * r).sum(axis=-1)
    trace = (precision * prior_cov).sum(axis=(-2, -1))  # tr(precision prior_cov), both symmetric
    cov_term = -0.5 * nu * (logdet + trace)
    if tied:
        return mean_term.sum(axis=-1) + cov_term[..., 0]
    return (mean_term + cov_term).sum(axis=-1)


def gaussian_log_density(X: np.ndarray, mu: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """log N(x_i | mu_j, cov_j), shape (n, M), by Cholesky (the plain reference way)."""
    n, d = X.shape
    out = np.empty((n, mu.shape[0]))
    for j in range(mu.shape[0]):
        L = np.linalg.cholesky(cov[j])
        y = np.linalg.solve(L, (X - mu[j]).T)
        out[:, j] = -0.5 * (np.sum(y * y, axis=0) + d * np.log(2 * np.pi)) - np.log(np.diag(L)).sum()
    return out


class GaussianModel:
    """One Gaussian per meaning: weighted mean and shrunk covariance (the paper's classifier).

    By default the meanings share one covariance (``tied``), estimated from every signal: a
    full 20-dimensional covariance per meaning is poorly determined from the few signals a
    meaning has early in teaching (4 meanings in guidance), and measured over seeded runs on
    the shipped speech database and on synthetic words, separate covariances made guidance
    runs end confidently wrong where tied ones learnt the task (see docs/design.md).
    ``nu`` (1 pseudo-signal) and ``kappa`` (0.01) are the prior's strengths.
    """

    def __init__(self, tied: bool = True, kappa: float = 0.01, nu: float = 1.0):
        self.tied = tied
        self.kappa = kappa
        self.nu = nu

    def fit(self, X: np.ndarray, W: np.ndarray) -> "GaussianModel":
        X = np.asarray(X, float)
        W = np.asarray(W, float)
        self.prior_mean_, self.prior_cov_ = gaussian_prior(X)
        N = W.sum(axis=0)
        S = W.T @ X
        SS = np.einsum("ij,id,ie->jde", W, X, X)
        self.means_, self.covariances_ = gaussian_params(
            N, S, SS, self.prior_mean_, self.prior_cov_, self.kappa, self.nu, self.tied)
        return self

    def log_likelihood(self, X: np.ndarray) -> np.ndarray:
        return gaussian_log_density(np.asarray(X, float), self.means_, self.covariances_)

    def log_prior(self) -> float:
        precision = np.linalg.inv(self.covariances_)
        logdet = np.linalg.slogdet(self.covariances_)[1]
        return float(gaussian_log_prior(self.means_, precision, logdet, self.prior_mean_,
                                        self.prior_cov_, self.kappa, self.nu, self.tied))


# --- Discriminative models -------------------------------------------------------------------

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
        eye = np.eye(n_meanings)
        out = np.empty((len(labels), len(X), n_meanings))
        for u, y in enumerate(labels):
            model = copy.copy(self).fit(X_fit, eye[y], features=features_fit)
            out[u] = model.log_likelihood(X, features=features)
        return out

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


def platt_sigmoid(F: np.ndarray, positive: np.ndarray, max_iter: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Platt's sigmoid P(positive | f) = 1 / (1 + exp(A f + B)) for every row of decision values
    ``F`` (U, n) with labels ``positive`` (U, n) bool, by the Newton method with backtracking of
    Lin, Lin and Weng (2007), on Platt's smoothed targets (N+ + 1) / (N+ + 2) and 1 / (N- + 2)."""
    n_pos = positive.sum(axis=1, keepdims=True)
    n_neg = positive.shape[1] - n_pos
    T = np.where(positive, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    A = np.zeros(len(F))
    B = np.log((n_neg[:, 0] + 1.0) / (n_pos[:, 0] + 1.0))

    def objective(a, b, f, t):
        z = a[:, None] * f + b[:, None]          # -log p = log(1 + e^z), -log(1 - p) = log(1 + e^-z)
        return (t * np.logaddexp(0.0, z) + (1.0 - t) * np.logaddexp(0.0, -z)).sum(axis=1)

    value = objective(A, B, F, T)
    active = np.arange(len(F))
    for _ in range(max_iter):
        f, t = F[active], T[active]
        z = A[active, None] * f + B[active, None]
        p = 1.0 / (1.0 + np.exp(z))               # P(positive)
        d1, d2 = t - p, p * (1.0 - p)
        g1, g2 = (d1 * f).sum(axis=1), d1.sum(axis=1)
        h11, h22, h21 = (d2 * f * f).sum(axis=1) + 1e-12, d2.sum(axis=1) + 1e-12, (d2 * f).sum(axis=1)
        det = h11 * h22 - h21 * h21
        dA, dB = -(h22 * g1 - h21 * g2) / det, -(-h21 * g1 + h11 * g2) / det
        gd = g1 * dA + g2 * dB
        step = np.ones(len(active))
        new = objective(A[active] + dA, B[active] + dB, f, t)
        for _ in range(30):  # backtrack where the sufficient decrease fails
            bad = new >= value[active] + 1e-4 * step * gd
            if not bad.any():
                break
            step[bad] *= 0.5
            new[bad] = objective(A[active][bad] + step[bad] * dA[bad], B[active][bad] + step[bad] * dB[bad],
                                 f[bad], t[bad])
        A[active] += step * dA
        B[active] += step * dB
        value[active] = new
        done = (np.abs(g1) < 1e-5) & (np.abs(g2) < 1e-5) | (step < 1e-9)
        active = active[~done]
        if not len(active):
            break
    return A, B


def _libsvm_fit(K: np.ndarray, y: np.ndarray, C: float, probability: bool, random_state: int):
    """scikit-learn's libsvm on a precomputed kernel, as ``SVC(kernel="precomputed")`` calls it:
    (support, support vectors, n_support, dual coefficients, intercept, probA, probB)."""
    from sklearn.svm import _libsvm

    _libsvm.set_verbosity_wrap(0)
    fitted = _libsvm.fit(
        np.ascontiguousarray(K, dtype=np.float64), y.astype(np.float64), svm_type=0,
        sample_weight=np.empty(0), class_weight=np.ones(int(y.max()) + 1), kernel="precomputed",
        C=C, nu=0.5, probability=probability, degree=3, shrinking=True, tol=1e-3, cache_size=200,
        coef0=0.0, gamma=0.0, epsilon=0.0, max_iter=-1, random_seed=_libsvm_seed(random_state))
    return fitted[:7]


@functools.lru_cache(maxsize=None)
def _libsvm_seed(random_state: int) -> int:
    """The seed SVC gives libsvm for ``random_state`` (it matters only for the CV of probability=True)."""
    return int(np.random.RandomState(random_state).randint(np.iinfo("i").max))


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
        self._fitted = _libsvm_fit(K, yi, self.C, not binary, self.random_state)
        if binary:
            A, B = platt_sigmoid(_decision(self._fitted, K)[None, :], (yi == 1)[None, :])
            self._sigmoid = (A[0], B[0])
        return self

    def predict_proba(self, K: np.ndarray) -> np.ndarray:
        if len(self.classes_) == 2:
            A, B = self._sigmoid
            p = 1.0 / (1.0 + np.exp(A * _decision(self._fitted, K) + B))
            return np.column_stack([1.0 - p, p])
        from sklearn.svm import _libsvm

        support, sv, n_support, dual, intercept, prob_a, prob_b = self._fitted
        return _libsvm.predict_proba(
            np.ascontiguousarray(K, dtype=np.float64), support, sv, n_support, dual, intercept,
            prob_a, prob_b, svm_type=0, kernel="precomputed", degree=3, cache_size=200, coef0=0.0,
            gamma=0.0)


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
        out = np.zeros((len(labels), len(Kx), 2))
        ones = labels.sum(axis=1)
        both = np.flatnonzero((ones > 0) & (ones < labels.shape[1]))  # one meaning: no information
        if len(both):
            fits = [_libsvm_fit(K, labels[u], self.C, False, self.random_state) for u in both]
            A, B = platt_sigmoid(np.stack([_decision(f, K) for f in fits]), labels[both] == 1)
            Fx = np.stack([_decision(f, Kx) for f in fits])
            p = 1.0 / (1.0 + np.exp(A[:, None] * Fx + B[:, None]))
            proba = np.stack([1.0 - p, p], axis=2)
            prior = np.stack([1.0 - ones[both] / labels.shape[1], ones[both] / labels.shape[1]], axis=1)
            out[both] = (np.maximum(np.log(np.maximum(proba, 1e-12)), LOG_FLOOR)
                         - np.log(prior)[:, None, :])
        return out

    def _make(self):
        if not self.exact_sklearn:
            return _PlattSVC(self.C, self.random_state)
        from sklearn.svm import SVC

        return SVC(C=self.C, kernel="precomputed", probability=True, random_state=self.random_state)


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
        X_fit, X = np.asarray(X_fit, float), np.asarray(X, float)
        out = np.zeros((len(labels), len(X), 2))
        ones = labels.sum(axis=1)
        both = np.flatnonzero((ones > 0) & (ones < labels.shape[1]))  # one meaning: no information
        if len(both):
            theta = _newton_logistic(X_fit, labels[both].astype(float), self.C)
            p = 1.0 / (1.0 + np.exp(-(theta[:, :-1] @ X.T + theta[:, -1:])))
            proba = np.stack([1.0 - p, p], axis=2)
            prior = np.stack([1.0 - ones[both] / labels.shape[1], ones[both] / labels.shape[1]], axis=1)
            out[both] = (np.maximum(np.log(np.maximum(proba, 1e-12)), LOG_FLOOR)
                         - np.log(prior)[:, None, :])
        return out


CLASSIFIERS = {"gaussian": GaussianModel, "svm": SVMModel, "logreg": LogisticModel}


def make_model(name: str, **params) -> InstructionModel:
    try:
        return CLASSIFIERS[name](**params)
    except KeyError:
        raise ValueError(f"unknown classifier '{name}': use one of {', '.join(CLASSIFIERS)}") from None
