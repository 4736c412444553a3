"""The score's EM also restarted from the signals' own groups (``LearnerConfig.em_restart``,
learner/posterior/batch.py PluginEM._restarted): it only raises a class's score, it is a
function of the steps, and words that all sound the same still tell no task."""

import numpy as np
import pytest

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.posterior import batch
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SimulatedTeacher, SyntheticSource, assign_words


def _steps(mistakes: float, n: int, seed: int, separation: float = 3.0):
    """A session of random moves answered by a simulated teacher (feedback), as stored steps."""
    rng = np.random.default_rng(seed)
    learner = Learner()
    source = SyntheticSource(separation=separation, seed=seed)
    goal, state = int(rng.integers(624)), int(rng.integers(624))
    teacher = SimulatedTeacher(learner.frame, learner.optimal[goal], assign_words(
        learner.frame, source.words, 1, rng), source, mistakes=mistakes)
    steps = []
    for _ in range(n):
        action = int(rng.integers(4))
        nxt = int(learner.world.next_state[state, action])
        answer = teacher.answer(state, action, nxt, rng)
        steps.append((state, action, nxt, answer.signal, answer.button))
        state = nxt
    return steps


def test_the_restart_only_raises_scores_and_keeps_its_fits_meanings():
    """Step by step on the same answers (20 % mistakes): every class's score is the default's
    or, where EM from the groups reached higher, that fit's evidence; the meanings the report
    and the weights read are that fit's for those classes."""
    steps = _steps(0.2, 90, seed=4)
    plain, restarted = Learner(LearnerConfig(em_restart=False)), Learner(LearnerConfig(em_restart=True))
    raised = 0
    for step in steps:
        plain.observe(*step)
        restarted.observe(*step)
        a, b = plain.posterior_, restarted.posterior_
        la, lb = a.log_likelihood(), b.log_likelihood()
        assert (lb >= la).all()
        em_a, em_b = a._scores()[3], b._scores()[3]
        up = np.flatnonzero(em_b.scores > em_a.scores)
        raised += len(up)
        if len(up):
            assert isinstance(em_b.deferred, batch.Restarted)
            rows, _ = em_b.meanings_of(up)
            np.testing.assert_array_equal(rows, em_b.meanings[up])
            np.testing.assert_array_equal(em_b.weights[up], em_b.meanings[up])
            same = np.flatnonzero(em_b.scores == em_a.scores)
            np.testing.assert_array_equal(em_b.meanings[same], em_a.meanings[same])
    assert raised > 0


def test_the_restarted_score_is_a_function_of_the_steps():
    """A learner rebuilt from the steps (scored only at the last ones) believes what the one
    scored at every step believes, bit for bit; asking again changes nothing."""
    steps = _steps(0.2, 80, seed=1)
    live = Learner(LearnerConfig(em_restart=True))
    for step in steps:
        live.observe(*step)
        live.posterior()
    rebuilt = Learner(LearnerConfig(em_restart=True))
    rebuilt.replay(steps)
    np.testing.assert_array_equal(live.posterior(), rebuilt.posterior())
    first = rebuilt.posterior_.log_likelihood().copy()
    rebuilt.reliability(), rebuilt.mistake_probabilities()
    np.testing.assert_array_equal(rebuilt.posterior_.log_likelihood(), first)


def test_without_the_option_no_class_is_restarted(monkeypatch):
    """Off, the restart's EM is never called (the scores are the capped EM's, bit for bit)."""
    calls = []
    converged = batch.PluginEM._converged
    monkeypatch.setattr(batch.PluginEM, "_converged", lambda self, *a, **k: calls.append(1) or converged(self, *a, **k))
    learner = Learner(LearnerConfig(em_restart=False))
    for step in _steps(0.2, 30, seed=2):
        learner.observe(*step)
    assert not calls
    learner = Learner(LearnerConfig(em_restart=True))
    for step in _steps(0.2, 30, seed=2):
        learner.observe(*step)
    assert calls


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_words_that_all_sound_the_same_never_make_the_restarted_score_confident(frame):
    """The groups split any signals, noise too: the null must still keep the mass."""
    same = SyntheticSource(separation=0.0, seed=1)
    for seed in range(2):
        result = run(RunConfig(LearnerConfig(frame=frame, em_restart=True), iterations=120), same,
                     np.random.default_rng(seed))
        assert result.q_top.max() < 0.9
        assert result.q_unknown[-1] > 0.5


def test_simulate_takes_em_restart(tmp_path):
    import argparse
    import json

    from parlance.learner import cli

    parser = argparse.ArgumentParser(prog="parlance")
    sub = parser.add_subparsers(dest="command", required=True)
    cli.register(sub, sub.add_parser("bench").add_subparsers())
    for extra, expected in (([], True), (["--no-em-restart"], False), (["--em-restart"], True)):
        out = tmp_path / "run.json"
        args = parser.parse_args(["simulate", "--synthetic", "6", "--runs", "1", "--iterations", "3",
                                  "--jobs", "1", "--json", str(out), *extra])
        assert args.func(args) == 0
        assert json.loads(out.read_text())["config"]["learner"]["em_restart"] is expected


def test_heard_mistakes_is_the_share_of_signals_heard_against_z():
    """Two meanings, z favouring meaning 0 at every signal but the last; the fit hears three of
    the first nine as meaning 1 (mistakes) and the last as meaning 1 (z's own)."""
    log_z = np.log(np.array([[0.9] * 9 + [0.1], [0.1] * 9 + [0.9]]))
    weights = np.zeros((2, 10))
    weights[0, :6] = weights[1, 6:] = 1.0
    assert batch.heard_mistakes(weights, log_z) == pytest.approx(0.3)
    assert batch.heard_mistakes(np.vstack([weights[1], weights[0]]), log_z) == pytest.approx(0.7)


@pytest.mark.parametrize("gate, knobs", [(1.1, {"SCORE_GROUPS": False}), (0.0, {})])
def test_the_groups_gate_shut_is_going_on_alone_and_open_is_both(monkeypatch, gate, knobs):
    """SCORE_GROUPS_GATE: a share no fit can hear is the restart without the groups start; a
    gate of 0 is the restart as it is without one (the same beliefs, bit for bit)."""
    steps = _steps(0.2, 70, seed=3)

    def believed(**set_):
        for k, v in set_.items():
            monkeypatch.setattr(batch, k, v)
        learner = Learner(LearnerConfig(em_restart=True))
        out = []
        for step in steps:
            learner.observe(*step)
            out.append(learner.posterior().copy())
        return np.array(out)

    gated = believed(SCORE_GROUPS_GATE=gate)
    reference = believed(SCORE_GROUPS_GATE=None, **knobs)
    np.testing.assert_array_equal(gated, reference)
    if gate > 1:   # and the groups start does change something on these steps
        assert not np.array_equal(believed(SCORE_GROUPS_GATE=None, SCORE_GROUPS=True), reference)
