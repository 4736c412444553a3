import numpy as np
import pytest

from parlance.learner.models import GaussianModel, LogisticModel, SVMModel, gaussian_params, make_model


def _two_clusters(rng, n=40):
    X = np.vstack([rng.normal(size=(n, 20)), rng.normal(size=(n, 20)) + 3.0])
    W = np.zeros((2 * n, 2))
    W[:n, 0] = W[n:, 1] = 1
    return X, W


@pytest.mark.parametrize("make", [GaussianModel, SVMModel, LogisticModel])
def test_every_model_prefers_the_meaning_of_the_cluster(make):
    rng = np.random.default_rng(0)
    X, W = _two_clusters(rng)
    model = make().fit(X, W)
    ll = model.log_likelihood(X)
    assert ll.shape == (80, 2)
    assert (ll[:40, 0] > ll[:40, 1]).mean() > 0.9 and (ll[40:, 1] > ll[40:, 0]).mean() > 0.9


def test_the_gaussian_is_defined_from_the_first_signal():
    model = GaussianModel().fit(np.ones((1, 20)), np.array([[1.0, 0.0]]))
    assert np.all(np.isfinite(model.log_likelihood(np.zeros((3, 20)))))
    assert np.all(np.linalg.eigvalsh(model.covariances_) > 0)


def test_the_gaussian_is_the_weighted_estimate_when_data_dominate():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(5000, 3)) * [1, 2, 3] + 5
    model = GaussianModel(nu=1e-6, kappa=1e-6).fit(X, np.ones((5000, 1)))
    assert np.allclose(model.means_[0], X.mean(0), atol=1e-3)
    assert np.allclose(model.covariances_[0], np.cov(X.T, bias=True), rtol=1e-3, atol=1e-3)


def test_tied_covariance_is_shared():
    rng = np.random.default_rng(2)
    X, W = _two_clusters(rng)
    model = GaussianModel(tied=True).fit(X, W)
    assert np.allclose(model.covariances_[0], model.covariances_[1])


def test_a_discriminative_model_with_one_label_carries_no_information():
    X = np.random.default_rng(3).normal(size=(10, 20))
    W = np.tile([1.0, 0.0], (10, 1))
    assert np.all(SVMModel().fit(X, W).log_likelihood(X) == 0)


def test_shrinkage_parameters_are_batched():
    N = np.ones((3, 2))
    S = np.zeros((3, 2, 4))
    SS = np.tile(np.eye(4), (3, 2, 1, 1))
    mu, cov = gaussian_params(N, S, SS, np.zeros(4), np.ones(4), 0.01, 20.0, False)
    assert mu.shape == (3, 2, 4) and cov.shape == (3, 2, 4, 4)


def test_unknown_classifier_is_refused():
    with pytest.raises(ValueError, match="unknown classifier"):
        make_model("forest")
