import numpy as np
import pytest

from parlance.learner.frames import FEEDBACK, GUIDANCE, get_frame, known_signal_likelihood
from parlance.learner.planning import optimal_actions


def test_feedback_meanings_follow_optimality():
    table = FEEDBACK.code_table(0.1)
    assert np.allclose(table[1], [0.9, 0.1])  # optimal action: "correct" with 1 - alpha
    assert np.allclose(table[0], [0.1, 0.9])


def test_guidance_shares_one_minus_alpha_over_the_optimal_actions():
    table = GUIDANCE.code_table(0.1)
    code = 0b0101  # left and grasp optimal
    assert np.allclose(table[code], [0.45, 0.05, 0.45, 0.05])
    assert np.allclose(table[1:15].sum(axis=1), 1)


def test_alpha_zero_makes_meanings_certain():
    assert np.allclose(FEEDBACK.code_table(0.0)[1], [1, 0])


def test_guidance_refers_to_the_state_after_the_action():
    optimal = optimal_actions()
    codes = GUIDANCE.codes(optimal, 10, 1, 200)
    expected = optimal[:, 200, :] @ (1 << np.arange(4))
    assert np.array_equal(codes, expected)


def test_a_button_is_a_known_noisy_signal():
    assert np.allclose(known_signal_likelihood(GUIDANCE, 2, 0.3), [0.1, 0.1, 0.7, 0.1])


def test_unknown_frames_and_meanings_are_refused():
    with pytest.raises(ValueError, match="unknown frame"):
        get_frame("gestures")
    with pytest.raises(ValueError, match="not a meaning"):
        FEEDBACK.meaning_index("left")
