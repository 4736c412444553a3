"""Gaussian EM to convergence for a few classes with a tied covariance: what the robot reports
of the teacher (:mod:`learner.posterior.reliability`) reads the most likely classes' meanings
from it, after every answer.

The tied engine's M- and E-steps (:func:`.gaussian.tied_engine`: the covariance by Woodbury
from one shared D x D inverse, the same penalised evidence and EM's test on it), one class at
a time in a compiled loop: for one class an iteration of the engine's ~50 array operations
costs ~0.1 ms of call overhead, here a few microseconds. numba compiles it once per install
(``cache=True``, as :mod:`speech.dtw`), on the first report. The numbers are the engine's to
rounding (tests/learner/test_reliability.py).
"""

from __future__ import annotations

import itertools

import numpy as np

from parlance.learner.engines.common import compiled   # noqa: F401 (also the report's)

IMPOSSIBLE = -1e3   # log z of an impossible meaning, for :func:`mapped`
REACHED = 0.05      # weights this close to a fit found (:func:`converge`'s ``until``) end there


def converge(data, log_z: np.ndarray, weights: np.ndarray, score: np.ndarray, tol: float,
             max_iter: int, prepared: tuple | None = None,
             until: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(p(meaning | signal) (c, M, n), the penalised evidence (c,)) where EM stops that goes on
    from ``weights`` (c, M, n), the E-step of a fit whose evidence was ``score`` (c,; inf: none
    yet): a class stops once it moves by less than ``tol``, or after ``max_iter`` more
    iterations (as :func:`.gaussian.em_scores`). ``data``: a :class:`.gaussian.GaussianData`
    without fixed signals (``prepared``: :func:`prepare` of it, if the caller has it). Not
    finite where a signal is impossible for a class (the caller then runs the engine).
    ``until`` (c, M, n): fits already found; a class whose weights come within REACHED of its
    own stops there, its evidence -inf (a restart that ends where EM has been adds nothing)."""
    c = np.ascontiguousarray
    until = np.empty((0, 1, 1)) if until is None else c(until, dtype=float)
    return compiled(_converge, _solve)(
        *(prepare(data) if prepared is None else prepared), c(log_z, dtype=float),
        c(weights, dtype=float), c(score, dtype=float), float(tol), int(max_iter), until, REACHED)


def prepare(data) -> tuple:
    """What every EM on ``data`` shares: the signals, their scatter, the inverse and log
    determinant of the prior's part of the covariance, the prior."""
    X, m0, psi, kappa, nu = data.X, data.centre, data.prior_cov, data.kappa, data.nu
    T = X.T @ X if data.scatter is None else data.scatter
    B = nu * psi + data.n_meanings * kappa * np.outer(m0, m0) + T
    c = np.ascontiguousarray
    return (c(X, dtype=float), c(T, dtype=float), c(np.linalg.inv(B)), float(np.linalg.slogdet(B)[1]),
            c(m0, dtype=float), c(psi, dtype=float), float(kappa), float(nu))


def groups(data, n_meanings: int, tol: float, max_iter: int, prepared: tuple | None = None) -> np.ndarray:
    """(M, n) the signals' own groups, blind to every task: the largest group bisected along its
    principal direction until there are M, then tied EM with every meaning equally likely.
    A class's EM may start from them besides z (:func:`mapped`): from z it can stop where the
    mistakes the task implies are heard as right answers (docs/results/reliability)."""
    X = data.X
    members = [np.arange(len(X))]
    while len(members) < n_meanings:
        largest = members.pop(int(np.argmax([len(m) for m in members])))
        whole = len(largest) == len(X) and prepared is not None   # the first split: T is known
        Xg = X if whole else X[largest]
        mean = Xg.mean(axis=0)   # the principal direction: the scatter's top eigenvector
        scatter = prepared[1] if whole else Xg.T @ Xg
        direction = np.linalg.eigh(scatter - len(Xg) * np.outer(mean, mean))[1][:, -1]
        side = (Xg - mean) @ direction > 0
        members += [largest[side], largest[~side]]
    W = np.zeros((1, n_meanings, len(X)))
    for j, m in enumerate(members):
        W[0, j, m] = 1.0
    if not max_iter:   # the bisection alone (the report's: batch.GROUPS_ITER)
        return W[0]
    flat = np.full(W.shape, -np.log(n_meanings))
    return converge(data, flat, W, np.array([np.inf]), tol, max_iter, prepared)[0][0]


def mapped(groups: np.ndarray, log_z: np.ndarray) -> np.ndarray:
    """(c, M, n) per class, the groups (M, n) given to the meanings in the order its z favours
    most (the permutation that maximises sum_ij W_ji log z_ji; an impossible meaning costs
    IMPOSSIBLE)."""
    M = len(groups)
    orders = np.array(list(itertools.permutations(range(M))))              # (P, M)
    fit = np.einsum("gi,cji->cgj", groups, np.maximum(log_z, IMPOSSIBLE))   # group g as meaning j
    best = fit[:, orders, np.arange(M)].sum(axis=2).argmax(axis=1)          # (c,)
    return groups[orders[best]]


def warm_up() -> None:
    """Load (or compile) the loop now, not at the first report (:func:`.reliability.warm_up`)."""
    from parlance.learner.engines.gaussian import GaussianData

    X = np.vstack([np.eye(3), -np.eye(3)])
    half = np.full((1, 2, 6), 0.5)
    converge(GaussianData(X, None, np.zeros(3), np.eye(3), 0.01, 1.0, 2), np.log(half), half,
             np.array([np.inf]), 1e-6, 2)


def _converge(X, T, inv, logdet_b, m0, psi, kappa, nu, log_z, weights, score, tol, max_iter,
              until, reached_at):
    c, M, n = log_z.shape
    d = X.shape[1]
    out, reached = weights.copy(), score.copy()
    mu, V, b = np.empty((M, d)), np.empty((M, d)), np.empty((M, d))
    K, precision, joint = np.empty((M, M)), np.empty((d, d)), np.empty((M, n))
    N, w, half = np.empty(M), np.empty(M), np.empty(M)
    XT = np.ascontiguousarray(X.T)
    for k in range(c):
        W, last = weights[k].copy(), score[k]
        for _ in range(max_iter):   # the M-step on W (M, n), the E-step, the score, in loops
            for j in range(M):      # along rows, no temporaries: ~30 % faster than small BLAS calls
                N[j] = W[j].sum()
                w[j] = N[j] + kappa
                for a in range(d):
                    mu[j, a] = kappa * m0[a]
                for i in range(n):
                    for a in range(d):
                        mu[j, a] += W[j, i] * X[i, a]
                for a in range(d):
                    mu[j, a] /= w[j]
                    V[j, a] = 0.0
                for e in range(d):   # V = mu B^-1, row by row
                    for a in range(d):
                        V[j, a] += mu[j, e] * inv[e, a]
            for j in range(M):
                for l in range(M):
                    total = 0.0
                    for a in range(d):
                        total += V[j, a] * mu[l, a]
                    K[j, l] = -total
                K[j, j] += 1.0 / w[j]
            s = nu + N.sum()
            solved, logdet_k = _solve(K, V.copy())
            for a in range(d):
                for e in range(d):
                    total = 0.0
                    for j in range(M):
                        total += V[j, a] * solved[j, e]
                    precision[a, e] = (inv[a, e] + total) * s
            logdet = logdet_b + np.log(w).sum() + logdet_k - d * np.log(s)
            for j in range(M):
                for e in range(d):
                    b[j, e] = 0.0
                for a in range(d):
                    for e in range(d):
                        b[j, e] += mu[j, a] * precision[a, e]
                total = 0.0
                for a in range(d):
                    total += b[j, a] * mu[j, a]
                half[j] = 0.5 * total
                for i in range(n):
                    joint[j, i] = 0.0
                for a in range(d):   # along the signals: independent sums, vectorised
                    for i in range(n):
                        joint[j, i] += b[j, a] * XT[a, i]
            evidence = 0.0
            for i in range(n):
                top = -np.inf
                for j in range(M):
                    joint[j, i] += log_z[k, j, i] - half[j]
                    top = max(top, joint[j, i])
                total = 0.0
                for j in range(M):
                    W[j, i] = np.exp(joint[j, i] - top)
                    total += W[j, i]
                for j in range(M):
                    W[j, i] /= total
                evidence += np.log(total) + top
            r = mu - m0
            new = (evidence - 0.5 * ((precision * T).sum() + n * (logdet + d * np.log(2 * np.pi)))
                   - 0.5 * kappa * ((r @ precision) * r).sum()
                   - 0.5 * nu * (logdet + (precision * psi).sum()))
            reached[k] = new
            if len(until):
                gap = 0.0
                for j in range(M):
                    for i in range(n):
                        gap = max(gap, abs(W[j, i] - until[k, j, i]))
                if gap < reached_at:
                    reached[k] = -np.inf
                    break
            if abs(new - last) < tol:
                break
            last = new
        out[k] = W
    return out, reached


def _solve(K, V):
    """(K^-1 V, log|det K|) by Gaussian elimination with partial pivoting (as LAPACK's LU),
    K (M, M) and V (M, D) overwritten: M x M is 2 x 2 or 4 x 4 (numba compiles this faster
    than numpy.linalg's)."""
    M = K.shape[0]
    logdet = 0.0
    for j in range(M):
        p = j
        for i in range(j + 1, M):
            if abs(K[i, j]) > abs(K[p, j]):
                p = i
        if p != j:
            for col in range(M):
                K[j, col], K[p, col] = K[p, col], K[j, col]
            for col in range(V.shape[1]):
                V[j, col], V[p, col] = V[p, col], V[j, col]
        logdet += np.log(abs(K[j, j]))
        for i in range(j + 1, M):
            f = K[i, j] / K[j, j]
            K[i, j:] -= f * K[j, j:]
            V[i] -= f * V[j]
    for j in range(M - 1, -1, -1):
        for i in range(j + 1, M):
            V[j] -= K[j, i] * V[i]
        V[j] /= K[j, j]
    return V, logdet
