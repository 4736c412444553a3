"""The Gaussian engine's shortcuts compute the very numbers of the plain operations they replace
(bit for bit: the lead's seeded simulations must not move), so each is checked against them."""

import numpy as np
import pytest

from parlance.learner.engines import gaussian
from parlance.learner.engines.common import evidence_and_weights
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior
from parlance.learner.teacher import SyntheticSource
from parlance.learner.world import default_world


def same_bits(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def stacks(rng, c=4000):
    """2 x 2 systems as refit builds them (symmetric, diag(1/w) - mu B^-1 mu^T), general ones
    of wildly different scales, and ones whose pivot ties (|k21| = |k11|)."""
    mu = rng.normal(size=(c, 2, 20))
    K = -(mu @ (np.eye(20) * 0.01) @ mu.transpose(0, 2, 1))
    K[:, [0, 1], [0, 1]] += 1.0 / rng.uniform(0.01, 100, size=(c, 2))
    general = rng.normal(size=(c, 2, 2)) * np.exp(rng.normal(size=(c, 1, 1)) * 4)
    tied = general.copy()
    tied[:, 1, 0] = tied[:, 0, 0] * np.where(rng.random(c) < 0.5, 1.0, -1.0)
    return [K, general, tied]


@pytest.mark.parametrize("n_rhs", [2, 5, 20])
def test_the_two_by_two_solve_is_lapack_s_to_the_bit(n_rhs):
    rng = np.random.default_rng(n_rhs)
    for K in stacks(rng):
        V = rng.normal(size=(len(K), 2, n_rhs)) * np.exp(rng.normal(size=(len(K), 1, 1)) * 3)
        solved, logdet = gaussian.solve_and_logdet(K, V)
        assert same_bits(solved, np.linalg.solve(K, V))
        assert same_bits(logdet, np.linalg.slogdet(K)[1])


def test_a_singular_system_is_refused_as_lapack_refuses_it():
    K = np.repeat(np.eye(2)[None], 64, axis=0)   # enough classes for the two-by-two path
    K[5] = [[1.0, 2.0], [2.0, 4.0]]
    with pytest.raises(np.linalg.LinAlgError):
        gaussian.solve_and_logdet(K, np.ones((64, 2, 3)))


@pytest.mark.parametrize("meanings", [2, 4])
def test_evidence_and_weights_in_place_are_the_shared_function_s(meanings):
    rng = np.random.default_rng(meanings)
    log_joint = rng.normal(size=(50, meanings, 40)) * np.exp(rng.normal(size=(50, 1, 40)) * 2)
    log_joint[:, 0, :5] = log_joint[:, 1, :5]         # ties
    log_joint[rng.random(log_joint.shape) < 0.1] = -np.inf  # impossible meanings
    for lj in (log_joint, np.where(np.isfinite(log_joint), log_joint, 0.0)):
        expected = evidence_and_weights(lj.copy())
        got = gaussian._evidence_and_weights(lj.copy())
        assert same_bits(got[0], expected[0]) and same_bits(got[1], expected[1])
    lj = log_joint.copy()
    lj[3, :, 7] = -np.inf                               # a signal impossible for a class
    expected, got = evidence_and_weights(lj.copy()), gaussian._evidence_and_weights(lj.copy())
    assert same_bits(got[0], expected[0]) and same_bits(got[1], expected[1])


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE], ids=lambda f: f.name)
def test_the_kept_starts_are_those_of_the_whole_history_after_splits(frame):
    """EM's start weights are kept per signal and reindexed when classes split; they must be
    what the whole log z gives at every step."""
    world = default_world()
    optimal = optimal_actions(world)
    rng = np.random.default_rng(3)
    source = SyntheticSource(seed=3)
    posterior = TaskPosterior(optimal, frame, start="unambiguous")
    state = 0
    for t in range(40):
        action = int(rng.integers(world.n_actions))
        nxt = int(world.next_state[state, action])
        posterior.add_step(state, action, nxt, source.draw(source.words[t % 3], rng))
        posterior.log_likelihood()
        log_z = posterior._classes.log_z.view
        from_z, included = posterior._plugin.starts.of(log_z)
        assert same_bits(from_z, gaussian.start_weights(log_z))
        assert np.array_equal(included, gaussian.start_included(log_z))
        state = nxt


@pytest.mark.parametrize("meanings", [2, 4])
def test_a_window_scored_signal_by_signal_is_the_whole_window_s(meanings):
    """Focused EM keeps each window signal's log evidence under the refresh's parameters and
    evaluates only the new ones (gaussian.window_scores's ``kept``): the window's score and,
    when asked, its weights must be those of evaluating the whole window, across class splits
    and impossible meanings, from a window of one signal on."""
    rng = np.random.default_rng(meanings)
    c, d, n = 60, 20, 70
    mu = rng.normal(size=(c, meanings, d))
    A = rng.normal(size=(c, d, d)) * 0.3
    precision = A @ A.transpose(0, 2, 1) + np.eye(d)
    params = [mu, precision, -np.linalg.slogdet(precision)[1]]
    X = rng.normal(size=(n, d)) * 2
    log_z = np.log(rng.dirichlet(np.ones(meanings), size=(c, n)).transpose(0, 2, 1))
    log_z[rng.random(log_z.shape) < 0.02] = -np.inf
    means, kept = gaussian.mean_terms(mu, precision), None
    for w in range(1, n + 1):
        if w % 17 == 0:  # the classes split: every per-class array is reindexed by the parent
            parent = np.sort(rng.integers(0, len(params[0]), size=len(params[0]) + 5))
            params, log_z = [p[parent] for p in params], log_z[parent]
            means, kept = tuple(t[parent] for t in means), None if kept is None else kept[parent]
        window = gaussian.GaussianData(X[:w], None, np.zeros(d), np.eye(d), 1.0, 22.0, meanings)
        got, got_weights, kept = gaussian.window_scores(window, tuple(params), log_z[:, :, :w], True,
                                                        means, kept)
        expected, expected_weights, _ = gaussian.window_scores(window, tuple(params),
                                                               log_z[:, :, :w], True)
        assert same_bits(got, expected)
        if w % 5 == 0:
            assert same_bits(got_weights(), expected_weights())
