"""Focused EM for SVM and logistic regression (``discriminative_focus``, learner.posterior.refresh)."""

import numpy as np
import pytest

from parlance.learner.frames import FEEDBACK
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior, refresh_point
from parlance.learner.world import default_world


@pytest.fixture(scope="module")
def optimal():
    return optimal_actions(default_world())


@pytest.fixture(scope="module")
def history():
    """A 110-step feedback session (the bench's): a refresh at 100, focused steps after it."""
    from parlance.learner.bench import teaching_history

    return teaching_history(110, seed=3)[0]


def _posterior(optimal, classifier, focus, steps):
    tp = TaskPosterior(optimal, FEEDBACK, classifier=classifier, start="unambiguous",
                       discriminative_focus=focus)
    for step in steps:
        tp.add_step(*step)
    return tp


@pytest.mark.parametrize("classifier", ["svm", "logreg"])
def test_the_kept_models_score_the_refresh_s_signals_as_its_em_did(optimal, history, classifier):
    """A refresh keeps each class's final model: on the signals it was fitted on it gives full
    EM's score of the class (a kept model that is not the class's final fit fails)."""
    from parlance.learner.engines import discriminative

    tp = _posterior(optimal, classifier, False, history[:50])
    plugin, X, log_z = tp._plugin, tp.signals, tp._classes.log_z.view
    scores, _, _, kept = discriminative.em_scores(plugin.new_model(), X, None, log_z, np.empty(log_z.shape),
                                                  em="full", tol=tp.tol, max_iter=tp.max_iter, keep=True)
    again, meanings = kept.window_scores(X, log_z)
    # the SVM to the bit; batched Newton steps give the same bits only for the same batch
    np.testing.assert_allclose(again, scores, rtol=0 if classifier == "svm" else 1e-9, atol=0)
    assert len(np.unique(kept.index)) < len(kept.index)  # classes with the same labels share a model
    np.testing.assert_allclose(meanings().sum(axis=1), 1.0)


@pytest.mark.parametrize("classifier", ["svm", "logreg"])
def test_focused_fits_give_full_em_s_belief_at_a_refresh_and_near_it_after(optimal, history, classifier):
    """At a refresh (100 signals) every class runs full EM: the scores are those without focus,
    to the bit. Ten signals later the classes far below keep their refresh's models (fewer fits,
    other scores) and the belief is full EM's but for what those classes hold."""
    assert refresh_point(100) == 100 and refresh_point(110) == 100
    focused = _posterior(optimal, classifier, True, history[:100])
    plain = _posterior(optimal, classifier, False, history[:100])
    assert np.array_equal(focused.log_likelihood(), plain.log_likelihood())
    for step in history[100:]:
        focused.add_step(*step)
        plain.add_step(*step)
    ll_focused, ll_plain = focused.log_likelihood(), plain.log_likelihood()
    assert not np.array_equal(ll_focused, ll_plain)          # the focus did something
    assert focused.discriminative_fits_ < plain.discriminative_fits_
    np.testing.assert_allclose(focused.posterior(), plain.posterior(), rtol=0, atol=2e-5)  # svm: 5e-6
    assert focused.null_probability() == pytest.approx(plain.null_probability(), abs=1e-9)


def test_focused_fits_belief_is_a_function_of_the_steps_alone(optimal, history):
    """A replay (every step added, scored once) gives the belief of the session scored at every
    step since the refresh: the refreshes happen at fixed step counts, not when someone asked."""
    live = _posterior(optimal, "svm", True, history[:98])
    live.posterior()
    for step in history[98:]:
        live.add_step(*step)
        live.posterior()
    replay = _posterior(optimal, "svm", True, history)
    np.testing.assert_array_equal(replay.log_likelihood(), live.log_likelihood())
    np.testing.assert_array_equal(replay.posterior(), live.posterior())


@pytest.mark.xfail(strict=True, reason="focused fits' known cost (docs/design.md, 'Discriminative models'): "
                   "a kept model scores the later signals out of sample, so between refreshes the belief "
                   "can stray from full EM's: the bench's feedback history, seed 1, SVM, 99 steps (refresh at 75): "
                   "the task full EM gives q = 0.13 (its best) holds 1e-20: a competitor risen since is hidden")
def test_between_refreshes_focused_fits_keep_full_em_s_belief_within_a_hundredth(optimal):
    from parlance.learner.bench import teaching_history

    steps = teaching_history(99, seed=1)[0]
    assert refresh_point(99) == 75
    focused = _posterior(optimal, "svm", True, steps)
    plain = _posterior(optimal, "svm", False, steps)
    assert np.abs(focused.posterior() - plain.posterior()).max() <= 0.01
