"""Action selection (III-A.2). A strategy maps (belief, state) to an action; add new ones to
STRATEGIES. A strategy gets the task masses, the planner's optimal actions, the current state, a
Generator and epsilon, and (``belief``) the :class:`learner.posterior.TaskPosterior` itself, which
only ``uncertainty`` reads."""

from __future__ import annotations

from typing import Callable

import numpy as np

from parlance.learner import active
from parlance.learner.world import default_world

Strategy = Callable[..., int]

CONFIDENT = 0.9  # above this mass on one task, show it: move towards it (docs/design.md)
TIE = 1e-5       # relative: uncertainty's move values this close to the best are equal


def most_likely_goals(posterior: np.ndarray) -> np.ndarray:
    """All hypotheses tied at the top (at the start every one is)."""
    return np.flatnonzero(posterior >= posterior.max() * (1 - 1e-9))


def greedy(posterior, optimal, state, rng, epsilon=0.0, belief=None) -> int:
    """Follow the policy of the most likely hypothesis; ties broken at random."""
    goal = rng.choice(most_likely_goals(posterior))
    return int(rng.choice(np.flatnonzero(optimal[goal, state])))


def random_action(posterior, optimal, state, rng, epsilon=0.0, belief=None) -> int:
    return int(rng.integers(optimal.shape[2]))


def epsilon_greedy(posterior, optimal, state, rng, epsilon=0.1, belief=None) -> int:
    if rng.random() < epsilon:
        return random_action(posterior, optimal, state, rng)
    return greedy(posterior, optimal, state, rng)


def uncertainty(posterior, optimal, state, rng, epsilon=0.1, belief=None) -> int:
    """Ask where the answer tells the most (:mod:`learner.active`); once one task holds more
    than CONFIDENT of the mass, move towards it as greedy does, so the teacher sees it done.
    A random move with probability epsilon times the share of answers that were words being
    learnt (none with buttons or a reused model: docs/design.md). Without ``belief``, ε-greedy."""
    if belief is None:
        return epsilon_greedy(posterior, optimal, state, rng, epsilon)
    if rng.random() < epsilon * active.unreadable_share(belief):
        return random_action(posterior, optimal, state, rng)
    if posterior.max() > CONFIDENT:
        return greedy(posterior, optimal, state, rng)
    values = active.move_values(posterior, belief, default_world().next_state)[state]
    # Ties within float32's rounding (the tables' products) are ties: which of two equal moves
    # wins must not depend on how BLAS rounded them, or a replay could choose differently.
    return int(rng.choice(np.flatnonzero(values >= values.max() * (1 - TIE))))


STRATEGIES: dict[str, Strategy] = {"egreedy": epsilon_greedy, "random": random_action, "greedy": greedy,
                                   "uncertainty": uncertainty}


def get_strategy(name: str) -> Strategy:
    try:
        return STRATEGIES[name]
    except KeyError:
        raise ValueError(f"unknown action selection '{name}': use one of {', '.join(STRATEGIES)}") from None
