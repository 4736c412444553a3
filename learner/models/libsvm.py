"""The one place that touches scikit-learn's private libsvm binding (``sklearn.svm._libsvm``).

The learner fits hundreds of small SVMs per step, all on one precomputed kernel; ``SVC``'s
public ``fit`` checks its input and, with ``probability=True``, cross-validates five times
per fit, which costs more than the solves. Calling libsvm as ``SVC(kernel="precomputed")``
does is the same SVM, but the binding is private: its signature is checked once here
(:func:`check`, run at start-up by the server and the SVM's first use) and pyproject.toml
bounds scikit-learn's version to the releases it was checked on.
"""

from __future__ import annotations

import functools
import inspect

import numpy as np

#: scikit-learn releases whose private libsvm binding this adapter was written against.
CHECKED_VERSIONS = ">=1.4,<1.10"

_FIT_ARGUMENTS = ("svm_type", "sample_weight", "class_weight", "kernel", "C", "nu", "probability",
                  "degree", "shrinking", "tol", "cache_size", "coef0", "gamma", "epsilon",
                  "max_iter", "random_seed")


class LibsvmUnavailable(RuntimeError):
    """scikit-learn's private libsvm binding is not what this adapter expects."""


@functools.lru_cache(maxsize=1)
def _binding():
    import sklearn

    try:
        from sklearn.svm import _libsvm
    except ImportError as exc:  # pragma: no cover - depends on the installed scikit-learn
        raise LibsvmUnavailable(
            f"scikit-learn {sklearn.__version__} has no sklearn.svm._libsvm; Parlance's SVM was "
            f"checked with scikit-learn {CHECKED_VERSIONS}. Install a version in that range.") from exc
    for name in ("fit", "predict_proba", "set_verbosity_wrap"):
        if not hasattr(_libsvm, name):  # pragma: no cover
            raise LibsvmUnavailable(f"sklearn.svm._libsvm.{name} is missing in scikit-learn "
                                    f"{sklearn.__version__} (checked with {CHECKED_VERSIONS}).")
    try:
        params = inspect.signature(_libsvm.fit).parameters
    except (TypeError, ValueError):  # a Cython function without a signature: trust the names
        params = None
    if params is not None and not set(_FIT_ARGUMENTS) <= set(params):  # pragma: no cover
        missing = sorted(set(_FIT_ARGUMENTS) - set(params))
        raise LibsvmUnavailable(f"sklearn.svm._libsvm.fit of scikit-learn {sklearn.__version__} "
                                f"lacks {missing} (checked with {CHECKED_VERSIONS}).")
    _libsvm.set_verbosity_wrap(0)
    return _libsvm


def check() -> None:
    """Fail loudly (LibsvmUnavailable) if the binding is not usable: a two-signal SVM must fit."""
    K = np.array([[1.0, 0.1], [0.1, 1.0]])
    fitted = fit(K, np.array([0, 1]), C=1.0, probability=False, random_state=0)
    if len(fitted) != 7 or len(fitted[0]) != 2:  # pragma: no cover
        raise LibsvmUnavailable("sklearn.svm._libsvm.fit returned an unexpected result.")


def fit(K: np.ndarray, y: np.ndarray, C: float, probability: bool, random_state: int):
    """libsvm on a precomputed kernel, as ``SVC(kernel="precomputed")`` calls it:
    (support, support vectors, n_support, dual coefficients, intercept, probA, probB)."""
    fitted = _binding().fit(
        np.ascontiguousarray(K, dtype=np.float64), y.astype(np.float64), svm_type=0,
        sample_weight=np.empty(0), class_weight=np.ones(int(y.max()) + 1), kernel="precomputed",
        C=C, nu=0.5, probability=probability, degree=3, shrinking=True, tol=1e-3, cache_size=200,
        coef0=0.0, gamma=0.0, epsilon=0.0, max_iter=-1, random_seed=_seed(random_state))
    return fitted[:7]


def predict_proba(fitted, K: np.ndarray) -> np.ndarray:
    """libsvm's own (pairwise-coupled) probabilities of a model fitted with probability=True."""
    support, sv, n_support, dual, intercept, prob_a, prob_b = fitted
    return _binding().predict_proba(
        np.ascontiguousarray(K, dtype=np.float64), support, sv, n_support, dual, intercept,
        prob_a, prob_b, svm_type=0, kernel="precomputed", degree=3, cache_size=200, coef0=0.0,
        gamma=0.0)


@functools.lru_cache(maxsize=None)
def _seed(random_state: int) -> int:
    """The seed SVC gives libsvm for ``random_state`` (it matters only for the CV of probability=True)."""
    return int(np.random.RandomState(random_state).randint(np.iinfo("i").max))
