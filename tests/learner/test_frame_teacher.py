"""Simulated teachers whose frame the learner is not told (learner/frame_teacher.py)."""

import numpy as np
import pytest

from parlance.learner.agent import LearnerConfig
from parlance.learner.frames import FEEDBACK
from parlance.learner.frame_teacher import ScheduledTeacher, parse_schedule, vocabulary_frame
from parlance.learner.planning import optimal_actions
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SyntheticSource, assign_words
from parlance.learner.world import default_world


def test_a_schedule_names_each_frame_and_how_long_it_lasts():
    assert parse_schedule("guidance") == (("guidance", None),)
    assert parse_schedule("feedback:40,guidance") == (("feedback", 40), ("guidance", None))
    for bad in ("feedback:40", "feedback,guidance", "feedback:0,guidance", "frames", "guidance:5,guidance"):
        with pytest.raises(ValueError):
            parse_schedule(bad)


def test_a_switching_teacher_answers_in_each_frame_in_turn_with_its_own_words():
    schedule = parse_schedule("feedback:3,guidance")
    source = SyntheticSource(seed=0)
    rng = np.random.default_rng(0)
    words = assign_words(vocabulary_frame(schedule), source.words, 1, rng)
    assert len({w for ws in words.values() for w in ws}) == 6  # distinct across frames
    teacher = ScheduledTeacher(schedule, optimal_actions(default_world())[7], words, source)
    frames = [teacher.frame_at(t).name for t in range(5)]
    assert frames == ["feedback"] * 3 + ["guidance"] * 2
    spoken = [teacher.answer(0, 1, int(default_world().next_state[0, 1]), rng).word for _ in range(5)]
    assert set(spoken[:3]) <= set(words["correct"] + words["wrong"])
    assert set(spoken[3:]) <= {w for m in ("left", "right", "grasp", "release") for w in words[m]}


def test_the_inferred_frame_needs_the_teacher_s_frame():
    with pytest.raises(ValueError, match="teacher's frame must be given"):
        run(RunConfig(LearnerConfig(frame="auto"), iterations=2), SyntheticSource(), np.random.default_rng(0))


def test_a_one_frame_teacher_draws_the_words_a_known_frame_run_always_drew():
    """So that known and inferred frame compare on the same words, and the results in
    docs/results stay reproducible; naming the learner's own frame changes nothing."""
    source = SyntheticSource(seed=0)
    a = run(RunConfig(LearnerConfig(), iterations=15), source, np.random.default_rng(2))
    b = run(RunConfig(LearnerConfig(), iterations=15, teacher_frame="feedback"), source, np.random.default_rng(2))
    assert a.words == b.words and np.array_equal(a.actions, b.actions) and np.array_equal(a.q_true, b.q_true)
    rng = np.random.default_rng(2)
    assert (a.start, a.goal) == (int(rng.integers(624)), int(rng.integers(624)))  # drawn first
    assert a.words == assign_words(FEEDBACK, source.words, 1, rng)
