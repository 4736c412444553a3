"""Frames (II-A, II-B): the meanings a task hypothesis implies for a step, the paper's z_ij.

A *feedback* word judges the action just performed: p(correct | s, a, xi) = 1 - alpha when
``a`` is optimal in ``s`` under xi, else alpha.

A *guidance* word names the action the teacher wants next. Our teacher speaks after the
robot has acted (paper Fig. 2), looking at the state the action produced, so a guidance word
refers to the state AFTER the action, ``s_{i+1}``: p(j | s_{i+1}, xi) shares 1 - alpha over the
optimal actions there and alpha over the others. Everything in Parlance (the simulated
teacher, the learner, the server) uses this convention.

Per step, every hypothesis falls in one of a few *codes* (feedback: was the action optimal,
2 codes; guidance: which of the 4 actions are optimal, a 4-bit pattern). The meanings depend on
the hypothesis only through its code, which is what makes equivalence classes (II-C) cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Frame:
    name: str
    meanings: tuple[str, ...]
    n_codes: int

    def meaning_index(self, meaning: str) -> int:
        try:
            return self.meanings.index(meaning)
        except ValueError:
            allowed = ", ".join(self.meanings)
            raise ValueError(f"'{meaning}' is not a meaning of the {self.name} frame ({allowed})") from None

    def codes(self, optimal: np.ndarray, state: int, action: int, next_state: int) -> np.ndarray:
        """Each hypothesis's code for one step, shape (hypotheses,)."""
        if self.name == "feedback":
            return optimal[:, state, action].astype(np.int64)
        bits = optimal[:, next_state, :].astype(np.int64)
        return bits @ (1 << np.arange(bits.shape[1]))

    def code_table(self, alpha: float) -> np.ndarray:
        """z for every code, shape (n_codes, meanings): row ``c`` is p(meaning | code c), the
        z_ij of Eq. 2 (feedback) and Eq. 5 (guidance)."""
        if self.name == "feedback":
            # code 1: the action is optimal.
            return np.array([[alpha, 1.0 - alpha], [1.0 - alpha, alpha]])
        n = len(self.meanings)
        table = np.zeros((self.n_codes, n))
        for code in range(self.n_codes):
            good = np.array([(code >> j) & 1 for j in range(n)], dtype=bool)
            k = good.sum()
            if k in (0, n):
                table[code] = 1.0 / n  # no preference: cannot happen for a reachable goal
            else:
                table[code] = np.where(good, (1.0 - alpha) / k, alpha / (n - k))
        return table


FEEDBACK = Frame("feedback", ("correct", "wrong"), n_codes=2)
GUIDANCE = Frame("guidance", ("left", "right", "grasp", "release"), n_codes=16)
FRAMES = {f.name: f for f in (FEEDBACK, GUIDANCE)}


def get_frame(name: str) -> Frame:
    try:
        return FRAMES[name]
    except KeyError:
        raise ValueError(f"unknown frame '{name}': use 'feedback' or 'guidance'") from None


def known_signal_likelihood(frame: Frame, meaning: int, error: float) -> np.ndarray:
    """p(d | z = j) for a known button d (Eq. 6): 1 - error for its own meaning."""
    n = len(frame.meanings)
    p = np.full(n, error / (n - 1))
    p[meaning] = 1.0 - error
    return p


def intended_meaning(frame: Frame, optimal_for_goal: np.ndarray, state: int, action: int,
                     next_state: int, rng: np.random.Generator) -> int:
    """What a perfect teacher of this goal means at this step (the simulated teacher's truth)."""
    if frame.name == "feedback":
        return 0 if optimal_for_goal[state, action] else 1
    return int(rng.choice(np.flatnonzero(optimal_for_goal[next_state])))
