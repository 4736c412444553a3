"""The Bayesian evidence of the tied Gaussian (learner/engines/evidence.py) and the opt-in
score that uses it (learner/posterior/bayes.py, issue 24)."""

import numpy as np
import pytest
from scipy import integrate, stats
from scipy.special import gammaln

from parlance.learner.engines import evidence
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior
from parlance.learner.world import default_world


def _chain_rule(X, labels, prior, M):
    """log p(X | labels) as the product of each signal's posterior predictive (a Student t)
    given the signals before it: an independent route to the same number."""
    m0, psi0, kappa0, nu0 = prior
    d = X.shape[1]
    total = 0.0
    for i in range(len(X)):
        W = np.zeros((1, M, i))
        W[0, labels[:i], np.arange(i)] = 1.0
        N = W[0].sum(axis=1)
        k = N + kappa0
        mean = (W[0] @ X[:i] + kappa0 * m0) / k[:, None]
        A = (X[:i].T @ X[:i] if i else 0.0) + kappa0 * M * np.outer(m0, m0) \
            - np.einsum("m,md,me->de", k, mean, mean)
        psi, nu = psi0 + A, nu0 + i
        j, dof = labels[i], nu0 + i - d + 1
        shape = psi * (k[j] + 1) / (k[j] * dof)
        total += stats.multivariate_t(mean[j], shape, df=dof).logpdf(X[i])
    return total


@pytest.mark.parametrize("M", [1, 2, 4])
def test_the_labelled_evidence_is_the_product_of_its_predictive_densities(M):
    rng = np.random.default_rng(0)
    d, n = 3, 12
    labels = rng.integers(M, size=n)
    X = rng.normal(size=(n, d)) + 2.0 * labels[:, None]
    prior = evidence.default_prior(X.mean(axis=0), np.cov(X.T) + 0.1 * np.eye(d), kappa0=0.7)
    W = np.zeros((1, M, n))
    W[0, labels, np.arange(n)] = 1.0
    assert evidence.tied_log_marginal(X, W, prior)[0] == pytest.approx(_chain_rule(X, labels, prior, M), abs=1e-8)


def test_the_null_evidence_in_one_dimension_is_the_numerical_integral():
    """D = 1: integrate N(x | mu, s2) over the normal-inverse-gamma prior numerically."""
    X = np.array([[0.3], [-1.2], [0.8], [2.0], [0.1]])
    m0, psi0, kappa0, nu0 = prior = evidence.default_prior(np.array([0.2]), np.array([[1.5]]), kappa0=1.0)
    a, b = nu0 / 2, psi0[0, 0] / 2  # inverse-Wishart in 1-D = inverse-gamma(nu0/2, psi0/2)

    log_ig = lambda s2: a * np.log(b) - gammaln(a) - (a + 1) * np.log(s2) - b / s2
    normal = lambda x, mu, s2: np.exp(-0.5 * (x - mu) ** 2 / s2) / np.sqrt(2 * np.pi * s2)

    def integrand(mu, s2):
        like = normal(X[:, 0], mu, s2).prod()
        return like * normal(mu, m0[0], s2 / kappa0) * np.exp(log_ig(s2))

    value, _ = integrate.dblquad(integrand, 1e-3, 30, -6, 6, epsabs=1e-12)
    assert evidence.null_log_evidence(X, prior) == pytest.approx(np.log(value), abs=1e-4)


def test_cheeseman_stutz_is_exact_when_the_labels_are_certain():
    rng = np.random.default_rng(1)
    labels = rng.integers(2, size=10)
    X = rng.normal(size=(10, 2)) + 3.0 * labels[:, None]
    prior = evidence.default_prior(X.mean(axis=0), np.cov(X.T), kappa0=1.0)
    W = np.zeros((1, 2, 10))
    W[0, labels, np.arange(10)] = 1.0
    with np.errstate(divide="ignore"):
        log_z = np.log(W)  # z names the meaning: the mixture is the labelled model
    assert evidence.cheeseman_stutz(X, log_z, W, prior)[0] == pytest.approx(
        evidence.tied_log_marginal(X, W, prior)[0], abs=1e-9)


def test_a_meaning_with_no_signal_costs_nothing():
    """Two meanings more, never used: integrated out they change no evidence (the Schwarz
    penalty charges them 2 x D/2 log n = 74 nats at n = 40), and each signal given to a
    meaning of its own pays that mean's Occam factor D/2 log((kappa0 + 1) / kappa0) at most
    what it saves in scatter."""
    rng = np.random.default_rng(2)
    n, d = 40, 20
    X = rng.normal(size=(n, d))
    two = np.zeros((1, 2, n))
    two[0, 0, :20] = two[0, 1, 20:] = 1
    four = np.concatenate([two, np.zeros((1, 2, n))], axis=1)
    prior = evidence.default_prior(X.mean(axis=0), np.cov(X.T) + 0.1 * np.eye(d), kappa0=1.0)
    assert evidence.tied_log_marginal(X, four, prior)[0] == pytest.approx(
        evidence.tied_log_marginal(X, two, prior)[0], abs=1e-9)


@pytest.fixture(scope="module")
def optimal():
    return optimal_actions(default_world())


def _posterior_after(optimal, evidence_name, frame, n=25, seed=0):
    rng = np.random.default_rng(seed)
    next_state = default_world().next_state
    tp = TaskPosterior(optimal, frame, start="unambiguous", evidence=evidence_name)
    state = int(rng.integers(624))
    for _ in range(n):
        a = int(rng.integers(4))
        nxt = int(next_state[state, a])
        tp.add_step(state, a, nxt, rng.normal(size=20))
        state = nxt
    return tp


def test_words_that_mean_nothing_keep_the_null_under_the_default_evidence(optimal):
    for frame in (FEEDBACK, GUIDANCE):
        tp = _posterior_after(optimal, "schwarz", frame)
        assert tp.null_probability() > 0.9


@pytest.mark.xfail(strict=True, reason="issue 24, evidence='bayes' (kappa0 = 1): EM chooses each "
                   "class's labels from the signals, and with n ~ D = 20 some labelling of pure noise "
                   "always fits better than one Gaussian by more than the means' Occam factors: q(null) "
                   "is 5e-7 (feedback) and 1e-16 (guidance) at 25 answers, median of 3 seeds "
                   "(docs/results/frame/evidence/noise.txt); the Schwarz penalty keeps it at 1")
def test_words_that_mean_nothing_stay_unexplained_under_the_bayesian_evidence(optimal):
    """Noise in either frame: the null, whose evidence is exact, keeps most of the mass."""
    for frame in (FEEDBACK, GUIDANCE):
        tp = _posterior_after(optimal, "bayes", frame)
        assert tp.null_probability() > 0.9
        assert tp.posterior().max() < 0.05


def test_the_bayesian_evidence_refuses_what_it_is_not_defined_for(optimal):
    with pytest.raises(ValueError, match="unknown evidence"):
        TaskPosterior(optimal, FEEDBACK, evidence="laplace")
    with pytest.raises(ValueError, match="tied Gaussian"):
        TaskPosterior(optimal, FEEDBACK, evidence="bayes", em="none")
    with pytest.raises(ValueError, match="tied Gaussian"):
        TaskPosterior(optimal, FEEDBACK, evidence="bayes", classifier="svm")
