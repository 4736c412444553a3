"""docs/results/active/active_bounds.py: the ideal world-free questioner of docs/results/active/bounds.txt
counts right without noise and reads the learner's own likelihoods."""

from __future__ import annotations

import importlib.util
import math
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("active_bounds", ROOT / "docs" / "results" / "active" / "active_bounds.py")
bounds = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bounds)


def test_without_noise_halving_needs_between_floor_and_ceil_of_log2_624_answers_and_quartering_five():
    counts = bounds.run_noiseless(trials=60, seed=3)
    assert set(counts["binary"]) == {math.floor(math.log2(624)), math.ceil(math.log2(624))}  # 9 and 10
    assert set(counts["four-way"]) == {math.ceil(math.log(624, 4))}                        # 5


def test_the_learners_noise_makes_the_ideal_need_more_answers_than_without_noise():
    like = bounds.likelihoods()
    rng = np.random.default_rng(1)
    noisy = [bounds.answers_needed(like["buttons"], bounds.teacher_answers("buttons"), (0.5, 0.5), rng)
             for _ in range(30)]
    assert min(noisy) > math.ceil(math.log2(624))


def test_a_button_is_read_with_the_teachers_alpha_and_the_buttons_error_from_the_learner():
    from parlance.learner.agent import LearnerConfig

    config = LearnerConfig()
    wrong_looking = config.alpha * (1 - config.button_error) + (1 - config.alpha) * config.button_error
    like = bounds.likelihoods()["buttons"]          # rows: code (0: not optimal), columns: button
    np.testing.assert_allclose(like, [[wrong_looking, 1 - wrong_looking], [1 - wrong_looking, wrong_looking]])
    np.testing.assert_allclose(bounds.likelihoods()["guidance"].sum(axis=1), 1.0)


def test_the_split_gives_each_code_the_mass_nearest_its_share_most_likely_hypotheses_first():
    w = np.array([0.05, 0.4, 0.05, 0.2, 0.1, 0.2])
    codes = bounds.split(w, (0.4, 0.6), np.random.default_rng(0))
    assert codes.tolist() == [1, 0, 1, 1, 1, 1]
    codes = bounds.split(np.full(8, 1 / 8), (0.25, 0.25, 0.25, 0.25), np.random.default_rng(0))
    assert np.bincount(codes).tolist() == [2, 2, 2, 2]
