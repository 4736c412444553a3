"""Tasks and planning (III-A.2): one task hypothesis per goal state, solved by value iteration."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from parlance.learner.world import World, default_world

GAMMA = 0.95


def value_iteration(world: World, gamma: float = GAMMA) -> np.ndarray:
    """Optimal values ``V[goal, state]`` for every goal at once (reward 1 on arriving in the goal).

    The goal's own value is known in closed form (a failed action stays, earning 1 every step:
    ``1 / (1 - gamma)``), so starting from it the sweeps reach the exact fixed point after as
    many sweeps as the longest shortest path, instead of converging only geometrically.
    """
    n = world.n_states
    nxt = world.next_state
    goals = np.arange(n)
    # (goal, state) pairs where some action arrives in the goal: their value is the goal's.
    adjacent = (nxt[None, :, :] == goals[:, None, None]).any(axis=2)
    value = np.zeros((n, n))
    value[goals, goals] = 1.0 / (1.0 - gamma)
    for _ in range(10 * n):
        new = gamma * np.maximum.reduce([value[:, nxt[:, a]] for a in range(world.n_actions)])
        np.maximum(new, np.where(adjacent, 1.0 / (1.0 - gamma), 0.0), out=new)
        if np.array_equal(new, value):
            break
        value = new
    return value


@lru_cache(maxsize=4)
def optimal_actions(world: World | None = None, gamma: float = GAMMA) -> np.ndarray:
    """``optimal[goal, state, action]``: the action is optimal for that goal, ties kept.

    At the goal the optimal actions are exactly those that fail (and so stay there).
    """
    world = world or default_world()
    value = value_iteration(world, gamma)
    n = world.n_states
    nxt = world.next_state
    arrive = nxt[None, :, :] == np.arange(n)[:, None, None]
    q = arrive + gamma * value[:, nxt]
    optimal = q >= q.max(axis=2, keepdims=True) - 1e-9
    optimal.setflags(write=False)
    return optimal


def plan(world: World, start: int, goal: int, optimal: np.ndarray | None = None) -> list[int]:
    """The shortest action sequence from ``start`` to ``goal`` (first optimal action each time)."""
    optimal = optimal_actions(world) if optimal is None else optimal
    actions, state = [], int(start)
    while state != goal:
        moving = optimal[goal, state] & world.succeeds[state]
        action = int(np.flatnonzero(moving)[0])
        actions.append(action)
        state = int(world.next_state[state, action])
        if len(actions) > world.n_states:
            raise RuntimeError("planning did not reach the goal")  # cannot happen: the graph is connected
    return actions


def distances_from(world: World, start: int) -> np.ndarray:
    """(states,) the fewest moves from ``start`` to every state (breadth-first over
    ``next_state``; 0 at the start itself)."""
    distance = np.full(world.n_states, -1, dtype=np.int64)
    distance[start] = 0
    frontier = np.array([start])
    while frontier.size:
        reached = np.unique(world.next_state[frontier])
        reached = reached[distance[reached] < 0]
        distance[reached] = distance[frontier[0]] + 1
        frontier = reached
    return distance


def goal_at_distance(world: World, start: int, distance: int, rng: np.random.Generator) -> int:
    """A goal ``distance`` moves from ``start`` (0: the start itself), drawn uniformly among them."""
    if distance < 0:
        raise ValueError(f"a goal distance must be at least 0, got {distance}")
    at = np.flatnonzero(distances_from(world, start) == distance)
    if not at.size:
        raise ValueError(f"no state is {distance} moves from state {start}")
    return int(rng.choice(at))
