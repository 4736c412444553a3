"""Exact dynamic time warping between MFCC sequences (paper III-A.3, ref. [23]).

Definition (the one the tests check against a textbook implementation):
    cost c[i, j]  = Euclidean distance between frame i of x and frame j of y
    D[0, 0]       = c[0, 0]
    D[i, j]       = c[i, j] + min(D[i-1, j-1], D[i-1, j], D[i, j-1])   (symmetric steps, weight 1)
    L[i, j]       = 1 + L of the chosen predecessor; ties go to the diagonal, then (i-1, j)
    distance      = D[n-1, m-1] / L[n-1, m-1]
So the path is the minimum-total-cost path, and "path length" L is the number of matched
frame pairs (cells) on it: max(n, m) <= L <= n + m - 1. Dividing by L makes distances of words
of different lengths comparable. A sequence's distance to itself is 0 (the diagonal).

The kernel is numba-compiled with `cache=True`, so compilation is paid once per install (on
disk) and loading once per process (`SignalExtractor.warm_up`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, fastmath=False)
def _dtw_many(x, bases, offsets):
    """DTW distance from x (n, d) to each base word; base k is bases[offsets[k]:offsets[k+1]]."""
    n = x.shape[0]
    d = x.shape[1]
    k_count = offsets.shape[0] - 1
    out = np.empty(k_count)
    m_max = 0
    for k in range(k_count):
        m_max = max(m_max, offsets[k + 1] - offsets[k])
    prev_d = np.empty(m_max)
    prev_l = np.empty(m_max)
    cur_d = np.empty(m_max)
    cur_l = np.empty(m_max)
    for k in range(k_count):
        lo = offsets[k]
        m = offsets[k + 1] - lo
        for i in range(n):
            for j in range(m):
                s = 0.0
                for t in range(d):
                    diff = x[i, t] - bases[lo + j, t]
                    s += diff * diff
                c = np.sqrt(s)
                if i == 0 and j == 0:
                    cur_d[j] = c
                    cur_l[j] = 1.0
                    continue
                best = np.inf
                best_l = 0.0
                if i > 0 and j > 0:
                    best = prev_d[j - 1]
                    best_l = prev_l[j - 1]
                if i > 0 and prev_d[j] < best:
                    best = prev_d[j]
                    best_l = prev_l[j]
                if j > 0 and cur_d[j - 1] < best:
                    best = cur_d[j - 1]
                    best_l = cur_l[j - 1]
                cur_d[j] = c + best
                cur_l[j] = best_l + 1.0
            prev_d, cur_d = cur_d, prev_d
            prev_l, cur_l = cur_l, prev_l
        out[k] = prev_d[m - 1] / prev_l[m - 1]
    return out


def dtw_distances(x: np.ndarray, bases: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Length-normalised DTW distance from sequence x (frames, d) to each of several sequences
    stacked in `bases` (total frames, d), sequence k being rows offsets[k]:offsets[k+1]."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    bases = np.ascontiguousarray(bases, dtype=np.float64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    if x.ndim != 2 or bases.ndim != 2 or x.shape[1] != bases.shape[1] or len(x) == 0:
        raise ValueError("dtw: x and bases must be non-empty (frames, d) arrays with equal d")
    if np.any(np.diff(offsets) <= 0):
        raise ValueError("dtw: every base sequence needs at least one frame")
    return _dtw_many(x, bases, offsets)


def dtw_distance(x: np.ndarray, y: np.ndarray) -> float:
    """Length-normalised DTW distance between two (frames, d) sequences."""
    y = np.asarray(y, dtype=np.float64)
    return float(dtw_distances(x, y, np.array([0, len(y)]))[0])
