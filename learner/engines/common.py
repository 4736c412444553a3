"""Small pieces the engines share."""

from __future__ import annotations

import numpy as np

_compiled: dict = {}


def compiled(function, *helpers, fma: bool = False):
    """``function`` compiled by numba (``cache=True``: once per install, on disk), the module
    functions it calls (``helpers``) compiled first; numba's import is paid at the first call.
    ``fma``: the function calls ``_fma(a, b, c)``, a * b + c rounded once (LLVM's llvm.fma)."""
    if function not in _compiled:
        from numba import njit

        if fma:
            function.__globals__["_fma"] = _fma_intrinsic()
        for helper in helpers:   # the compiled function calls them by their global names
            if not hasattr(helper, "py_func"):   # not compiled for another function already
                function.__globals__[helper.__name__] = njit(cache=True, nogil=True)(helper)
        _compiled[function] = njit(cache=True, nogil=True)(function)
    return _compiled[function]


def _fma_intrinsic():
    if "fma" not in _compiled:
        from numba import types
        from numba.extending import intrinsic

        @intrinsic
        def fma(typingctx, a, b, c):
            return (types.float64(types.float64, types.float64, types.float64),
                    lambda context, builder, signature, args: builder.fma(*args))

        _compiled["fma"] = fma
    return _compiled["fma"]


def logsumexp_meanings(values: np.ndarray) -> np.ndarray:
    """logsumexp over axis 1 (meanings) of a (classes, meanings, signals) array; -inf where every
    meaning is impossible."""
    top = values.max(axis=1)
    safe = np.where(np.isfinite(top), top, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(np.exp(values - safe[:, None, :]).sum(axis=1)) + safe


def evidence_and_weights(log_joint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """log sum_j p(n_i | j) z_ij (Eq. 2 per signal) and the E-step weights w_ij (Eq. 3) of a
    (classes, meanings, signals) array, from one exponential; uniform weights where a class
    finds the signal impossible."""
    top = log_joint.max(axis=1, keepdims=True)
    safe = np.where(np.isfinite(top), top, 0.0)
    joint = np.exp(log_joint - safe)
    total = joint.sum(axis=1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_evidence = (np.log(total) + safe)[:, 0, :]
        weights = joint / total
    return log_evidence, np.where(total > 0, weights, 1.0 / log_joint.shape[1])


def in_place_evidence_and_weights(log_joint: np.ndarray, exact: bool = True):
    """(each class's log evidence summed over its signals (c,), its weights, None): those of
    :func:`evidence_and_weights` by the same operations on the same values, done in place in
    ``log_joint`` (a temporary, overwritten): the Gaussian engines' E-step. Where every signal is
    possible for every class (the usual case) the best meaning's exp(0) = 1 keeps each total
    >= 1, so the guards against impossible signals are skipped (a best meaning that is not
    finite leaves its class's sum not finite: the shared function then does it all again).
    ``exact=False`` leaves the logarithms out where it can: (None, the weights, what
    :func:`.gaussian_em.deferred` needs)."""
    if log_joint.shape[1] == 2:
        return _evidence_and_weights_2(log_joint, exact)
    log_evidence, weights, parts = in_place_evidence(log_joint, exact)
    return None if log_evidence is None else log_evidence.sum(axis=1), weights(), parts


def in_place_evidence(log_joint: np.ndarray, exact: bool = True):
    """:func:`in_place_evidence_and_weights` in two parts: each signal's log evidence (c, n)
    now, a function that gives the weights (into ``log_joint``, which nothing else may write
    meanwhile) when asked, and None (with ``exact=False`` and more than two meanings: None,
    the function, what :func:`.gaussian_em.deferred` needs)."""
    if log_joint.shape[1] == 2:
        top, e, total = _totals_2(log_joint)
        if np.isfinite(top).all():
            log_evidence = np.log(total)
            log_evidence += top
            return log_evidence, lambda: _weights_2(log_joint, e, total), None
    else:
        top = log_joint.max(axis=1, keepdims=True)
        if np.isfinite(top).all():
            joint = np.exp(np.subtract(log_joint, top, out=log_joint), out=log_joint)
            total = joint.sum(axis=1, keepdims=True)
            weights = lambda: np.divide(joint, total, out=joint)
            if not exact:
                return None, weights, (top[:, 0].sum(axis=1), np.abs(top[:, 0]).sum(axis=1),
                                       top, total)
            return (np.log(total) + top)[:, 0, :], weights, None
    log_evidence, weights = evidence_and_weights(log_joint)
    return log_evidence, lambda: weights, None


def _shared(log_joint: np.ndarray):
    log_evidence, weights = evidence_and_weights(log_joint)
    return log_evidence.sum(axis=1), weights, None


def _evidence_and_weights_2(log_joint: np.ndarray, exact: bool):
    """Two meanings: the better one's exp(0) is exactly 1, so only the other's exp is taken
    (the totals 1 + e, their logs and the weights 1 / total and e / total are the shared
    function's, bit for bit); the sums, not each signal's evidence, tell whether it is finite.
    Each signal's numbers come from two compiled loops (:func:`_two_totals`, :func:`_two_weights`):
    the same operations on the same values (numba and NumPy take exp and log from the same libm,
    tests/learner/test_engine_speed.py), one pass each instead of a dozen array operations; the
    sums stay NumPy's (its pairwise order)."""
    arrays = log_joint.dtype != np.float64 or not log_joint.flags.c_contiguous   # the loops take neither
    if arrays:
        top, e, total = _totals_2(log_joint)
        log_evidence = np.log(total) if exact else None
        if exact:
            log_evidence += top
    else:
        top, e, total, log_evidence = compiled(_two_totals)(log_joint, exact)
    sums = log_evidence.sum(axis=1) if exact else top.sum(axis=1)
    if not np.isfinite(sums).all():
        return _shared(log_joint)
    if arrays:
        weights = _weights_2(log_joint, e, total, total if exact else None)
    else:
        weights = compiled(_two_weights)(log_joint, e, total)
    if exact:
        return sums, weights, None
    return None, weights, (sums, np.abs(top).sum(axis=1), top, total)


def _two_totals(log_joint, exact):
    """:func:`_totals_2` (and with ``exact`` log total + top) per signal, in one loop: the better
    meaning's log joint (NaN if either is, as np.maximum), the other's exp relative to it, 1 + that."""
    c, _, n = log_joint.shape
    top, e, total = np.empty((c, n)), np.empty((c, n)), np.empty((c, n))
    log_evidence = np.empty((c, n) if exact else (0, 0))
    for k in range(c):
        for i in range(n):
            a0, a1 = log_joint[k, 0, i], log_joint[k, 1, i]
            if a0 != a0 or a1 != a1:
                hi = lo = np.nan
            elif a0 >= a1:
                hi, lo = a0, a1
            else:
                hi, lo = a1, a0
            other = np.exp(lo - hi)
            top[k, i], e[k, i] = hi, other
            total[k, i] = other + 1.0
            if exact:
                log_evidence[k, i] = np.log(other + 1.0) + hi
    return top, e, total, log_evidence


def _two_weights(log_joint, e, total):
    """:func:`_weights_2` in one loop, into ``log_joint``: 1 / total for the better meaning,
    e / total for the other (ties go to the first, as there)."""
    c, _, n = log_joint.shape
    for k in range(c):
        for i in range(n):
            other, best = e[k, i] / total[k, i], 1.0 / total[k, i]
            if log_joint[k, 0, i] >= log_joint[k, 1, i]:
                log_joint[k, 0, i], log_joint[k, 1, i] = best, other
            else:
                log_joint[k, 0, i], log_joint[k, 1, i] = other, best
    return log_joint


def _totals_2(log_joint: np.ndarray):
    """Two meanings' best log joint, the other's exp relative to it (e) and the totals 1 + e."""
    a0, a1 = log_joint[:, 0], log_joint[:, 1]
    top = np.maximum(a0, a1)
    e = np.minimum(a0, a1)
    with np.errstate(invalid="ignore"):   # inf - inf where a signal is impossible: redone
        e = np.exp(np.subtract(e, top, out=e), out=e)
    return top, e, e + 1.0


def _weights_2(log_joint: np.ndarray, e: np.ndarray, total: np.ndarray, out=None):
    """The weights 1 / total and e / total, into ``log_joint`` (``e`` and ``out`` overwritten)."""
    first = log_joint[:, 0] >= log_joint[:, 1]
    other = np.divide(e, total, out=e)
    best = np.divide(1.0, total, out=out)
    log_joint[:, 0] = np.where(first, best, other)   # a0 and a1 are read by first already
    log_joint[:, 1] = np.where(first, other, best)
    return log_joint


def unambiguous(z: np.ndarray, axis: int) -> np.ndarray:
    """Whether a step's z names one meaning (more than half the mass on its top meaning).

    In guidance a step where two actions are optimal splits z evenly between them; fitting the
    first model (theta^0) on such steps puts both meanings' means at the average of two
    words, which EM then needs many iterations to pull apart (docs/design.md)."""
    total = z.sum(axis=axis, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.squeeze((z / total).max(axis=axis, keepdims=True) > 0.5, axis=axis)
