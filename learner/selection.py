"""Action selection (III-A.2). A strategy maps (belief, state) to an action; add new ones to
STRATEGIES. A strategy gets the task masses, the planner's optimal actions, the current state, a
Generator and epsilon, and (``belief``) the :class:`learner.posterior.TaskPosterior` itself, which
``uncertainty`` and ``separate`` read.

Every strategy but ``random`` (the paper's baseline) is guarded against stalls by
:func:`guarded`: when the belief has not moved over the last answers and no task is above
CONFIDENT, the robot makes the most separating move (:mod:`learner.separation`)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from parlance.learner import active, separation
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
    return _planned(posterior, optimal, state, rng, epsilon, belief,
                    lambda q, tp: active.move_values(q, tp, default_world().next_state))


def separate(posterior, optimal, state, rng, epsilon=0.1, belief=None) -> int:
    """Ask where the answer separates the tasks that are left (:mod:`learner.separation`),
    planned over a few moves, beside PROGRESS times the mass of the tasks for which a move
    that goes somewhere is optimal (a move that stays tells nothing more about the task than
    its answer: at the best guess a no-op only confirms it). Above CONFIDENT, and with
    epsilon's random moves, as ``uncertainty``. Without ``belief``, ε-greedy."""
    return _planned(posterior, optimal, state, rng, epsilon, belief, separating_values)


def _planned(posterior, optimal, state, rng, epsilon, belief, values_of) -> int:
    """The frame of the planning strategies: ε-greedy without a belief; a random move with
    probability epsilon times the share of unreadable answers; greedy above CONFIDENT; else
    the best move of ``values_of(posterior, belief)`` (states, actions)."""
    if belief is None:
        return epsilon_greedy(posterior, optimal, state, rng, epsilon)
    if rng.random() < epsilon * active.unreadable_share(belief):
        return random_action(posterior, optimal, state, rng)
    if posterior.max() > CONFIDENT:
        return greedy(posterior, optimal, state, rng)
    values = values_of(posterior, belief)[state]
    # Ties within float32's rounding (the tables' products) are ties: which of two equal moves
    # wins must not depend on how BLAS rounded them, or a replay could choose differently.
    return int(rng.choice(np.flatnonzero(values >= values.max() * (1 - TIE))))


def separating_values(posterior: np.ndarray, belief) -> np.ndarray:
    """(states, actions) ``separate``'s value of every move."""
    next_state = default_world().next_state
    if posterior.sum() <= 0:
        return np.zeros(next_state.shape)
    weights = active.readable_belief(posterior, belief)
    planned = separation.plan_separation(separation.separation(posterior, belief, weights), next_state)
    progress = active.questions(belief.optimal, belief.frame, belief.alpha).progress(weights)
    moves = next_state != np.arange(len(next_state))[:, None]
    return planned + active.PROGRESS * np.where(moves, progress, 0.0)


def guarded(strategy: Strategy, name: str) -> Callable[..., int]:
    """``strategy`` with the stall guard: ``trace`` the top task's mass after every step and
    ``unknown`` the mass of "I can't tell yet" (:class:`learner.agent.Learner` keeps both)."""
    watch = name != "random"

    def choose(posterior, optimal, state, rng, epsilon, belief, trace, unknown) -> int:
        if watch and belief is not None and separation.stalled(trace, unknown):
            return separation.most_separating(posterior, belief, state, rng)
        return strategy(posterior, optimal, state, rng, epsilon, belief=belief)

    return choose


STRATEGIES: dict[str, Strategy] = {"egreedy": epsilon_greedy, "random": random_action, "greedy": greedy,
                                   "uncertainty": uncertainty, "separate": separate}


def get_strategy(name: str) -> Strategy:
    try:
        return STRATEGIES[name]
    except KeyError:
        raise ValueError(f"unknown action selection '{name}': use one of {', '.join(STRATEGIES)}") from None
