"""Is the robot right when it says so? Calibration of the belief over simulated runs.

"Show me" at q = 0.9 is a promise to the teacher, so beside how fast q(ξ*) rises we measure
how often the most likely task is the taught one when the robot is confident. Inputs are per
run and step (after every answer): ``q_top``, the q of the most likely task, and ``right``,
whether that task is the taught one; both (runs, steps). Only the steps after answer
``after`` (default 10) count: before, a lucky guess is cheap and nobody acts on it.

* precision at ``level``: of the steps where q_top ≥ level, the share where the top task is
  the taught one (pooled over runs; NaN if no step is confident);
* confidently wrong: the runs with a step where a wrong task has q ≥ level;
* flips: the runs confident on the taught task at some step and on another task later;
* reliability: q_top in bins against how often the top task was right in each bin.
"""

from __future__ import annotations

import numpy as np

AFTER = 10
LEVEL = 0.9
EDGES = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.99, 1.0])
"""Reliability bins: tenths, with the last split at 0.99, where most confident steps fall."""


def _late(q_top, right, after: int) -> tuple[np.ndarray, np.ndarray]:
    q_top, right = np.atleast_2d(np.asarray(q_top, dtype=float)), np.atleast_2d(np.asarray(right, dtype=bool))
    if q_top.shape != right.shape:
        raise ValueError(f"q_top {q_top.shape} and right {right.shape} must have the same shape")
    return q_top[:, after:], right[:, after:]


def precision(q_top, right, level: float = LEVEL, after: int = AFTER) -> tuple[float, int]:
    """(share of confident steps that are right, number of confident steps)."""
    q, ok = _late(q_top, right, after)
    confident = q >= level
    n = int(confident.sum())
    return (float(ok[confident].mean()) if n else float("nan")), n


def confidently_wrong(q_top, right, level: float = LEVEL, after: int = AFTER) -> np.ndarray:
    """(runs,) bool: a wrong task had q ≥ level at some step."""
    q, ok = _late(q_top, right, after)
    return ((q >= level) & ~ok).any(axis=1)


def flips(q_top, right, level: float = LEVEL, after: int = AFTER) -> np.ndarray:
    """(runs,) bool: confident on the taught task at a step, and on another at a later one."""
    q, ok = _late(q_top, right, after)
    confident = q >= level
    if not q.shape[1]:  # a run no longer than `after`
        return np.zeros(len(q), dtype=bool)
    steps = np.arange(q.shape[1])
    first_right = np.where((confident & ok).any(axis=1), (confident & ok).argmax(axis=1), q.shape[1])
    return (confident & ~ok & (steps > first_right[:, None])).any(axis=1)


def reliability(q_top, right, edges: np.ndarray = EDGES, after: int = AFTER) -> dict[str, np.ndarray]:
    """Per bin of q_top (``edges``, the last bin closed): steps, their mean q_top, and the
    share where the top task was the taught one (NaN for an empty bin)."""
    q, ok = _late(q_top, right, after)
    q, ok = q.ravel(), ok.ravel()
    edges = np.asarray(edges, dtype=float)
    bins = np.clip(np.searchsorted(edges, q, side="right") - 1, 0, len(edges) - 2)
    steps = np.bincount(bins, minlength=len(edges) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_q = np.bincount(bins, weights=q, minlength=len(edges) - 1) / steps
        share = np.bincount(bins, weights=ok, minlength=len(edges) - 1) / steps
    return {"edges": edges, "steps": steps, "mean_q": mean_q, "right": share}


def summary(q_top, right, level: float = LEVEL, after: int = AFTER) -> dict:
    """The figures above in one JSON-ready dict (``runs``: how many)."""
    value, confident_steps = precision(q_top, right, level, after)
    table = reliability(q_top, right, after=after)
    return {
        "after": after, "level": level, "runs": int(np.atleast_2d(q_top).shape[0]),
        "precision": None if np.isnan(value) else value, "confident_steps": confident_steps,
        "confidently_wrong_runs": int(confidently_wrong(q_top, right, level, after).sum()),
        "flips": int(flips(q_top, right, level, after).sum()),
        "reliability": {"edges": table["edges"].tolist(), "steps": table["steps"].tolist(),
                        "mean_q": [None if np.isnan(v) else float(v) for v in table["mean_q"]],
                        "right": [None if np.isnan(v) else float(v) for v in table["right"]]},
    }


def bootstrap(statistic, q_top, right, rng: np.random.Generator, resamples: int = 2000,
              interval: tuple[float, float] = (5, 95)) -> tuple[float, float]:
    """Percentile interval of ``statistic(q_top, right)`` (a number) over runs resampled with
    replacement: runs are the independent units, steps within a run are not."""
    q_top, right = np.atleast_2d(q_top), np.atleast_2d(right)
    picks = rng.integers(len(q_top), size=(resamples, len(q_top)))
    values = np.array([statistic(q_top[p], right[p]) for p in picks], dtype=float)
    low, high = np.nanpercentile(values, interval)
    return float(low), float(high)
