"""The running statistics' shortcuts against the plain stacks they stand for."""

import numpy as np

from parlance.learner.agent import AUTO_SCORE, Learner
from parlance.learner.bench import teaching_history
from parlance.learner.frame_posterior import FramePosterior
from parlance.learner.frames import GUIDANCE
from parlance.learner.models import gaussian_prior
from parlance.learner.posterior.prequential import PrequentialScore
from parlance.learner.posterior.statistics import RunningStatistics


def history(rng, n=40, c=7, m=4, d=20):
    """Signals on the DTW features' scale and per class weights that sum to one (some near 0)."""
    X = rng.normal(size=(n, d)) * 30 + 200
    z = rng.random((n, c, m)) * np.where(rng.random((n, c, m)) < 0.3, 1e-3, 1.0)
    return X, z / z.sum(axis=2, keepdims=True)


def test_packed_sums_give_the_full_stacks_numbers_to_the_bit():
    rng = np.random.default_rng(4)
    for m in (2, 4):
        X, W = history(rng, m=m)
        packed, full = (RunningStatistics(m, None, 0.01, 1.0, tied=True) for _ in range(2))
        full.packed = False  # the (C, M, D, D) stacks, as before the triangles
        for t, (x, w) in enumerate(zip(X, W)):
            for stats in (packed, full):
                stats.add(x, w)
            if t in (0, 5, len(X) - 1):
                prior = gaussian_prior(X[: t + 1])
                mu, cov = full.params(*prior)
                assert np.array_equal(mu, packed.tied_params(*prior)[0])
                assert np.array_equal(cov[:, 0], packed.tied_params(*prior)[1])
                assert np.array_equal(cov, packed.params(*prior)[1])
                assert all(np.array_equal(a, b) for a, b in
                           zip(full.pooled_params(*prior), packed.pooled_params(*prior)))


def test_low_rank_prequential_terms_match_the_full_stacks():
    """The frame-inferred learner's pooled-scatter shortcut scores every class and the null as
    the per-class stacks do, to rounding (measured ~1e-13 relative; asserted 1e-10)."""
    rng = np.random.default_rng(5)
    for m in (2, 4):
        X, W = history(rng, m=m)
        low, full = (RunningStatistics(m, None, 0.01, 1.0, tied=True) for _ in range(2))
        low.low_rank = True
        scores = {id(low): PrequentialScore(null=True), id(full): PrequentialScore(null=True)}
        for t, (x, w) in enumerate(zip(X, W)):
            z = w * rng.uniform(0.5, 1.0)  # z need not sum to one: the weights are normalised
            for stats in (low, full):
                scores[id(stats)].add(x, z, stats, X[:t] if t else None)
                stats.add(x, w)
            a, b = scores[id(low)], scores[id(full)]
            assert np.allclose(a.sums, b.sums, rtol=1e-10, atol=0)
            assert np.isclose(a.null_sum, b.null_sum, rtol=1e-10, atol=0)
        assert not np.array_equal(a.sums, b.sums)  # a different sum: rounding differs somewhere


def test_the_frame_inferred_belief_with_and_without_the_shortcut():
    optimal = Learner().optimal
    steps, _ = teaching_history(40, seed=2, frame=GUIDANCE)
    low, full = FramePosterior(optimal, **AUTO_SCORE), FramePosterior(optimal, low_rank=False, **AUTO_SCORE)
    assert all(tp._stats.low_rank for tp in low.by_frame.values())
    assert not any(tp._stats.low_rank for tp in full.by_frame.values())
    for step in steps:
        low.add_step(*step), full.add_step(*step)
        for f in low.frames:
            for a, b in zip(low.log_scores()[f], full.log_scores()[f]):
                assert np.allclose(a, b, rtol=1e-10, atol=0)
    assert np.allclose(low.posterior(), full.posterior(), rtol=1e-8, atol=1e-300)
