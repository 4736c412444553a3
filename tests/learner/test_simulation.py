"""Learning outcomes of whole simulated teaching sessions (seeded, synthetic words)."""

import numpy as np
import pytest

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.simulation import RunConfig, first_above, run, simulate_runs, summarise
from parlance.learner.teacher import SyntheticSource

SEPARATED = SyntheticSource(separation=6.0, seed=0)


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
@pytest.mark.parametrize("em", ["full", "none"])
def test_well_separated_words_teach_the_task_within_150_iterations(frame, em):
    result = run(RunConfig(LearnerConfig(frame=frame, em=em), iterations=150), SEPARATED,
                 np.random.default_rng(3))
    assert result.q_true.max() > 0.9
    assert first_above(result.q_true, 0.9) <= 150
    assert result.best_goal == result.goal


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
@pytest.mark.parametrize("em", ["full", "none"])
def test_words_that_all_sound_the_same_never_make_the_robot_confident(frame, em):
    """With one sound for every meaning nothing can be learnt: the null hypothesis ("the
    signals carry no meaning") keeps the mass, so no task, right or wrong, passes 0.9 at any
    step. Without the null, full EM relabelled the noise to fit it and ended above 0.9 on a
    wrong task in 2 of 6 seeded runs (docs/design.md)."""
    same = SyntheticSource(separation=0.0, seed=1)  # every word sounds the same
    for seed in range(2):
        result = run(RunConfig(LearnerConfig(frame=frame, em=em), iterations=120), same,
                     np.random.default_rng(seed))
        assert result.q_top.max() < 0.9      # no hypothesis is ever confidently chosen
        assert result.q_unknown[-1] > 0.5    # and the robot says it cannot tell yet


class ReplayedTakes:
    """A few fixed recordings of one sound, replayed at random whatever the meaning: how the
    simulator's speech database (12 takes a word) serves a teacher who says one word."""

    def __init__(self, takes: int, seed: int = 0):
        self.takes = np.random.default_rng(seed).normal(size=(takes, 20))
        self.words = SyntheticSource().words

    def draw(self, word, rng):
        return self.takes[rng.integers(len(self.takes))].copy()


def test_one_sound_in_ever_new_takes_never_makes_the_robot_confident():
    result = run(RunConfig(LearnerConfig(frame="guidance"), iterations=100), ReplayedTakes(1000),
                 np.random.default_rng(0))
    assert result.q_top[10:].max() < 0.1 and result.q_unknown[-1] > 0.9


@pytest.mark.xfail(strict=True, reason="issue 11: the null is one Gaussian for fresh signals; 12 takes "
                   "replayed about 8 times each are fitted as 12 point masses, and a labelling of them "
                   "beats it (with the shipped database's one word for both meanings: 20 of 20 guidance "
                   "runs, 15 of 20 feedback; with 150 distinct takes 0 of 20: docs/design.md). This "
                   "fixture, seeds 0-19, guidance and feedback: 20 and 18 of 20 before stop 32; with "
                   "the units' gate and the score's restart (the defaults) 12 and 6 (the replays are "
                   "units: docs/results/calibration/gate/replayed.txt). Seed 1 is one of the 12")
def test_one_sound_replayed_from_12_takes_never_makes_the_robot_confident():
    result = run(RunConfig(LearnerConfig(frame="guidance"), iterations=100), ReplayedTakes(12),
                 np.random.default_rng(1))
    assert result.q_top[10:].max() < 0.9


def test_known_buttons_alone_learn_the_task():
    config = RunConfig(LearnerConfig(use_words=False), iterations=120, buttons=1.0)
    result = run(config, SEPARATED, np.random.default_rng(4))
    assert result.best_goal == result.goal and result.final_confidence > 0.9
    assert result.model is None  # no word was spoken, so there is nothing to reuse


def test_a_frozen_reused_model_learns_a_second_task_faster():
    first = run(RunConfig(LearnerConfig(), iterations=120), SEPARATED, np.random.default_rng(5))
    assert first.best_goal == first.goal
    second = run(RunConfig(LearnerConfig(), iterations=120), SEPARATED, np.random.default_rng(6),
                 words=first.words, reused=first.model)
    assert second.best_goal == second.goal
    assert first_above(second.q_true, 0.9) < first_above(first.q_true, 0.9)


def test_an_adapted_reused_model_also_learns_the_second_task():
    first = run(RunConfig(LearnerConfig(em="none"), iterations=100), SEPARATED, np.random.default_rng(5))
    config = RunConfig(LearnerConfig(em="none", adapt_reused=True), iterations=60)
    second = run(config, SEPARATED, np.random.default_rng(6), words=first.words, reused=first.model)
    assert second.best_goal == second.goal and second.final_confidence > 0.9


def test_runs_are_reproducible_and_summarised():
    config = RunConfig(LearnerConfig(em="none"), iterations=30)
    a = simulate_runs(config, SEPARATED, runs=2, seed=11, jobs=1)
    b = simulate_runs(config, SEPARATED, runs=2, seed=11, jobs=1)
    assert all(np.array_equal(x.q_true, y.q_true) for x, y in zip(a, b))
    assert a[0].goal != a[1].goal or a[0].start != a[1].start
    summary = summarise(a)
    assert set(summary["first_above"]) == {"0.5", "0.9"} and 30 in summary["q_at"]


def test_a_reused_model_must_come_from_the_same_frame():
    first = run(RunConfig(LearnerConfig(em="none"), iterations=10), SEPARATED, np.random.default_rng(1))
    with pytest.raises(ValueError, match="frame"):
        Learner(LearnerConfig(frame="guidance"), reused=first.model)


def test_simulate_can_put_the_goal_at_a_distance_from_the_start(tmp_path):
    """`parlance simulate --goal-distance D`: 0 is the start itself (issue 21)."""
    import argparse
    import json

    from parlance.learner import cli
    from parlance.learner.planning import distances_from

    parser = argparse.ArgumentParser(prog="parlance")
    sub = parser.add_subparsers(dest="command", required=True)
    cli.register(sub, sub.add_parser("bench").add_subparsers())
    for d in (0, 2):
        out = tmp_path / f"d{d}.json"
        args = parser.parse_args(["simulate", "--synthetic", "6", "--runs", "3", "--iterations", "2", "--jobs", "1",
                                  "--goal-distance", str(d), "--action-selection", "separate",
                                  "--no-stall-guard", "--json", str(out)])
        assert args.func(args) == 0
        saved = json.loads(out.read_text())
        world = Learner().world
        assert [int(distances_from(world, s)[g]) for s, g in zip(saved["starts"], saved["goals"])] == [d] * 3
        assert saved["config"]["goal_distance"] == d and saved["config"]["learner"]["stall_guard"] is False
    with pytest.raises(SystemExit):
        parser.parse_args(["simulate", "--goal-distance", "x"])


def test_simulate_takes_the_null_prior_and_refuses_one_outside_0_1(tmp_path, capsys):
    """`parlance simulate --null-prior P`; left out, the frame's own (½ known, FRAME_NULL_PRIOR inferred)."""
    import argparse
    import json

    from parlance.learner import cli
    from parlance.learner.agent import FRAME_NULL_PRIOR

    parser = argparse.ArgumentParser(prog="parlance")
    sub = parser.add_subparsers(dest="command", required=True)
    cli.register(sub, sub.add_parser("bench").add_subparsers())
    base = ["simulate", "--synthetic", "0", "--runs", "1", "--iterations", "3", "--jobs", "1",
            "--frame", "auto", "--teacher-frame", "guidance"]
    for extra, expected in (([], FRAME_NULL_PRIOR), (["--null-prior", "0.7"], 0.7)):
        out = tmp_path / "run.json"
        args = parser.parse_args(base + extra + ["--json", str(out)])
        assert args.func(args) == 0
        assert json.loads(out.read_text())["config"]["learner"]["null_prior"] == expected
    args = parser.parse_args(base + ["--null-prior", "1.5"])
    assert args.func(args) == 2
    assert "null_prior must be in (0, 1)" in capsys.readouterr().err
