"""The tied engine's small per-class products as compiled loops, for two meanings (feedback).

At 50-150 signals full EM refits every class (~210) six times a step (focused EM's refreshes
keep every class near the best then), and each refit and evaluation does three stacks of tiny
matrix products (2 x D by D x 2, D x 2 by 2 x D, 2 x D by D x D), one BLAS call per class, the
2 x 2 solve (:func:`solve_and_logdet`) and two passes over the (c, D, D) precisions. Here each is one loop over the classes doing the same arithmetic: OpenBLAS's
kernels on this machine accumulate each entry of a product by fused multiply-adds in the
order of the inner index, from zero, and so do these loops (``_fma``: LLVM's llvm.fma, exact
on any CPU). Whether NumPy's products are those is checked once per process and shape
(:func:`products_are_numpys`); where they are not, the engine keeps NumPy's. The numbers are
then NumPy's bit for bit (tests/learner/test_engine_speed.py).
"""

from __future__ import annotations

import numpy as np

from parlance.learner.engines.common import compiled

_checked: dict = {}


def products_are_numpys(M: int, d: int) -> bool:
    """Whether the loops' products are NumPy's (its BLAS's) for M meanings in D dimensions, on
    random stacks of the engine's three shapes (once per process and shape)."""
    if (M, d) not in _checked:
        rng = np.random.default_rng(20)
        A, B = rng.normal(size=(64, M, d)), rng.normal(size=(64, M, d)) * 1e3
        P = rng.normal(size=(64, d, d)) * np.exp(rng.normal(size=(64, 1, 1)))
        inv, w, s = rng.normal(size=(d, d)), rng.uniform(1, 50, (64, M)), rng.uniform(1, 50, 64)
        _checked[(M, d)] = M == 2 and d >= 2 and bool(
            same(woodbury(A, B, w, inv, s), _woodbury_arrays(A, B, w, inv, s))
            and same(means(A, P), A @ P))
    return _checked[(M, d)]


def same(a, b) -> bool:
    if isinstance(a, tuple) or isinstance(b, tuple):
        return (a is None) == (b is None) and (a is None or all(same(x, y) for x, y in zip(a, b)))
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def solve_and_logdet(K: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.linalg.solve(K, V)`` and ``np.linalg.slogdet(K)[1]`` for a stack of M x M matrices
    K (c, M, M) and V (c, M, r). For M = 2 (feedback) by the arithmetic LAPACK's LU does on
    this build (row swap when |k21| > |k11|, reciprocal pivots: the same numbers bit for bit,
    tests/learner/test_engine_speed.py), without a LAPACK call per class; a singular K goes
    to LAPACK, which refuses it as before."""
    if K.shape[1] != 2 or V.shape[2] < 2 or len(K) < 48 or K.dtype != float or V.dtype != float:
        # LAPACK takes another path for one right-hand side; below ~48 classes its calls cost less
        return np.linalg.solve(K, V), np.linalg.slogdet(K)[1]
    x, logdet, regular = compiled(_solve_2, _solve_one)(np.ascontiguousarray(K), np.ascontiguousarray(V))
    if not regular:
        return np.linalg.solve(K, V), np.linalg.slogdet(K)[1]
    return x, logdet


def woodbury(V: np.ndarray, mu: np.ndarray, w: np.ndarray, inv: np.ndarray, s: np.ndarray):
    """(the precisions (c, D, D), log|K| (c,)) of :func:`_woodbury_arrays`, or None where a
    class's K is singular (the caller then takes NumPy's path)."""
    out = compiled(_woodbury, _solve_one, fma=True)(V, mu, w, inv, s)
    return out[:2] if out[2] else None


def means(mu: np.ndarray, precision: np.ndarray) -> np.ndarray:
    """mu @ precision, (c, M, D) by (c, D, D)."""
    return compiled(_means, fma=True)(mu, precision)


def _woodbury_arrays(V, mu, w, inv, s):
    """What the engine's refit does in NumPy (:func:`.gaussian.tied_engine`), for the check."""
    K = np.negative(V @ mu.transpose(0, 2, 1))
    K.reshape(len(K), 4)[:, ::3] += 1.0 / w
    solved, logdet_k = solve_and_logdet(K, V)
    precision = np.matmul(V.transpose(0, 2, 1), solved)
    precision += inv
    precision *= s[:, None, None]
    return precision, logdet_k


def _woodbury(V, mu, w, inv, s):
    """Per class: K = diag(1/w) - V mu^T, the solve K^-1 V (:func:`_solve_one`), and
    (V^T K^-1 V + inv) s; False where K is singular."""
    c, _, d = V.shape
    precision, logdet = np.empty((c, d, d)), np.empty(c)
    x = np.empty((2, d))
    for k in range(c):
        K = np.zeros((2, 2))
        for i in range(2):
            for j in range(2):
                acc = 0.0
                for q in range(d):
                    acc = _fma(V[k, i, q], mu[k, j, q], acc)
                K[i, j] = -acc
        K[0, 0] += 1.0 / w[k, 0]
        K[1, 1] += 1.0 / w[k, 1]
        logdet[k], regular = _solve_one(K, V[k], x)
        if not regular:
            return precision, logdet, False
        sk = s[k]
        for a in range(d):
            va0, va1 = V[k, 0, a], V[k, 1, a]
            for b in range(d):
                p = _fma(va1, x[1, b], _fma(va0, x[0, b], 0.0))
                precision[k, a, b] = (p + inv[a, b]) * sk
    return precision, logdet, True


def _means(mu, precision):
    c, M, d = mu.shape
    out = np.zeros((c, M, d))
    for k in range(c):
        for j in range(M):
            for q in range(d):
                m = mu[k, j, q]
                for b in range(d):
                    out[k, j, b] = _fma(m, precision[k, q, b], out[k, j, b])
    return out


def _solve_2(K, V):
    """:func:`_solve_one` class by class; False where a K is singular."""
    c, _, r = V.shape
    x, logdet = np.empty((c, 2, r)), np.empty(c)
    for k in range(c):
        logdet[k], regular = _solve_one(K[k], V[k], x[k])
        if not regular:
            return x, logdet, False
    return x, logdet, True


def _solve_one(K, V, x):
    """LAPACK's LU of one 2 x 2 K (a row swap when |k21| > |k11|, reciprocal pivots) and
    K^-1 V into ``x`` (2, r): (log|K|, True), or (0, False) where a pivot is 0 (the caller
    asks LAPACK: numba raises on a division by 0)."""
    k11, k12, k21, k22 = K[0, 0], K[0, 1], K[1, 0], K[1, 1]
    swap = np.abs(k21) > np.abs(k11)
    u11, u12 = (k21, k22) if swap else (k11, k12)
    if u11 == 0:
        return 0.0, False
    l21 = (k11 if swap else k21) * (1.0 / u11)
    u22 = (k12 if swap else k22) - l21 * u12
    if u22 == 0:
        return 0.0, False
    r1, r2 = (1, 0) if swap else (0, 1)
    inv11, inv22 = 1.0 / u11, 1.0 / u22
    for j in range(V.shape[1]):
        v1, v2 = V[r1, j], V[r2, j]
        x1 = (v2 - l21 * v1) * inv22
        x[1, j] = x1
        x[0, j] = (v1 - u12 * x1) * inv11
    return np.log(np.abs(u11)) + np.log(np.abs(u22)), True
