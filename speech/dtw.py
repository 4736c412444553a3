"""Dynamic time warping between MFCC sequences (paper III-A.3, ref. [23]).

Two step patterns, both exact (the tests check them against a textbook implementation):

symmetric2 (Sakoe & Chiba 1978), the default:
    cost c[i, j]  = Euclidean distance between frame i of x and frame j of y
    D[0, 0]       = 2 c[0, 0]
    D[i, j]       = min(D[i-1, j-1] + 2 c[i, j], D[i-1, j] + c[i, j], D[i, j-1] + c[i, j])
    distance      = D[n-1, m-1] / (n + m)
  Every path then carries the same total weight n + m, so the distance is a weighted mean of
  frame costs, and a path that stretches one word (many horizontal steps) is not cheaper than
  the diagonal.
symmetric1 (the paper's setting before issue 12):
    D[i, j]       = c[i, j] + min(D[i-1, j-1], D[i-1, j], D[i, j-1]),  D[0, 0] = c[0, 0]
    L[i, j]       = 1 + L of the chosen predecessor; ties go to the diagonal, then (i-1, j)
    distance      = D[n-1, m-1] / L[n-1, m-1]   (L: the number of cells on the path)

Slope constraint (`band` > 0): cell (i, j) is allowed only within band * max(n, m) frames of
the straight line from (0, 0) to (n-1, m-1), widened to max(n, m) / min(n, m) so consecutive
rows always overlap and the end is always reachable. A word said at another speed stays
matched; a path that folds half a word onto one frame of the other is ruled out.

A sequence's distance to itself is 0 (the diagonal). The kernel is numba-compiled with
`cache=True`, so compilation is paid once per install (on disk) and loading once per process
(`SignalExtractor.warm_up`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, fastmath=False)
def _dtw_many(x, bases, offsets, band, symmetric2):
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
    diagonal_weight = 2.0 if symmetric2 else 1.0
    for k in range(k_count):
        lo = offsets[k]
        m = offsets[k + 1] - lo
        longer = max(n, m)
        width = max(band * longer, longer / min(n, m)) if band > 0 else 2.0 * longer
        slope = (m - 1) / (n - 1) if n > 1 else 0.0
        for i in range(n):
            centre = i * slope
            j_lo = max(0, int(np.ceil(centre - width)))
            j_hi = min(m - 1, int(np.floor(centre + width)))
            if n == 1:
                j_lo, j_hi = 0, m - 1
            for j in range(m):
                if j < j_lo or j > j_hi:
                    cur_d[j] = np.inf
                    cur_l[j] = 0.0
                    continue
                s = 0.0
                for t in range(d):
                    diff = x[i, t] - bases[lo + j, t]
                    s += diff * diff
                c = np.sqrt(s)
                if i == 0 and j == 0:
                    cur_d[j] = diagonal_weight * c
                    cur_l[j] = 1.0
                    continue
                best = np.inf
                best_l = 0.0
                if i > 0 and j > 0:
                    best = prev_d[j - 1] + diagonal_weight * c
                    best_l = prev_l[j - 1]
                if i > 0 and prev_d[j] + c < best:
                    best = prev_d[j] + c
                    best_l = prev_l[j]
                if j > 0 and cur_d[j - 1] + c < best:
                    best = cur_d[j - 1] + c
                    best_l = cur_l[j - 1]
                cur_d[j] = best
                cur_l[j] = best_l + 1.0
            prev_d, cur_d = cur_d, prev_d
            prev_l, cur_l = cur_l, prev_l
        out[k] = prev_d[m - 1] / (n + m if symmetric2 else prev_l[m - 1])
    return out


def dtw_distances(x: np.ndarray, bases: np.ndarray, offsets: np.ndarray, band: float = 0.0,
                  symmetric2: bool = False) -> np.ndarray:
    """Length-normalised DTW distance from sequence x (frames, d) to each of several sequences
    stacked in `bases` (total frames, d), sequence k being rows offsets[k]:offsets[k+1].
    `band` 0: no slope constraint; `symmetric2` False: the symmetric1 pattern."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    bases = np.ascontiguousarray(bases, dtype=np.float64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    if x.ndim != 2 or bases.ndim != 2 or x.shape[1] != bases.shape[1] or len(x) == 0:
        raise ValueError("dtw: x and bases must be non-empty (frames, d) arrays with equal d")
    if np.any(np.diff(offsets) <= 0):
        raise ValueError("dtw: every base sequence needs at least one frame")
    if not band >= 0:
        raise ValueError("dtw: band must be >= 0")
    return _dtw_many(x, bases, offsets, float(band), bool(symmetric2))


def dtw_distance(x: np.ndarray, y: np.ndarray, band: float = 0.0, symmetric2: bool = False) -> float:
    """Length-normalised DTW distance between two (frames, d) sequences."""
    y = np.asarray(y, dtype=np.float64)
    return float(dtw_distances(x, y, np.array([0, len(y)]), band, symmetric2)[0])
