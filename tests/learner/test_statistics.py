"""The running statistics' shortcuts against the plain stacks they stand for."""

import numpy as np

from parlance.learner.models import gaussian_prior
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
