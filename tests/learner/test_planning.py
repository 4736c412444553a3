import numpy as np
import pytest

from parlance.learner.planning import optimal_actions, plan, value_iteration
from parlance.learner.world import default_world


@pytest.fixture(scope="module")
def world():
    return default_world()


@pytest.fixture(scope="module")
def optimal(world):
    return optimal_actions(world)


def test_following_any_optimal_action_reaches_the_goal_from_every_state(world, optimal):
    rng = np.random.default_rng(0)
    for goal in rng.choice(624, size=60, replace=False):
        state = np.arange(624)
        for _ in range(60):  # every state is at most ~30 actions from every goal
            # a random optimal action in every state at once: the best random score among them
            choice = np.argmax(optimal[goal, state] * rng.random((624, 4)), axis=1)
            state = world.next_state[state, choice]
        assert np.all(state == goal)


def test_at_the_goal_exactly_the_staying_actions_are_optimal(world, optimal):
    goals = np.arange(624)
    assert np.array_equal(optimal[goals, goals], ~world.succeeds)


def test_every_state_has_an_optimal_action_for_every_goal(optimal):
    assert optimal.any(axis=2).all()


def test_values_are_the_discounted_distances(world):
    value = value_iteration(world)
    goal = 17
    path = plan(world, 400, goal)
    assert value[goal, 400] == pytest.approx(0.95 ** (len(path) - 1) / 0.05)
    assert value[goal, goal] == pytest.approx(1 / 0.05)


def test_plan_reaches_the_goal_with_moving_actions(world):
    for start, goal in [(0, 623), (311, 5), (42, 42)]:
        state = start
        for a in plan(world, start, goal):
            assert world.succeeds[state, a]
            state = int(world.next_state[state, a])
        assert state == goal
