import numpy as np

from parlance.learner.em import e_step, fit_em
from parlance.learner.models import GaussianModel


def _data(rng, flip=0.1):
    X = np.vstack([rng.normal(size=(30, 20)), rng.normal(size=(30, 20)) + 2.5])
    truth = np.r_[np.zeros(30, int), np.ones(30, int)]
    noisy = np.where(rng.random(60) < flip, 1 - truth, truth)
    z = np.where(noisy[:, None] == np.arange(2), 0.9, 0.1)
    return X, z, truth


def test_full_em_recovers_mislabelled_signals():
    X, z, truth = _data(np.random.default_rng(0), flip=0.2)
    model, _, _ = fit_em(GaussianModel(), X, z, em="full", max_iter=30)
    posterior = e_step(model.log_likelihood(X), np.log(z))
    assert (posterior.argmax(1) == truth).mean() > (z.argmax(1) == truth).mean()


def test_full_em_never_lowers_the_penalised_evidence():
    X, z, _ = _data(np.random.default_rng(1))
    scores = [fit_em(GaussianModel(), X, z, em="full", max_iter=k, tol=-1)[2] for k in range(6)]
    assert all(b >= a - 1e-9 for a, b in zip(scores, scores[1:]))


def test_one_step_fits_once_from_z():
    X, z, _ = _data(np.random.default_rng(2))
    _, w, _ = fit_em(GaussianModel(), X, z, em="none")
    assert np.allclose(w, z / z.sum(1, keepdims=True))


def test_fixed_rows_are_fitted_on_but_not_scored():
    rng = np.random.default_rng(3)
    X, z, _ = _data(rng)
    fixed = np.eye(2)[np.r_[np.zeros(5, int), np.ones(5, int)]]
    Xf = np.vstack([X[:5], X[30:35]])
    _, w, score = fit_em(GaussianModel(), np.vstack([Xf, X]), np.vstack([fixed, z]), n_fixed=10)
    assert w.shape == (60, 2) and np.isfinite(score)
