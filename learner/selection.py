"""Action selection (III-A.2). A strategy maps (belief, state) to an action; add new ones to
STRATEGIES (an uncertainty-driven one can come later)."""

from __future__ import annotations

from typing import Callable

import numpy as np

Strategy = Callable[[np.ndarray, np.ndarray, int, np.random.Generator, float], int]


def most_likely_goals(posterior: np.ndarray) -> np.ndarray:
    """All hypotheses tied at the top (at the start every one is)."""
    return np.flatnonzero(posterior >= posterior.max() * (1 - 1e-9))


def greedy(posterior, optimal, state, rng, epsilon=0.0) -> int:
    """Follow the policy of the most likely hypothesis; ties broken at random."""
    goal = rng.choice(most_likely_goals(posterior))
    return int(rng.choice(np.flatnonzero(optimal[goal, state])))


def random_action(posterior, optimal, state, rng, epsilon=0.0) -> int:
    return int(rng.integers(optimal.shape[2]))


def epsilon_greedy(posterior, optimal, state, rng, epsilon=0.1) -> int:
    if rng.random() < epsilon:
        return random_action(posterior, optimal, state, rng)
    return greedy(posterior, optimal, state, rng)


STRATEGIES: dict[str, Strategy] = {"egreedy": epsilon_greedy, "random": random_action, "greedy": greedy}


def get_strategy(name: str) -> Strategy:
    try:
        return STRATEGIES[name]
    except KeyError:
        raise ValueError(f"unknown action selection '{name}': use one of {', '.join(STRATEGIES)}") from None
