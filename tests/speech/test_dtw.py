"""speech/dtw.py: the fast kernel equals a slow textbook DTW."""

from __future__ import annotations

import numpy as np
import pytest

from parlance.speech.dtw import dtw_distance, dtw_distances


def textbook_dtw(x, y, band=0.0, symmetric2=False):
    """Full cost and accumulated matrices, then the definitions in speech/dtw.py verbatim."""
    n, m = len(x), len(y)
    cost = np.array([[np.sqrt(np.sum((x[i] - y[j]) ** 2)) for j in range(m)] for i in range(n)])
    longer = max(n, m)
    width = max(band * longer, longer / min(n, m)) if band > 0 else np.inf
    allowed = np.array([[n == 1 or abs(j - i * (m - 1) / (n - 1)) <= width for j in range(m)]
                        for i in range(n)])
    diagonal = 2.0 if symmetric2 else 1.0
    D = np.full((n, m), np.inf)
    L = np.zeros((n, m))
    for i in range(n):
        for j in range(m):
            if not allowed[i, j]:
                continue
            if i == 0 and j == 0:
                D[0, 0], L[0, 0] = diagonal * cost[0, 0], 1
                continue
            candidates = []  # in tie-break order: diagonal, (i-1, j), (i, j-1)
            if i > 0 and j > 0:
                candidates.append((D[i - 1, j - 1] + diagonal * cost[i, j], L[i - 1, j - 1]))
            if i > 0:
                candidates.append((D[i - 1, j] + cost[i, j], L[i - 1, j]))
            if j > 0:
                candidates.append((D[i, j - 1] + cost[i, j], L[i, j - 1]))
            best = min(range(len(candidates)), key=lambda k: candidates[k][0])
            D[i, j] = candidates[best][0]
            L[i, j] = candidates[best][1] + 1
    return D[-1, -1] / ((n + m) if symmetric2 else L[-1, -1]), L[-1, -1]


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("band, symmetric2", [(0.0, False), (0.0, True), (0.1, True), (0.1, False)])
def test_fast_dtw_equals_textbook_dtw_on_random_sequences(seed, band, symmetric2):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((int(rng.integers(1, 40)), 12))
    y = rng.standard_normal((int(rng.integers(1, 40)), 12))
    expected, length = textbook_dtw(x, y, band, symmetric2)
    assert np.isfinite(expected)
    assert dtw_distance(x, y, band, symmetric2) == pytest.approx(expected, rel=1e-12)
    assert max(len(x), len(y)) <= length <= len(x) + len(y) - 1


def test_the_slope_constraint_only_ever_raises_a_distance_and_rules_out_folding():
    rng = np.random.default_rng(4)
    for _ in range(20):
        x, y = rng.standard_normal((30, 12)), rng.standard_normal((int(rng.integers(15, 60)), 12))
        assert dtw_distance(x, y, 0.1, True) >= dtw_distance(x, y, 0.0, True) - 1e-12
    # y is x's first frame held for the first half, then x: unconstrained DTW folds the hold
    # onto x's first frame for free; within the band it must pay for it.
    x = np.cumsum(rng.standard_normal((40, 12)), axis=0)
    y = np.concatenate([np.repeat(x[:1], 40, axis=0), x])
    assert dtw_distance(x, y, 0.0, True) < 0.5 * dtw_distance(x, y, 0.1, True)


def test_distances_to_several_bases_equal_one_at_a_time():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((30, 12))
    bases = [rng.standard_normal((int(rng.integers(5, 50)), 12)) for _ in range(20)]
    offsets = np.cumsum([0] + [len(b) for b in bases])
    many = dtw_distances(x, np.concatenate(bases), offsets)
    np.testing.assert_allclose(many, [textbook_dtw(x, b)[0] for b in bases], rtol=1e-12)
    banded = dtw_distances(x, np.concatenate(bases), offsets, 0.1, True)
    np.testing.assert_allclose(banded, [textbook_dtw(x, b, 0.1, True)[0] for b in bases], rtol=1e-12)


def test_a_sequence_is_at_distance_zero_from_itself():
    x = np.random.default_rng(2).standard_normal((50, 12))
    assert dtw_distance(x, x) == 0.0 and dtw_distance(x, x, 0.1, True) == 0.0


def test_time_stretching_costs_little_compared_to_another_sequence():
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.standard_normal((40, 12)), axis=0)
    stretched = np.repeat(x, 2, axis=0)
    other = np.cumsum(rng.standard_normal((40, 12)), axis=0)
    assert dtw_distance(x, stretched) == 0.0
    assert dtw_distance(x, other) > 1.0


def test_rejects_malformed_input():
    with pytest.raises(ValueError):
        dtw_distance(np.zeros((0, 12)), np.zeros((3, 12)))
    with pytest.raises(ValueError):
        dtw_distance(np.zeros((3, 12)), np.zeros((3, 11)))
    with pytest.raises(ValueError, match="band"):
        dtw_distance(np.zeros((3, 12)), np.zeros((3, 12)), band=-1.0)
