"""The fast SVM of learner.models (scikit-learn's libsvm called directly) is scikit-learn's SVC."""

import numpy as np
import pytest

from parlance.learner.models import SVMModel


@pytest.mark.parametrize("n, seed", [(8, 1), (40, 2), (150, 3)])
def test_the_fast_svm_is_svc_up_to_where_platt_sigmoid_is_fitted(n, seed):
    from sklearn.svm import SVC

    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 20)) * 0.1
    y = rng.integers(2, size=n)
    y[:2] = [0, 1]
    X[y == 1] += 0.1
    fast = SVMModel().fit(X, np.eye(2)[y])
    K = fast.features(X, X)
    svc = SVC(C=0.1, kernel="precomputed").fit(K, y)
    from parlance.learner.models.svm import _decision

    assert np.allclose(_decision(fast.estimator_._fitted, K), -svc.decision_function(K), atol=1e-10)
    p = fast.estimator_.predict_proba(K)[:, 1]
    assert np.all(np.diff(p[np.argsort(svc.decision_function(K))]) >= -1e-12)  # monotone in f
    slow = SVMModel(exact_sklearn=True).fit(X, np.eye(2)[y]).estimator_.predict_proba(K)[:, 1]
    if n >= 100:  # both calibrate: on average they agree about which meaning a word has
        assert np.mean((p > 0.5) == (slow > 0.5)) > 0.9


def test_platt_sigmoid_is_the_maximum_likelihood_fit_on_smoothed_targets():
    from scipy.optimize import minimize

    from parlance.learner.models import platt_sigmoid

    rng = np.random.default_rng(6)
    f = rng.normal(size=50)
    pos = f + rng.normal(size=50) > 0
    A, B = platt_sigmoid(f[None], pos[None])
    t = np.where(pos, (pos.sum() + 1) / (pos.sum() + 2), 1 / ((~pos).sum() + 2))

    def nll(ab):
        z = ab[0] * f + ab[1]
        return np.sum(t * np.logaddexp(0, z) + (1 - t) * np.logaddexp(0, -z))

    best = minimize(nll, [0.0, 0.0], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12}).x
    assert np.allclose([A[0], B[0]], best, atol=1e-4)


def test_the_kernel_shared_by_many_fits_gives_the_same_model():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(30, 20))
    W = np.eye(2)[rng.integers(2, size=30)]
    model = SVMModel()
    K = model.features(X, X)
    assert np.array_equal(model.fit(X, W, features=K).log_likelihood(X, features=K),
                          SVMModel().fit(X, W).log_likelihood(X))


def _labelled(rng, n):
    X = rng.normal(size=(n, 20)) * 0.1
    y = rng.integers(2, size=n)
    y[:2] = [0, 1]
    X[y == 1] += 0.03
    return X, y


@pytest.mark.parametrize("n, seed", [(4, 0), (30, 1), (200, 2)])
def test_the_newton_logistic_regression_is_scikit_learns(n, seed):
    from sklearn.linear_model import LogisticRegression

    from parlance.learner.models import LogisticModel

    X, y = _labelled(np.random.default_rng(seed), n)
    ours = LogisticModel().fit(X, np.eye(2)[y])
    theirs = LogisticRegression(C=1.0, solver="newton-cholesky", tol=1e-12, max_iter=500).fit(X, y)
    assert np.allclose(ours.estimator_.predict_proba(X), theirs.predict_proba(X), atol=1e-8)


@pytest.mark.parametrize("make", ["svm", "logreg"])
def test_many_models_at_once_are_the_models_one_by_one(make):
    from parlance.learner.models import make_model

    rng = np.random.default_rng(5)
    X, _ = _labelled(rng, 25)
    labels = rng.integers(2, size=(6, 25))
    labels[0] = 0  # one meaning only: no information
    model = make_model(make)
    F, G = model.features(X, X), model.features(X[:7], X)
    many = model.log_likelihood_many(X, labels, X[:7], 2, F, G)
    for u, y in enumerate(labels):
        one = make_model(make).fit(X, np.eye(2)[y]).log_likelihood(X[:7])
        assert np.allclose(many[u], one, atol=1e-9)


def test_the_platt_objective_s_softplus_pair_is_numpy_s_logaddexp_to_the_bit():
    from parlance.learner.models.svm import _softplus_pair

    rng = np.random.default_rng(7)
    z = np.concatenate([rng.normal(size=3000) * s for s in (1e-300, 1e-8, 1.0, 40.0, 800.0)])
    z = np.concatenate([z, [0.0, -0.0, 5e-324, -5e-324, 745.0, -745.0]]).reshape(6, -1)
    up, down = _softplus_pair(z, np.logaddexp(0.0, -np.abs(z)))
    assert up.tobytes() == np.logaddexp(0.0, z).tobytes()
    assert down.tobytes() == np.logaddexp(0.0, -z).tobytes()


def test_the_engine_s_logsumexp_is_scipy_s_to_the_bit():
    from scipy.special import logsumexp

    from parlance.learner.engines.discriminative import logsumexp_last

    rng = np.random.default_rng(8)
    for M in (2, 4):
        a = rng.normal(size=(40, 30, M)) * rng.choice([1e-12, 1.0, 30.0, 800.0], size=(40, 1, 1))
        a[0, :5, 0] = -np.inf          # an impossible meaning
        a[1, :5] = -np.inf             # every meaning impossible
        a[2, :5, 1] = a[2, :5, 0]      # ties
        a[3, :5, 0] = np.inf
        with np.errstate(invalid="ignore"):
            for keepdims in (False, True):
                ours, theirs = logsumexp_last(a, keepdims), logsumexp(a, axis=-1, keepdims=keepdims)
                assert ours.shape == theirs.shape and ours.tobytes() == theirs.tobytes()
