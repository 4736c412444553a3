"""The word units' gate (LearnerConfig.units_gate): one Gaussian a meaning while the signals fall
in few word units, the units' score once they fall in more (several words a meaning)."""

from __future__ import annotations

import numpy as np
import pytest

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.frames import get_frame
from parlance.learner.posterior import TaskPosterior
from parlance.learner.teacher import SyntheticSource

from tests.learner.test_units import _history


def _fed(steps, optimal, frame="feedback", **options) -> list[TaskPosterior | np.ndarray]:
    tp = TaskPosterior(optimal, get_frame(frame), **options)
    beliefs = []
    for step in steps:
        tp.add_step(*step)
        beliefs.append(tp.posterior())
    return [tp, np.array(beliefs)]


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_one_word_a_meaning_keeps_the_gate_closed_and_the_belief_unchanged(frame):
    """Well-separated single words are as many units as meanings: the belief is the plug-in
    EM's, bit for bit, at every step."""
    optimal, _, steps = _history(SyntheticSource(separation=12.0, seed=0), frame, 80, seed=4)
    gated, with_gate = _fed(steps, optimal, frame, units_gate=2.0)
    _, without = _fed(steps, optimal, frame)
    assert 0 < gated._units.units.n_units <= 2 * len(get_frame(frame).meanings)
    assert not gated._units.open
    np.testing.assert_array_equal(with_gate, without)


def test_several_words_a_meaning_open_the_gate_and_the_units_score():
    """Six words a meaning are more than two units a meaning: the belief is then the units'."""
    optimal, goal, steps = _history(SyntheticSource(separation=12.0, seed=0), "feedback", 80, seed=4,
                                    per_meaning=6)
    gated, beliefs = _fed(steps, optimal, units_gate=2.0)
    assert gated._units.open and gated._units.units.n_units > 4
    _, plain = _fed(steps, optimal)
    assert not np.array_equal(beliefs[-1], plain[-1])
    sums, null_sum = gated._units.scores(gated.signals, gated._classes.log_z.view)
    np.testing.assert_array_equal(gated.log_likelihood(), (gated._classes.log_other + sums)[gated.class_of])


def test_a_gate_of_zero_units_is_the_units_score():
    """Open from the first signal, the gate's belief is the units score's, bit for bit (its
    plug-in EM still runs, for the queries that read fits)."""
    optimal, _, steps = _history(SyntheticSource(separation=12.0, seed=1), "feedback", 40, seed=2, per_meaning=3)
    _, gated = _fed(steps, optimal, units_gate=0.0)
    _, units = _fed(steps, optimal, score="units", em="none")
    np.testing.assert_array_equal(gated, units)


def test_identical_words_keep_the_gate_closed():
    optimal, _, steps = _history(SyntheticSource(separation=0.0, seed=1), "feedback", 60, seed=2)
    gated, with_gate = _fed(steps, optimal, units_gate=2.0)
    _, without = _fed(steps, optimal)
    assert gated._units.units.n_units == 1
    np.testing.assert_array_equal(with_gate, without)


def test_the_gated_belief_is_a_function_of_the_steps():
    """The units are updated on a schedule of the signal count: a learner rebuilt from the same
    steps believes the same at every step."""
    optimal, _, steps = _history(SyntheticSource(separation=12.0, seed=0), "feedback", 70, seed=6, per_meaning=3)
    config = LearnerConfig(units_gate=2.0)
    live = Learner(config)
    for step in steps:
        live.observe(*step)
    rebuilt = Learner(config)
    rebuilt.replay(steps)
    np.testing.assert_array_equal(live.posterior(), rebuilt.posterior())


@pytest.mark.parametrize("options", [dict(frame="auto"), dict(classifier="svm"), dict(learn_reliability=True)])
def test_the_gate_is_off_where_the_units_do_not_apply(options):
    """The frame inferred, the SVM and the learnt reliability keep their own score."""
    learner = Learner(LearnerConfig(units_gate=2.0, **options))
    assert learner.posterior_._units is None
