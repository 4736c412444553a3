"""The vectorised engine must give the plain reference's q, to 1e-6, on random data."""

import numpy as np
import pytest

from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior
from parlance.learner.reference import ReferencePosterior


@pytest.fixture(scope="module")
def optimal():
    return optimal_actions()


def _random_steps(rng, frame, n, p_signal=0.8, p_button=0.25):
    from parlance.learner.world import default_world

    world = default_world()
    s, steps = int(rng.integers(624)), []
    for i in range(n):
        a = int(rng.integers(4))
        s2 = int(world.next_state[s, a])
        signal = rng.normal(size=20) + 2.5 * (i % 2) if rng.random() < p_signal else None
        button = int(rng.integers(len(frame.meanings))) if signal is None or rng.random() < p_button else None
        steps.append((s, a, s2, signal, button))
        s = s2
    return steps


def _q(ll):
    q = np.exp(ll - ll.max())
    return q / q.sum()


def _assert_same_scores(fast, ref):
    """Both give the same log L of every task and of the null, up to the shared constant (in log
    space: the null's mass makes q of the tasks too small to compare early on)."""
    ll, ref_ll = fast.log_likelihood(), ref.log_likelihood()
    top = ll[np.isfinite(ll)].max()
    ref_top = ref_ll[np.isfinite(ref_ll)].max()
    np.testing.assert_allclose(ll - top, ref_ll - ref_top, rtol=1e-9, atol=1e-5)
    if fast.null:
        np.testing.assert_allclose(fast.null_log_likelihood() - top, ref.null_log_likelihood() - ref_top,
                                   rtol=1e-9, atol=1e-5)
    np.testing.assert_allclose(fast.posterior(), ref.posterior(), atol=1e-7)


CASES = [
    (FEEDBACK, dict(em="none")),
    (FEEDBACK, dict(em="full", warm_start=False)),
    (FEEDBACK, dict(em="none", score="prequential")),
    (FEEDBACK, dict(em="full", alpha=0.0, warm_start=False)),
    (FEEDBACK, dict(em="none", model_params={"tied": False})),
    (FEEDBACK, dict(em="full", warm_start=False, model_params={"tied": False})),
    (GUIDANCE, dict(em="none")),
    (GUIDANCE, dict(em="full", warm_start=False)),
    (GUIDANCE, dict(em="none", score="prequential")),
    (GUIDANCE, dict(em="full", warm_start=False, model_params={"tied": False})),
    (GUIDANCE, dict(em="full", start="unambiguous")),
    (GUIDANCE, dict(em="full", start="unambiguous", model_params={"tied": False})),
    (FEEDBACK, dict(em="full", null=False)),
]


@pytest.mark.parametrize("frame,options", CASES, ids=[f"{f.name}-{o}" for f, o in CASES])
def test_fast_path_gives_the_reference_q_after_every_few_steps(optimal, frame, options):
    rng = np.random.default_rng(7)
    fast = TaskPosterior(optimal, frame, **options)
    ref = ReferencePosterior(optimal, frame, **options)
    for i, step in enumerate(_random_steps(rng, frame, 14)):
        fast.add_step(*step)
        ref.add_step(*step)
        if i % 3 == 2 or i == 13:
            _assert_same_scores(fast, ref)


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE], ids=["feedback", "guidance"])
def test_warm_started_em_agrees_with_the_reference_up_to_near_ties(optimal, frame):
    """Each step, each hypothesis starts EM from the better of two points; where the two score
    within rounding of each other, the two implementations may pick differently, which moved
    one hypothesis's q by 2e-4 in this test's feedback history."""
    rng = np.random.default_rng(7)
    fast = TaskPosterior(optimal, frame, em="full", warm_start=True, null=False)
    ref = ReferencePosterior(optimal, frame, em="full", warm_start=True, null=False)
    for step in _random_steps(rng, frame, 14):
        fast.add_step(*step)
        ref.add_step(*step)
    q_ref = _q(ref.log_likelihood())
    np.testing.assert_allclose(fast.posterior(), q_ref, atol=1e-3)
    assert np.argmax(fast.posterior()) == np.argmax(q_ref)


@pytest.mark.parametrize("em", ["none", "full"])
def test_adapted_reuse_gives_plain_em_on_the_old_and_new_signals(optimal, em):
    """With ``fixed`` data (a reused session's labelled signals) every hypothesis's model is fitted
    on them too but scores only the new signals: Algorithm 1 with ``n_fixed``, hypothesis by
    hypothesis."""
    from parlance.learner.em import fit_em
    from parlance.learner.models import GaussianModel

    rng = np.random.default_rng(11)
    Xf = rng.normal(size=(8, 20)) + 2.5 * (np.arange(8) % 2)[:, None]
    Wf = np.eye(2)[np.arange(8) % 2] * 0.9 + 0.05
    fast = TaskPosterior(optimal, FEEDBACK, em=em, warm_start=False, fixed=(Xf, Wf), null=False)
    ref = ReferencePosterior(optimal, FEEDBACK, em=em, warm_start=False)
    steps = _random_steps(rng, FEEDBACK, 10, p_signal=1.0, p_button=0.0)
    for step in steps:
        fast.add_step(*step)
    ref.steps = steps
    X = np.stack([st[3] for st in steps])
    ll = np.array([fit_em(GaussianModel(), np.vstack([Xf, X]), np.vstack([Wf, ref._z(k)]), em=em,
                          n_fixed=len(Xf))[2] for k in range(624)])
    np.testing.assert_allclose(fast.posterior(), _q(ll), atol=1e-6)


def test_svm_fast_path_matches_the_reference(optimal):
    rng = np.random.default_rng(8)
    fast = TaskPosterior(optimal, FEEDBACK, classifier="svm", em="none")
    ref = ReferencePosterior(optimal, FEEDBACK, classifier="svm", em="none")
    for step in _random_steps(rng, FEEDBACK, 12, p_signal=1.0, p_button=0.0):
        fast.add_step(*step)
        ref.add_step(*step)
    _assert_same_scores(fast, ref)


def test_hypotheses_with_the_same_labels_share_a_class(optimal):
    rng = np.random.default_rng(9)
    fast = TaskPosterior(optimal, FEEDBACK)
    for step in _random_steps(rng, FEEDBACK, 5):
        fast.add_step(*step)
    assert 1 < fast.n_classes < 624
    ll = fast.log_likelihood()
    for c in range(fast.n_classes):
        members = fast.class_of == c
        assert np.ptp(ll[members]) == 0


def test_no_data_means_a_uniform_posterior_and_nothing_to_be_unsure_about(optimal):
    tp = TaskPosterior(optimal, FEEDBACK)
    assert np.allclose(tp.posterior(), 1 / 624) and tp.null_probability() == 0.0
    tp.add_step(0, 1, 1, np.zeros(20))
    assert tp.null_probability() == pytest.approx(0.5) and tp.posterior().sum() == pytest.approx(1.0)


def test_bad_options_and_signals_are_refused(optimal):
    with pytest.raises(ValueError, match="prequential"):
        TaskPosterior(optimal, FEEDBACK, em="full", score="prequential")
    with pytest.raises(ValueError, match="alpha"):
        TaskPosterior(optimal, FEEDBACK, alpha=0.7)
    tp = TaskPosterior(optimal, FEEDBACK)
    tp.add_step(0, 1, int(1), np.zeros(20))
    with pytest.raises(ValueError, match="20 values"):
        tp.add_step(1, 1, 1, np.zeros(3))
    assert tp.n_steps == 1


def _contradicting_buttons(tp):
    tp.add_step(0, 1, 1, None, 0)   # "correct" for moving right from state 0 ...
    tp.add_step(1, 0, 0, None, 1)   # ... "wrong" for moving back ...
    tp.add_step(0, 1, 1, None, 1)   # ... and now "wrong" for the first move again


@pytest.mark.parametrize("null", [True, False])
def test_an_answer_that_rules_out_every_task_is_refused_and_changes_nothing(optimal, null):
    """With alpha = 0 and button_error = 0 no answer may be wrong, so contradicting ones leave
    no task possible: such a step is refused with a message, and no NaN appears anywhere."""
    tp = TaskPosterior(optimal, FEEDBACK, alpha=0.0, button_error=0.0, null=null)
    tp.add_step(0, 1, 1, np.ones(20), 0)    # "correct" for moving right from state 0 ...
    tp.add_step(1, 0, 0, np.zeros(20), 1)   # ... "wrong" for moving back ...
    before = tp.posterior().copy()
    with pytest.raises(ValueError, match="contradicts every task"):
        tp.add_step(0, 1, 1, None, 1)       # ... and now "wrong" for the first move again
    assert tp.n_steps == 2 and np.array_equal(tp.posterior(), before)
    assert np.all(np.isfinite(before)) and np.all(np.isfinite(tp.meaning_probabilities()))


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE], ids=["feedback", "guidance"])
def test_shifting_every_feature_changes_no_score(optimal, frame):
    rng = np.random.default_rng(4)
    steps = _random_steps(rng, frame, 12)
    shifted = [(s, a, s2, None if x is None else x + 500.0, b) for s, a, s2, x, b in steps]
    plain, moved = TaskPosterior(optimal, frame), TaskPosterior(optimal, frame)
    for a, b in zip(steps, shifted):
        plain.add_step(*a)
        moved.add_step(*b)
    np.testing.assert_allclose(moved.log_likelihood() - moved.log_likelihood().max(),
                               plain.log_likelihood() - plain.log_likelihood().max(), atol=1e-6)
    assert moved.null_probability() == pytest.approx(plain.null_probability(), abs=1e-9)


def test_meanings_are_what_the_belief_says_and_not_one_hypothesis_s_certainty(optimal):
    """The per-step meaning is the mixture over hypotheses: while the words mean nothing to the
    robot, a word's meaning is only what the (uncertain) task says of its step; a button's
    meaning shows at once."""
    rng = np.random.default_rng(5)
    tp = TaskPosterior(optimal, FEEDBACK)
    steps = _random_steps(rng, FEEDBACK, 4, p_signal=1.0, p_button=0.0)
    for s, a, s2, x, _ in steps:
        tp.add_step(s, a, s2, x, None)
    tp.add_step(0, 1, 1, None, 0)
    meanings = tp.meaning_probabilities()
    assert tp.null_probability() > 0.9
    prior_correct = [optimal[:, s, a].mean() * 0.9 + (1 - optimal[:, s, a].mean()) * 0.1
                     for s, a, *_ in steps]
    np.testing.assert_allclose(meanings[:4, 0], prior_correct, atol=0.05)
    assert meanings[:4].max() < 0.95
    assert meanings[4, 0] > 0.85 and np.allclose(meanings.sum(axis=1), 1.0)


def test_asking_for_the_belief_does_not_move_it(optimal):
    rng = np.random.default_rng(6)
    tp = TaskPosterior(optimal, GUIDANCE)
    for step in _random_steps(rng, GUIDANCE, 10):
        tp.add_step(*step)
    first = tp.posterior().copy()
    tp.meaning_probabilities(), tp.hypothesis_fit(3), tp.null_probability()
    assert np.array_equal(tp.posterior(), first)
    again = TaskPosterior(optimal, GUIDANCE)
    for step in _random_steps(np.random.default_rng(6), GUIDANCE, 10):
        again.add_step(*step)
    assert np.array_equal(again.posterior(), first)


@pytest.fixture(scope="module")
def long_history():
    """A 110-step feedback session whose words the robot learns (the bench's history)."""
    from parlance.learner.bench import teaching_history

    return teaching_history(110, seed=3)[0]


def test_focused_em_gives_full_em_s_belief_on_a_long_session(optimal, long_history):
    """After FOCUS_FROM signals only the classes near the best run full EM; the others keep a
    lower bound. The belief must be full EM's: the excluded classes hold almost no mass."""
    from parlance.learner.posterior import FOCUS_FROM

    focused = TaskPosterior(optimal, FEEDBACK, start="unambiguous")
    plain = TaskPosterior(optimal, FEEDBACK, start="unambiguous", focus=None)
    excluded = []
    for i, step in enumerate(long_history):
        focused.add_step(*step)
        plain.add_step(*step)
        focused.log_likelihood()
        if i + 1 > FOCUS_FROM and focused.em_iterations_:
            excluded.append(focused.n_classes - focused.em_iterations_[0])
        if i + 1 in (60, 85, 110):
            np.testing.assert_allclose(focused.posterior(), plain.posterior(), atol=1e-7)
            assert focused.null_probability() == pytest.approx(plain.null_probability(), abs=1e-9)
            np.testing.assert_allclose(focused.meaning_probabilities(), plain.meaning_probabilities(),
                                       atol=1e-6)
    assert max(excluded) >= 10  # the test exercises the lower bounds, not only full EM


def test_focused_em_s_belief_is_a_function_of_the_steps_alone(optimal, long_history):
    """A replay (every step added, scored once) gives the belief of the session scored at every
    step: the refreshes happen at fixed step counts, not when someone asked."""
    live = TaskPosterior(optimal, FEEDBACK, start="unambiguous")
    replay = TaskPosterior(optimal, FEEDBACK, start="unambiguous")
    for step in long_history:
        live.add_step(*step)
        live.posterior()
        replay.add_step(*step)
    np.testing.assert_allclose(replay.posterior(), live.posterior(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(replay.log_likelihood(), live.log_likelihood(), rtol=1e-12)


def _ask_everything(tp):
    tp.log_likelihood(), tp.null_log_likelihood(), tp.posterior(), tp.null_probability()
    tp.meaning_probabilities(), tp.meaning_agreement(0), tp.em_weights(), tp.em_iterations_
    tp.hypothesis_fit(5), tp.reliability(), tp.mistake_probabilities()


@pytest.mark.parametrize("options", [dict(), dict(warm_start=True), dict(em="none"),
                                     dict(start="unambiguous", warm_start=True),
                                     dict(learn_reliability=True)],
                         ids=["default", "warm", "one-step", "warm-unambiguous", "learnt-reliability"])
def test_asking_between_steps_changes_nothing_the_later_steps_give(optimal, options):
    """A query is a function of the steps: a session asked everything after every step (button
    steps included, where warm-started EM used to run again from its own output) ends with the
    scores, belief and weights of one never asked, to the last bit."""
    steps = _random_steps(np.random.default_rng(12), FEEDBACK, 16, p_signal=0.7)
    asked, silent = TaskPosterior(optimal, FEEDBACK, **options), TaskPosterior(optimal, FEEDBACK, **options)
    for step in steps:
        asked.add_step(*step)
        _ask_everything(asked)
        _ask_everything(asked)
        silent.add_step(*step)
    assert np.array_equal(asked.log_likelihood(), silent.log_likelihood())
    assert np.array_equal(asked.null_log_likelihood(), silent.null_log_likelihood())
    assert np.array_equal(asked.em_weights(), silent.em_weights())
    assert np.array_equal(asked.meaning_probabilities(), silent.meaning_probabilities())
