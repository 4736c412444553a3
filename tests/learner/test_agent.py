import numpy as np
import pytest

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.reuse import ReusedModel
from parlance.learner.selection import epsilon_greedy, greedy, most_likely_goals


def test_observe_checks_its_input_before_changing_anything():
    learner = Learner()
    nxt = int(learner.world.next_state[5, 1])
    for bad in [dict(button="left"), dict(signal=np.full(20, np.nan)), dict()]:
        with pytest.raises(ValueError):
            learner.observe(5, 1, nxt, **bad)
    with pytest.raises(ValueError, match="does not lead"):
        learner.observe(5, 1, (nxt + 1) % 624, button="correct")
    assert learner.n_steps == 0


def test_replaying_the_same_steps_gives_the_same_posterior():
    rng = np.random.default_rng(0)
    steps, state = [], 100
    learner = Learner()
    for _ in range(12):
        a = learner.choose_action(state, rng)
        nxt = int(learner.world.next_state[state, a])
        steps.append((state, a, nxt, rng.normal(size=20), "correct" if rng.random() < 0.3 else None))
        learner.observe(*steps[-1])
        state = nxt
    again = Learner()
    for st in steps:
        again.observe(*st)
    assert np.array_equal(learner.posterior(), again.posterior())


def test_step_meanings_and_reusable_model_follow_the_best_hypothesis():
    learner = Learner(LearnerConfig(em="none"))
    learner.observe(0, 1, int(learner.world.next_state[0, 1]), np.ones(20), "correct")
    learner.observe(1, 0, int(learner.world.next_state[1, 0]), None, "wrong")
    meanings = learner.step_meanings()
    assert meanings.shape == (2, 2) and np.allclose(meanings.sum(1), 1)
    model = learner.reusable_model()
    again = ReusedModel.from_dict(model.to_dict())
    x = np.ones((1, 20))
    assert np.allclose(again.meaning_probabilities(x), model.meaning_probabilities(x))


def test_greedy_follows_an_optimal_action_of_a_most_likely_goal():
    learner = Learner()
    q = np.zeros(624)
    q[42] = 1
    rng = np.random.default_rng(1)
    for state in range(0, 624, 37):
        assert learner.optimal[42, state, greedy(q, learner.optimal, state, rng)]
    assert list(most_likely_goals(q)) == [42]


def test_epsilon_greedy_explores_at_rate_epsilon():
    learner = Learner()
    q = np.zeros(624)
    q[42] = 1
    rng = np.random.default_rng(2)
    picks = [epsilon_greedy(q, learner.optimal, 300, rng, 0.5) for _ in range(2000)]
    off = np.mean([not learner.optimal[42, 300, a] for a in picks])
    n_bad = (~learner.optimal[42, 300]).sum()
    assert off == pytest.approx(0.5 * n_bad / 4, abs=0.04)


def test_unknown_strategy_is_refused():
    with pytest.raises(ValueError, match="action selection"):
        Learner(LearnerConfig(action_selection="curious"))


def _choices(learner, states, seed):
    rng = np.random.default_rng(seed)
    return [learner.choose_action(s, rng) for s in states]


def test_until_a_word_is_heard_the_robot_asks_where_the_answer_tells_most():
    """KNOWN_SELECTION: buttons only, nothing of the words to explore for; a word, and ε-greedy
    again, move for move."""
    world = Learner().world
    default, unc, eg = (Learner(LearnerConfig(**kw)) for kw in (
        {}, {"action_selection": "uncertainty"}, {"known_selection": None}))
    rng = np.random.default_rng(4)
    state = 0
    for _ in range(12):  # a goal-0 teacher pressing "correct"/"wrong"
        action = int(rng.integers(4))
        nxt = int(world.next_state[state, action])
        button = "correct" if action in np.flatnonzero(default.optimal[0, state]) else "wrong"
        for learner in (default, unc, eg):
            learner.observe(state, action, nxt, button=button)
        state = nxt
    states = list(range(0, 600, 7))
    assert _choices(default, states, 1) == _choices(unc, states, 1) != _choices(eg, states, 1)
    signal = np.zeros(20)
    for learner in (default, eg):
        learner.observe(state, 0, int(world.next_state[state, 0]), signal=signal)
    assert _choices(default, states, 2) == _choices(eg, states, 2)
