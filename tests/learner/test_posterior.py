"""The vectorised engine must give the plain reference's q, to 1e-6, on random data."""

import numpy as np
import pytest

from learner.frames import FEEDBACK, GUIDANCE
from learner.planning import optimal_actions
from learner.posterior import TaskPosterior
from learner.reference import ReferencePosterior


@pytest.fixture(scope="module")
def optimal():
    return optimal_actions()


def _random_steps(rng, frame, n, p_signal=0.8, p_button=0.25):
    from learner.world import default_world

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
            np.testing.assert_allclose(fast.posterior(), _q(ref.log_likelihood()), atol=1e-6)


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE], ids=["feedback", "guidance"])
def test_warm_started_em_agrees_with_the_reference_up_to_near_ties(optimal, frame):
    """Each step, each hypothesis starts EM from the better of two points; where the two score
    within rounding of each other, the two implementations may pick differently, which moved
    one hypothesis's q by 2e-4 in this test's feedback history."""
    rng = np.random.default_rng(7)
    fast = TaskPosterior(optimal, frame, em="full", warm_start=True)
    ref = ReferencePosterior(optimal, frame, em="full", warm_start=True)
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
    from learner.em import fit_em
    from learner.models import GaussianModel

    rng = np.random.default_rng(11)
    Xf = rng.normal(size=(8, 20)) + 2.5 * (np.arange(8) % 2)[:, None]
    Wf = np.eye(2)[np.arange(8) % 2] * 0.9 + 0.05
    fast = TaskPosterior(optimal, FEEDBACK, em=em, warm_start=False, fixed=(Xf, Wf))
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
    np.testing.assert_allclose(fast.posterior(), _q(ref.log_likelihood()), atol=1e-6)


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


def test_no_data_means_a_uniform_posterior(optimal):
    q = TaskPosterior(optimal, FEEDBACK).posterior()
    assert np.allclose(q, 1 / 624)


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
