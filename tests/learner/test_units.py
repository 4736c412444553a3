"""The word-units score (learner/posterior/units.py): a meaning as a mixture of word units."""

from __future__ import annotations

import numpy as np
import pytest

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.frames import get_frame
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior
from parlance.learner.posterior.units import WordUnits, sequential_scores
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SimulatedTeacher, SyntheticSource, assign_words
from parlance.learner.world import default_world


def _history(source, frame_name: str, steps: int, seed: int, per_meaning: int = 1):
    """A truthful teacher's answers to random moves: (goal, [(s, a, s', signal, None)])."""
    world, rng = default_world(), np.random.default_rng(seed)
    optimal = optimal_actions(world)
    frame = get_frame(frame_name)
    goal = int(rng.integers(world.n_states))
    words = assign_words(frame, source.words, per_meaning, rng)
    teacher = SimulatedTeacher(frame, optimal[goal], words, source)
    state, out = int(rng.integers(world.n_states)), []
    for _ in range(steps):
        action = int(rng.integers(world.n_actions))
        nxt = int(world.next_state[state, action])
        out.append((state, action, nxt, teacher.answer(state, action, nxt, rng).signal, None))
        state = nxt
    return optimal, goal, out


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_words_that_all_sound_the_same_score_every_task_as_the_null(frame):
    """Identical words are one unit: no labelling predicts it better than "they mean nothing"."""
    optimal, _, steps = _history(SyntheticSource(separation=0.0, seed=1), frame, 60, seed=2)
    tp = TaskPosterior(optimal, get_frame(frame), score="units", em="none")
    for step in steps:
        tp.add_step(*step)
    assert tp._prequential.units.n_units == 1
    np.testing.assert_allclose(tp.log_likelihood(), tp.null_log_likelihood(), rtol=0, atol=1e-9)
    np.testing.assert_allclose(tp.posterior(), 1.0 / optimal.shape[0], rtol=1e-9)
    assert tp.null_probability() == pytest.approx(0.5)


@pytest.mark.parametrize("frame, per_meaning", [("feedback", 1), ("feedback", 3), ("guidance", 1)])
def test_a_clean_history_ranks_the_taught_task_first(frame, per_meaning):
    """Well-separated words in closed loop: the units are the words, and the taught task wins."""
    config = RunConfig(LearnerConfig(frame=frame, score="units"), iterations=100,
                       words_per_meaning=per_meaning)
    seen = []
    result = run(config, SyntheticSource(separation=12.0, seed=0), np.random.default_rng(5),
                 each_step=lambda learner, step: seen.append(learner))
    assert result.best_goal == result.goal and result.final_confidence > 0.9
    assert seen[-1].posterior_._prequential.units.n_units >= per_meaning * len(get_frame(frame).meanings)


def test_the_score_is_a_dirichlet_multinomial_evidence():
    """Hard units and a hard labelling: the prequential sum is the Dirichlet-multinomial's
    closed-form evidence of each meaning's unit counts, over the null's pooled one."""
    from scipy.special import gammaln

    units = np.array([0, 1, 0, 0, 2, 1, 1, 0, 2, 2])
    meanings = np.array([0, 1, 0, 0, 1, 1, 1, 0, 1, 1])
    U, a = 3, 0.1
    L = np.eye(U)[units] * 1.7                 # p(n | u) / p(n): one unit each, any scale
    with np.errstate(divide="ignore"):
        log_z = np.log(np.eye(2)[meanings].T[None])   # (1, M, n)
    got = sequential_scores(L, log_z, a)[0]

    def dm(counts):
        return gammaln(U * a) - gammaln(U * a + counts.sum()) + (gammaln(counts + a) - gammaln(a)).sum()
    want = sum(dm(np.bincount(units[meanings == j], minlength=U)) for j in (0, 1)) + len(units) * np.log(1.7)
    assert got == pytest.approx(want, abs=1e-10)


def test_units_are_found_without_labels():
    source = SyntheticSource(separation=16.0, seed=4)
    rng = np.random.default_rng(0)
    words = rng.choice(len(source.words), 5, replace=False)
    labels = rng.integers(5, size=100)
    X = np.stack([source.draw(source.words[words[k]], rng) for k in labels])
    units = WordUnits()
    for n in range(1, len(X) + 1):
        units.update(X[:n])
    assert units.n_units == 5
    own = units.likelihoods().argmax(axis=1)
    assert all(len(set(own[labels == k])) == 1 for k in range(5))


def test_the_option_and_its_limits():
    assert LearnerConfig(score="units").em == "none"
    assert LearnerConfig(score="units", frame="auto").em == "none"
    optimal = optimal_actions(default_world())
    with pytest.raises(ValueError, match="does not adapt a reused model"):
        TaskPosterior(optimal, get_frame("feedback"), score="units", em="none",
                      fixed=(np.zeros((2, 3)), np.full((2, 2), 0.5)))
    with pytest.raises(ValueError, match="em='none'"):
        TaskPosterior(optimal, get_frame("feedback"), score="units", em="full")


def test_the_frames_share_one_set_of_units_and_one_null():
    source = SyntheticSource(separation=12.0, seed=0)
    result_steps = []
    config = RunConfig(LearnerConfig(frame="auto", score="units"), iterations=60, teacher_frame="guidance")
    result = run(config, source, np.random.default_rng(3), each_step=lambda l, s: result_steps.append(l))
    learner: Learner = result_steps[-1]
    a, b = learner.frames.by_frame.values()
    assert a._prequential.units is b._prequential.units
    # one null on one scale: the units' null is one number; the frames' z differ by rounding
    np.testing.assert_allclose(a.null_log_likelihood(), b.null_log_likelihood(), rtol=0, atol=1e-9)
    assert result.q_frames["guidance"][-1] > 0.99
