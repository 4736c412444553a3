"""Small pieces the engines share."""

from __future__ import annotations

import numpy as np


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


def unambiguous(z: np.ndarray, axis: int) -> np.ndarray:
    """Whether a step's z names one meaning (more than half the mass on its top meaning).

    In guidance a step where two actions are optimal splits z evenly between them; fitting the
    first model (theta^0) on such steps puts both meanings' means at the average of two
    words, which EM then needs many iterations to pull apart (docs/design.md)."""
    total = z.sum(axis=axis, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.squeeze((z / total).max(axis=axis, keepdims=True) > 0.5, axis=axis)
