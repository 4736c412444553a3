"""The teacher's reliability (learner/posterior/reliability.py): learnt near the truth, exact
for buttons, and asking for it changes nothing."""

import numpy as np
import pytest
from scipy import integrate, stats

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.frames import FEEDBACK
from parlance.learner.posterior import TaskPosterior
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import SimulatedTeacher, SyntheticSource, assign_words


def _teach(config, mistakes, steps, buttons=0.0, seed=0, choose=False, separation=6.0):
    """A session of random moves (or the learner's, ``choose``) answered by a simulated teacher;
    the learner is asked nothing else."""
    rng = np.random.default_rng(seed)
    learner = Learner(config)
    source = SyntheticSource(separation=separation, seed=seed)
    goal, state = int(rng.integers(624)), int(rng.integers(624))
    teacher = SimulatedTeacher(learner.frame, learner.optimal[goal], assign_words(
        learner.frame, source.words, 1, rng), source, mistakes=mistakes, buttons=buttons)
    truth = []
    for _ in range(steps):
        action = learner.choose_action(state, rng) if choose else int(rng.integers(4))
        nxt = int(learner.world.next_state[state, action])
        answer = teacher.answer(state, action, nxt, rng)
        learner.observe(state, action, nxt, answer.signal, answer.button)
        truth.append(answer.mistake)
        state = nxt
    return learner, goal, np.array(truth)


@pytest.mark.parametrize("mistakes", [0.0, 0.1, 0.2])
def test_a_teacher_s_reliability_is_learnt_near_the_share_of_their_mistakes(mistakes):
    """Random moves, so the task is known only up to its class of hypotheses that label every
    step alike (or one that calls a few mistakes right): the mistakes are counted all the same."""
    learner, goal, truth = _teach(LearnerConfig(), mistakes, 150)
    believed = learner.reliability()
    assert believed.words == 150 and believed.buttons == 0
    assert abs((1 - believed.agreement) - truth.mean()) < 0.05
    flagged = learner.mistake_probabilities() > 0.5
    assert (flagged == truth).mean() >= 0.9


def test_a_known_button_s_error_is_learnt_from_the_presses_that_contradict_the_task():
    learner, goal, truth = _teach(LearnerConfig(), 0.2, 120, buttons=1.0, seed=3, choose=True)
    believed = learner.reliability()
    assert believed.buttons == 120 and learner.posterior()[goal] > 0.9
    assert abs(believed.button_error - truth.mean()) < 0.05
    assert abs(believed.agreement - (1 - truth.mean())) < 0.05
    np.testing.assert_allclose(learner.mistake_probabilities(), truth, atol=0.1)


def test_with_learnt_reliability_a_button_session_scores_the_exact_beta_integral():
    """Buttons alone: log L_k = log of the integral over r of prod_i z(d_i | r) Beta(r; 1, 9)
    (feedback: r where a press contradicts task k, 1 - r where it agrees)."""
    tp = TaskPosterior(Learner().optimal, FEEDBACK, learn_reliability=True)
    rng = np.random.default_rng(4)
    presses = [(int(rng.integers(624)), int(rng.integers(4)), int(rng.integers(2))) for _ in range(9)]
    world = Learner().world
    for s, a, b in presses:
        tp.add_step(s, a, int(world.next_state[s, a]), None, b)
    ll = tp.log_likelihood()
    for k in (0, 17, 300, 623):
        wrong = sum(int(b != (0 if tp.optimal[k, s, a] else 1)) for s, a, b in presses)
        value, _ = integrate.quad(lambda r: r ** wrong * (1 - r) ** (9 - wrong) * stats.beta.pdf(r, 1, 9), 0, 1)
        assert ll[k] == pytest.approx(np.log(value), rel=1e-9)


def test_learnt_reliability_is_refused_where_it_has_no_prior_or_no_batch_score():
    optimal = Learner().optimal
    with pytest.raises(ValueError, match="alpha > 0"):
        TaskPosterior(optimal, FEEDBACK, alpha=0.0, learn_reliability=True)
    with pytest.raises(ValueError, match="batch"):
        TaskPosterior(optimal, FEEDBACK, em="none", score="prequential", learn_reliability=True)


@pytest.mark.parametrize("learn", [False, True], ids=["fixed", "learnt"])
def test_asking_for_the_reliability_changes_nothing(learn):
    config = LearnerConfig(learn_reliability=learn)
    asked, _, _ = _teach(config, 0.1, 40, buttons=0.3, seed=5)
    silent, _, _ = _teach(config, 0.1, 40, buttons=0.3, seed=5)
    for _ in range(2):
        asked.reliability(), asked.mistake_probabilities(), asked.step_meanings()
    assert np.array_equal(asked.posterior(), silent.posterior())
    assert asked.reliability() == silent.reliability()
    assert np.array_equal(asked.mistake_probabilities(), silent.mistake_probabilities())


def _run_fields(result):
    return (result.q_true, result.q_top, result.top_goal, result.q_unknown, result.actions,
            result.mistakes)


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_a_simulated_session_asked_for_the_reliability_at_every_step_is_the_one_never_asked(frame):
    """Reporting the reliability is a query: asking it after every answer (through the hook a
    measurement script uses) changes no belief, no action and no random draw of the run."""
    config = RunConfig(LearnerConfig(frame=frame), iterations=40, mistakes=0.2, buttons=0.2)
    source = SyntheticSource(separation=4.0, seed=2)
    asked = []
    hook = lambda learner, step: asked.append((learner.reliability(), learner.mistake_probabilities()))
    with_queries = run(config, source, np.random.default_rng(8), each_step=hook)
    without = run(config, source, np.random.default_rng(8))
    assert len(asked) == 40 and 0 < asked[-1][0].agreement < 1
    for a, b in zip(_run_fields(with_queries), _run_fields(without)):
        assert np.array_equal(a, b)


def test_the_simulated_teacher_marks_the_answers_that_contradict_the_task():
    config = RunConfig(LearnerConfig(), iterations=200, mistakes=0.2)
    result = run(config, SyntheticSource(separation=4.0, seed=2), np.random.default_rng(1))
    assert 0.12 < result.mistakes.mean() < 0.28
    truthful = run(RunConfig(LearnerConfig(), iterations=60), SyntheticSource(seed=2),
                   np.random.default_rng(1))
    assert not truthful.mistakes.any()


def test_with_a_frozen_reused_model_the_words_read_by_it_are_counted_too():
    """A second task taught with the words of a first (reuse without adaptation): the words are
    read by the frozen model, not learnt, and their mistakes are counted all the same."""
    source = SyntheticSource(separation=6.0)
    first = run(RunConfig(LearnerConfig(), iterations=60), source, np.random.default_rng(2))
    seen = {}
    hook = lambda learner, step: seen.update(reliability=learner.reliability(),
                                             flags=learner.mistake_probabilities())
    second = run(RunConfig(LearnerConfig(), iterations=40, mistakes=0.2), source,
                 np.random.default_rng(3), reused=first.model, words=first.words, each_step=hook)
    assert seen["reliability"].words == 40
    assert abs((1 - seen["reliability"].agreement) - second.mistakes.mean()) < 0.05
    assert ((seen["flags"] > 0.5) == second.mistakes).mean() >= 0.9


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_the_report_reads_converged_em_as_if_started_afresh_and_leaves_out_no_mass(frame):
    """The report goes on from where the score's EM stopped, in the compiled few-class loop
    (learner/engines/gaussian_few.py): the same iterations as EM from its start, to rounding;
    the classes it leaves out hold less than REPORT_TAIL of the belief."""
    from parlance.learner.engines import gaussian
    from parlance.learner.posterior.reliability import REPORT_TAIL, report_classes

    learner, _, _ = _teach(LearnerConfig(frame=frame), 0.2, 120, choose=True, seed=3)
    tp = learner.posterior_
    mass, mass_null = tp._class_masses()
    report = tp._report()
    left_out = np.setdiff1d(np.arange(tp.n_classes), report.rows)
    assert (mass + mass_null)[left_out].sum() < REPORT_TAIL and len(report.rows) < tp.n_classes
    top = report_classes(mass)
    assert len(top)
    plugin, log_z = tp._plugin, tp._classes.log_z.view[top]
    data = plugin._data(tp.signals, tp._origin, tp.n_learnt)
    _, afresh, _, _ = gaussian.em_scores(data, log_z, np.empty(log_z.shape), tied=True,
                                         start=plugin.start, tol=1e-6, max_iter=100)
    assert np.abs(report.meanings[np.searchsorted(report.rows, top)] - afresh).max() < 1e-9


def test_the_report_s_compiled_alpha_iterations_give_the_score_s_expected_counts():
    from parlance.learner.posterior.reliability import believed_words, variational_words

    rng = np.random.default_rng(4)
    for classes, words in ((1, 150), (5, 400)):
        p = rng.beta(0.3, 3.0, size=(classes, words))
        p[:, :3], p[:, 3:5] = 0.0, 1.0   # words surely right and surely mistaken
        n, active = np.full(classes, float(words)), rng.random(classes) < 0.7
        active[0] = True
        expected, _ = variational_words(p, n, (1.0, 9.0), 0.1, active)
        assert np.abs(believed_words(p, n, (1.0, 9.0), 0.1, active) - expected).max() < 1e-9


def _asked_afresh(learner) -> float:
    """The believed error, the queries kept for this step count dropped first."""
    for name in ("report", "reliability", "mistakes"):
        learner.posterior_._teacher.pop(name, None)
    return 1 - learner.reliability().agreement


def test_a_teacher_not_understood_yet_is_read_under_the_tasks_from_the_best_fit(monkeypatch):
    """Words close together (separation 3), 20 % mistakes: after 150 answers the robot cannot
    tell yet whether they mean anything, and the rates are read given that they do. The classes
    read with converged EM are the most likely given that (c028f2f took them by their joint
    mass: none here), the most likely also from the signals' own groups (EM from z stops where
    mistakes sound right): each alone undercounts the mistakes by more than 0.05. With the score's
    EM capped (em_restart off): with the restart, the default since stop 32, the score's own fits
    are converged here and the query without its restart reads 0.217 against 0.233."""
    from parlance.learner.posterior import batch, task_posterior

    learner, _, truth = _teach(LearnerConfig(em_restart=False), 0.2, 150, seed=4, choose=True, separation=3.0)
    assert learner.unknown_probability() > 0.99
    assert abs(_asked_afresh(learner) - truth.mean()) < 0.05
    with monkeypatch.context() as m:
        m.setattr(batch, "RESTART_CLASSES", 0)
        assert _asked_afresh(learner) < truth.mean() - 0.05
    total = learner.posterior_._class_masses()[0].sum()
    choose = task_posterior.report_classes
    monkeypatch.setattr(task_posterior, "report_classes", lambda given: choose(given * total))
    assert _asked_afresh(learner) < truth.mean() - 0.05


@pytest.mark.parametrize("n_meanings", [2, 4])
def test_the_signals_own_groups_are_found_blind_to_the_task_and_mapped_as_z_favours(n_meanings):
    from parlance.learner.engines import gaussian_few
    from parlance.learner.engines.gaussian import GaussianData
    from parlance.learner.models.gaussian import gaussian_prior

    rng = np.random.default_rng(5)
    sizes = [60, 40, 30, 50][:n_meanings]
    truth = np.repeat(np.arange(n_meanings), sizes)
    X = rng.normal(size=(len(truth), 6)) + 6.0 * np.eye(6)[truth]
    centre, cov = gaussian_prior(X)
    data = GaussianData(X, None, centre, cov, 0.01, 8.0, n_meanings)
    groups = gaussian_few.groups(data, n_meanings, 1e-3, 10)
    found = groups.argmax(axis=0)
    assert all(len(set(found[truth == j])) == 1 for j in range(n_meanings))   # each word one group
    assert len(set(found)) == n_meanings
    # z of one class naming word j's signals meaning j + 1, and another meaning for a fifth
    named = (truth + 1) % n_meanings
    meant = named.copy()
    flipped = rng.random(len(truth)) < 0.2
    meant[flipped] = (meant[flipped] + 1) % n_meanings
    z = np.full((1, n_meanings, len(truth)), 0.2 / (n_meanings - 1))
    z[0, meant, np.arange(len(truth))] = 0.8
    start = gaussian_few.mapped(groups, np.log(z))
    assert start.shape == (1, n_meanings, len(truth))
    assert (start[0].argmax(axis=0) == named).all()
