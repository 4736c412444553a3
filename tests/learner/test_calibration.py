"""learner/calibration.py on constructed belief trajectories whose figures are known."""

import numpy as np
import pytest

from parlance.learner import calibration

AFTER = calibration.AFTER


def trajectory(*segments):
    """One run: the first AFTER steps unconfident and wrong (never counted), then segments of
    (steps, q_top, right)."""
    q, ok = [0.95] * AFTER, [False] * AFTER  # confidently wrong, but before answer 10
    for steps, value, right in segments:
        q += [value] * steps
        ok += [right] * steps
    return np.array(q), np.array(ok)


def runs(*trajectories):
    """(runs, steps) arrays; shorter runs padded with unconfident steps (q 0.3, wrong)."""
    width = max(len(q) for q, _ in trajectories)
    pad = lambda a, value: np.concatenate([a, np.full(width - len(a), value)])
    return (np.array([pad(q, 0.3) for q, _ in trajectories]),
            np.array([pad(ok, False) for _, ok in trajectories], dtype=bool))


def test_precision_counts_only_confident_steps_after_answer_10():
    q, ok = runs(trajectory((5, 0.5, False), (10, 0.95, True), (5, 0.99, False)),
                 trajectory((20, 0.9, True)))          # q = 0.9 counts as confident
    value, steps = calibration.precision(q, ok)
    assert steps == 35 and value == pytest.approx(30 / 35)


def test_no_confident_step_gives_no_precision():
    q, ok = runs(trajectory((20, 0.5, True)))
    value, steps = calibration.precision(q, ok)
    assert steps == 0 and np.isnan(value)
    assert calibration.summary(q, ok)["precision"] is None


def test_a_flip_is_confident_on_the_taught_task_then_on_another():
    right_then_wrong = trajectory((5, 0.95, True), (3, 0.5, True), (4, 0.97, False))
    wrong_then_right = trajectory((4, 0.97, False), (5, 0.95, True))
    right_then_unsure = trajectory((5, 0.95, True), (5, 0.6, False))
    q, ok = runs(right_then_wrong, wrong_then_right, right_then_unsure)
    assert calibration.flips(q, ok).tolist() == [True, False, False]
    assert calibration.confidently_wrong(q, ok).tolist() == [True, True, False]
    s = calibration.summary(q, ok)
    assert (s["flips"], s["confidently_wrong_runs"], s["runs"]) == (1, 2, 3)
    assert s["confident_steps"] == 5 + 4 + 4 + 5 + 5


def test_reliability_bins_q_and_counts_how_often_the_top_task_was_right():
    q, ok = runs(trajectory((4, 0.05, False), (2, 0.95, True), (2, 0.95, False), (3, 1.0, True), (1, 0.9, True)))
    table = calibration.reliability(q, ok)
    assert table["steps"].sum() == 12 and table["steps"][0] == 4
    last, before = len(calibration.EDGES) - 2, len(calibration.EDGES) - 3   # [0.99, 1], [0.9, 0.99)
    assert table["steps"][last] == 3 and table["right"][last] == 1.0
    assert table["steps"][before] == 5 and table["right"][before] == pytest.approx(3 / 5)
    assert table["mean_q"][before] == pytest.approx((4 * 0.95 + 0.9) / 5)
    assert np.isnan(table["right"][5])              # an empty bin


def test_runs_no_longer_than_10_answers_have_nothing_to_count():
    q, ok = np.full((2, AFTER), 0.95), np.zeros((2, AFTER), dtype=bool)
    s = calibration.summary(q, ok)
    assert (s["precision"], s["confident_steps"], s["flips"], s["confidently_wrong_runs"]) == (None, 0, 0, 0)


def test_shapes_must_agree():
    with pytest.raises(ValueError, match="same shape"):
        calibration.precision(np.zeros((2, 20)), np.zeros((2, 19), dtype=bool))


def test_bootstrap_resamples_runs_and_brackets_the_estimate():
    good = trajectory((20, 0.95, True))
    bad = trajectory((10, 0.95, True), (10, 0.95, False))
    q, ok = runs(*([good] * 8 + [bad] * 2))
    statistic = lambda a, b: calibration.precision(a, b)[0]
    low, high = calibration.bootstrap(statistic, q, ok, np.random.default_rng(0), resamples=500)
    assert low < statistic(q, ok) < high <= 1.0
    same = runs(*([good] * 5))
    assert calibration.bootstrap(statistic, *same, np.random.default_rng(0), resamples=50) == (1.0, 1.0)
