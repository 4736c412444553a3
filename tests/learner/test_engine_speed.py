"""The Gaussian engine's shortcuts compute the very numbers of the plain operations they replace
(bit for bit: the lead's seeded simulations must not move), so each is checked against them."""

import numpy as np
import pytest

from parlance.learner import linalg
from parlance.learner.engines import common, gaussian, gaussian_em, tied_loops
from parlance.learner.engines.common import (evidence_and_weights, in_place_evidence,
                                             in_place_evidence_and_weights)
from parlance.learner.bench import teaching_history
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
    lj = log_joint.copy()
    lj[3, :, 7] = -np.inf                               # a signal impossible for a class
    for lj in (log_joint, np.where(np.isfinite(log_joint), log_joint, 0.0), lj):
        evidence, weights = evidence_and_weights(lj.copy())
        got = in_place_evidence_and_weights(lj.copy())
        assert same_bits(got[0], evidence.sum(axis=1)) and same_bits(got[1], weights)
        # each signal's evidence now, the weights when asked (focused EM's window)
        per_signal, later, _ = in_place_evidence(lj.copy())
        assert same_bits(per_signal, evidence) and same_bits(later(), weights)
        # without the logarithms: the same weights, and what the exact evidence is made of
        _, w, parts = in_place_evidence_and_weights(lj.copy(), exact=False)
        assert same_bits(w, weights)
        if parts is not None:
            top, total = parts[2], parts[3]
            exact = (np.log(total) + top).reshape(len(lj), -1).sum(axis=1)
            assert same_bits(exact, evidence.sum(axis=1))


def _two_meanings_by_arrays(log_joint, exact):
    """The two-meaning E-step by the array operations it was written in before its loops were compiled."""
    top, e, total = common._totals_2(log_joint)
    if exact:
        log_evidence = np.log(total)
        log_evidence += top
    sums = log_evidence.sum(axis=1) if exact else top.sum(axis=1)
    if not np.isfinite(sums).all():
        return common._shared(log_joint)
    weights = common._weights_2(log_joint, e, total, total if exact else None)
    return (sums, weights, None) if exact else (None, weights, (sums, np.abs(top).sum(axis=1), top, total))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # the NaN and +inf stacks (NumPy's path)
def test_the_compiled_two_meaning_e_step_is_the_array_operations():
    """numba's exp and log must be NumPy's (the same libm) and the loops the same operations:
    wide ranges, ties, impossible meanings and signals, NaN and +inf (which NumPy's path redoes)."""
    rng = np.random.default_rng(7)
    for trial in range(64):
        c, n = int(rng.integers(1, 260)), int(rng.integers(1, 160))
        lj = rng.normal(size=(c, 2, n)) * np.exp(rng.normal(size=(c, 1, n)) * 3) * 10.0 ** (trial % 4)
        lj[:, 0, : n // 4] = lj[:, 1, : n // 4]
        lj[rng.random(lj.shape) < 0.05 * (trial % 3)] = -np.inf
        if trial % 8 == 5:
            lj[rng.integers(c), :, rng.integers(n)] = -np.inf
        if trial % 8 == 6:
            lj[rng.integers(c), rng.integers(2), rng.integers(n)] = [np.nan, np.inf][trial % 16 // 8]
        for exact in (True, False):
            got, expected = in_place_evidence_and_weights(lj.copy(), exact), _two_meanings_by_arrays(lj.copy(), exact)
            for a, b in zip(got[:2] + (got[2] or ()), expected[:2] + (expected[2] or ())):
                assert (a is None and b is None) or same_bits(a, b)


def test_one_matrix_s_precision_is_the_stack_s():
    rng = np.random.default_rng(5)
    for d in [1, 2, 3, 7, 20, 20, 20, 24]:
        A = rng.normal(size=(d + 3, d)) * np.exp(rng.normal(size=d) * 2)
        cov = A.T @ A + 1e-3 * np.eye(d)
        precision, logdet = linalg.precision_logdet(cov)
        stacked, logdets = linalg.precision_logdet(cov[None])
        assert same_bits(precision, stacked[0]) and same_bits(logdet, logdets[0])


def _em_inputs(frame, n, seed, start="z"):
    """What the posterior hands the engine after ``n`` steps of the bench's seeded history
    (~200 classes)."""
    steps, _ = teaching_history(n, seed=seed, frame=frame)
    posterior = TaskPosterior(optimal_actions(default_world()), frame, start=start)
    for step in steps:
        posterior.add_step(*step)
    plugin = posterior._plugin
    data = plugin._data(posterior.signals, posterior._origin, posterior.n_learnt)
    log_z = posterior._classes.log_z.view
    return data, log_z, posterior._weights.view, plugin.starts.of(log_z)


def _exact_everywhere(*args, **kwargs):
    """Each fit's exact score: EM as it was before its scores could wait."""
    score = deferred_score(*args, **kwargs)
    return gaussian_em.Score(score.exact(np.arange(len(score.estimate))))


deferred_score = gaussian_em.deferred


@pytest.mark.parametrize("frame, start, tol, max_iter", [
    (FEEDBACK, "z", 1e-3, 5), (GUIDANCE, "unambiguous", 1e-3, 5), (FEEDBACK, "z", 1e-6, 100),
    (GUIDANCE, "z", 1e-6, 100)], ids=["feedback", "guidance", "feedback-converged", "guidance-converged"])
@pytest.mark.parametrize("slack", [1.0, 1e7], ids=["bound", "loose-bound"])
def test_scores_that_wait_decide_what_exact_scores_decide(frame, start, tol, max_iter, slack, monkeypatch):
    """A fit's score is estimated, and computed exactly only where it is returned or could
    decide whether EM goes on: every returned number must be the exact scores' (with a bound
    ten million times too wide, most decisions go to the exact scores, of both fits)."""
    data, log_z, weights, starts = _em_inputs(frame, 30, 1, start)
    run = lambda: gaussian.em_scores(data, log_z, w := weights.copy(), tied=True, start=start,
                                     tol=tol, max_iter=max_iter, starts=starts) + (w,)

    def loose(*args, **kwargs):
        score = deferred_score(*args, **kwargs)
        score.bound *= slack
        return score

    monkeypatch.setattr(gaussian_em, "deferred", loose)
    got = run()
    monkeypatch.setattr(gaussian_em, "deferred", _exact_everywhere)
    expected = run()
    assert got[2] == expected[2] and len(set(expected[2])) > 1   # some classes stopped early
    for a, b in zip((got[0], got[1], got[4], *got[3]), (expected[0], expected[1], expected[4], *expected[3])):
        assert same_bits(a, b)


@pytest.mark.parametrize("start", ["z", "unambiguous"])
def test_em_with_the_compiled_products_is_em_with_numpy_s(start, monkeypatch):
    """The tied engine's products as loops (tied_loops) give full EM's every number."""
    data, log_z, weights, starts = _em_inputs(FEEDBACK, 120, 2, start)
    assert len(log_z) >= 48 and tied_loops.products_are_numpys(2, data.X.shape[1])
    run = lambda: gaussian.em_scores(data, log_z, w := weights.copy(), tied=True, start=start,
                                     starts=starts) + (w,)
    got = run()
    monkeypatch.setattr(gaussian, "_loops", lambda mu: False)
    expected = run()
    assert got[2] == expected[2]
    for a, b in zip((got[0], got[1], got[4], *got[3]), (expected[0], expected[1], expected[4], *expected[3])):
        assert same_bits(a, b)


def test_the_compiled_products_are_numpy_s_on_random_stacks():
    """Where the check passes (this machine's OpenBLAS), the loops are NumPy's on other stacks too:
    sizes, scales, and a singular K (refused: LAPACK's path)."""
    if not tied_loops.products_are_numpys(2, 20):
        pytest.skip("this BLAS does not accumulate as the loops: the engine keeps NumPy's products")
    rng = np.random.default_rng(11)
    for c in [48, 49, 100, 211, 640]:
        V, mu = rng.normal(size=(c, 2, 20)) * 1e-2, rng.normal(size=(c, 2, 20)) * np.exp(rng.normal() * 3)
        w, s = rng.uniform(0.5, 200, (c, 2)), rng.uniform(1, 200, c)
        inv, P = rng.normal(size=(20, 20)), rng.normal(size=(c, 20, 20))
        assert tied_loops.same(tied_loops.woodbury(V, mu, w, inv, s), tied_loops._woodbury_arrays(V, mu, w, inv, s))
        assert same_bits(tied_loops.means(mu, P), mu @ P)
    V[3] = 0.0
    w[3] = np.inf   # K = 0
    assert tied_loops.woodbury(V, mu, w, inv, s) is None


def test_an_estimated_score_is_within_its_bound():
    data, log_z, weights, starts = _em_inputs(FEEDBACK, 60, 12)
    evaluate, refit, _ = gaussian.tied_engine(data)
    W = starts[0]
    for _ in range(4):
        ll, prior = evaluate(*refit(W), deferred=True)
        _, W, parts = in_place_evidence_and_weights(ll + log_z, exact=False)
        score = gaussian_em.deferred(*parts, prior, 2)
        exact = score.exact(np.arange(len(score.estimate)))
        assert np.all(np.abs(exact - score.estimate) <= score.bound / 1e3)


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
