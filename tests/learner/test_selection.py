import numpy as np
import pytest

from parlance.learner import active
from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.selection import STRATEGIES, get_strategy, uncertainty
from parlance.learner.teacher import SimulatedTeacher, SyntheticSource, assign_words


def _two_goals_and_a_state(optimal):
    """Two goals and a state where no move is optimal for both (each move separates them or
    is wrong for both)."""
    g1, g2 = 100, 300
    for s in range(optimal.shape[1]):
        if not (optimal[g1, s] & optimal[g2, s]).any() and (optimal[g1, s] ^ optimal[g2, s]).any():
            return g1, g2, s
    raise AssertionError("no such state")


def test_uncertainty_prefers_a_move_that_separates_two_equally_likely_goals():
    learner = Learner(LearnerConfig(use_words=False))
    learner.observe(0, 0, int(learner.world.next_state[0, 0]), button="correct")  # answers are readable
    g1, g2, state = _two_goals_and_a_state(learner.optimal)
    q = np.zeros(624)
    q[[g1, g2]] = 0.5
    separating = np.flatnonzero(learner.optimal[g1, state] ^ learner.optimal[g2, state])
    values = active.move_values(q, learner.posterior_, learner.world.next_state)[state]
    assert values[separating].min() > np.delete(values, separating).max()
    rng = np.random.default_rng(0)
    for _ in range(20):
        assert uncertainty(q, learner.optimal, state, rng, 0.0, belief=learner.posterior_) in separating


def test_once_confident_uncertainty_moves_towards_the_most_likely_goal():
    learner = Learner(LearnerConfig(action_selection="uncertainty", epsilon=0.0))
    q = np.full(624, 0.05 / 623)
    q[42] = 0.95
    rng = np.random.default_rng(1)
    for state in range(0, 624, 37):
        action = uncertainty(q, learner.optimal, state, rng, 0.0, belief=learner.posterior_)
        assert learner.optimal[42, state, action]


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE])
def test_the_information_of_an_answer_is_the_plain_mutual_information(frame):
    learner = Learner(LearnerConfig(frame=frame.name))
    rng = np.random.default_rng(2)
    M = len(frame.meanings)
    weights = rng.dirichlet(np.full(624, 0.3))
    reading = rng.dirichlet(np.ones(M), size=(624, M))
    information = active.questions(learner.optimal, frame, 0.1).information(weights, reading)
    table = frame.code_table(0.1)
    entropy = lambda p: -(p[p > 0] * np.log2(p[p > 0])).sum()
    for state, action in [(5, 1), (300, 2), (17, 3)]:
        after = int(learner.world.next_state[state, action])
        codes = frame.codes(learner.optimal, state, action, after)
        expected = np.stack([table[c] @ r for c, r in zip(codes, reading)])   # (K, M)
        plain = entropy(weights @ expected) - sum(w * entropy(p) for w, p in zip(weights, expected))
        got = information[state, action] if frame is FEEDBACK else information[after]
        assert got == pytest.approx(plain, abs=1e-6)


def test_swapping_the_meanings_of_the_same_words_gains_nothing():
    """Two hypotheses that read the same words with swapped meanings expect the same word."""
    learner = Learner()
    frame = FEEDBACK
    weights = np.zeros(624)
    weights[[100, 300]] = 0.5
    reading = np.broadcast_to(np.eye(2), (624, 2, 2)).copy()
    reading[300] = [[0, 1], [1, 0]]
    information = active.questions(learner.optimal, frame, 0.1).information(weights, reading)
    swapped = learner.optimal[100] != learner.optimal[300]
    assert swapped.any() and np.allclose(information[swapped], 0.0)


def test_with_every_answer_a_button_uncertainty_makes_no_random_move():
    """Buttons are read exactly, so the plan needs no random moves (docs/design.md); words being
    learnt keep epsilon's."""
    learner = Learner(LearnerConfig(use_words=False))
    state = 0
    for _ in range(3):
        after = int(learner.world.next_state[state, 1])
        learner.observe(state, 1, after, button="wrong")
        state = after
    q = learner.posterior()
    planned = [uncertainty(q, learner.optimal, state, np.random.default_rng(n), 0.0, belief=learner.posterior_)
               for n in range(30)]
    always = [uncertainty(q, learner.optimal, state, np.random.default_rng(n), 1.0, belief=learner.posterior_)
              for n in range(30)]
    assert always == planned
    words, _ = _session(LearnerConfig(action_selection="uncertainty"), 4)
    q = words.posterior()
    chosen = {uncertainty(q, words.optimal, 100, np.random.default_rng(n), 1.0, belief=words.posterior_)
              for n in range(30)}
    assert len(chosen) > 1   # random moves: not the one planned action


def test_the_plan_reads_the_belief_given_that_the_words_mean_something():
    """While "I can't tell yet" holds the mass, the full belief is near uniform; the answers can
    only be read against the tasks' scores with meaningful words. (The score's EM capped: with
    the restart, the default, the classes near the best converge and at 6 answers its scores
    here are flatter than the task prior, entropy 8.914 bits against 8.904.)"""
    learner, _ = _session(LearnerConfig(action_selection="uncertainty", em_restart=False), 6)
    tp = learner.posterior_
    assert learner.unknown_probability() > 0.5
    readable = active.readable_belief(learner.posterior(), tp)
    scores = tp.log_likelihood()
    expected = np.exp(scores - scores.max())
    assert readable == pytest.approx(expected / expected.sum())
    entropy = lambda p: -(p[p > 0] * np.log2(p[p > 0])).sum()
    assert entropy(readable) < entropy(learner.posterior()) - 0.1   # it tells the tasks apart more


def _session(config, steps, seed=7):
    """A teaching session as the server runs it: the robot's randomness seeded per step."""
    source = SyntheticSource(seed=seed)
    learner = Learner(config)
    frame = learner.frame
    rng = np.random.default_rng(seed)
    goal, state = 200, 500
    teacher = SimulatedTeacher(frame, learner.optimal[goal], assign_words(frame, source.words, 1, rng), source,
                               buttons=0.3)
    history = []
    for n in range(steps):
        action = learner.choose_action(state, np.random.default_rng([seed, n]))
        after = int(learner.world.next_state[state, action])
        answer = teacher.answer(state, action, after, rng)
        history.append((state, action, after, answer.signal, answer.button))
        learner.observe(*history[-1])
        state = after
    return learner, history


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_replaying_a_stored_session_chooses_the_same_actions(frame):
    config = LearnerConfig(frame=frame, action_selection="uncertainty")
    _, history = _session(config, 14)
    again = Learner(config)
    for n, (state, action, after, signal, button) in enumerate(history):
        assert again.choose_action(state, np.random.default_rng([7, n])) == action
        again.observe(state, action, after, signal, button)


def test_choosing_an_action_does_not_change_the_belief():
    config = LearnerConfig(action_selection="uncertainty")
    learner, history = _session(config, 10)
    quiet = Learner(config)
    for step in history:
        quiet.observe(*step)
    assert np.array_equal(learner.posterior(), quiet.posterior())


def test_uncertainty_is_a_strategy_and_unknown_names_are_refused():
    assert STRATEGIES["uncertainty"] is uncertainty and get_strategy("uncertainty") is uncertainty
    with pytest.raises(ValueError, match="unknown action selection 'curious'"):
        get_strategy("curious")


def _goal_at_the_start(selection, seed, iterations=150, config=None, each_step=None):
    """A truthful feedback teacher who wants the cubes left as they are (issue 21): the goal is
    the start state. Synthetic words, one a meaning; the run's Generator seeded by ``seed``."""
    from parlance.learner.simulation import RunConfig, run

    rng = np.random.default_rng(seed)
    start = int(rng.integers(624))
    config = RunConfig(config or LearnerConfig(action_selection=selection), iterations=iterations)
    return run(config, SyntheticSource(seed=0), rng, start=start, goal=start, each_step=each_step)


def _goal_at_the_start_steps(config, seed, steps):
    """(learner, goal, state) after ``steps`` answers of :func:`_goal_at_the_start`."""
    seen = []
    result = _goal_at_the_start(None, seed, steps, config, lambda learner, step: seen.append((learner, step)))
    learner, step = seen[-1]
    return learner, result.goal, step[2]


@pytest.mark.parametrize("selection, seed", [("egreedy", 11), ("uncertainty", 35)])
def test_a_goal_at_the_start_is_learnt_without_a_stall(selection, seed):
    """Without the stall guard these runs sit for 70 answers and more with the goal's q flat
    (ε-greedy: 0.64 from answer 78 on, against five rivals at 0.07; uncertainty: at most 0.56 in
    150 answers, 0.975 guarded. Uncertainty's seed 5 stalled at 0.82 until the score's EM restart
    became the default, with which it passes 0.9 unguarded)."""
    result = _goal_at_the_start(selection, seed)
    assert result.q_true.max() > 0.9
    unguarded = _goal_at_the_start(selection, seed, config=LearnerConfig(action_selection=selection,
                                                                         stall_guard=False))
    assert unguarded.q_true.max() < 0.9   # the guard, not a change elsewhere, made the difference
