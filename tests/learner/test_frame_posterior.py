"""The frame as one more unknown (learner/frame_posterior.py, issue 24)."""

import numpy as np
import pytest

from parlance.learner.agent import NULL_PRIOR, Learner, LearnerConfig
from parlance.learner.frame_posterior import FramePosterior, button_frame
from parlance.learner.frames import FEEDBACK, FRAMES, GUIDANCE
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import FOCUS_NATS, TaskPosterior
from parlance.learner.simulation import RunConfig, first_above, run
from parlance.learner.teacher import SyntheticSource
from parlance.learner.world import default_world


@pytest.fixture(scope="module")
def optimal():
    return optimal_actions(default_world())


def _steps(optimal, n, seed=0, buttons=()):
    """Random moves with random signals, and the given buttons at the first steps."""
    rng = np.random.default_rng(seed)
    next_state = default_world().next_state
    steps, state = [], int(rng.integers(624))
    for t in range(n):
        a = int(rng.integers(4))
        nxt = int(next_state[state, a])
        button = buttons[t] if t < len(buttons) else None
        steps.append((state, a, nxt, rng.normal(size=20) if button is None else None, button))
        state = nxt
    return steps


def test_every_frame_is_measured_against_the_same_null(optimal):
    """Without buttons each frame's "the signals mean nothing" score is one Gaussian for every
    learnt signal with the same prior: the same numbers, whatever the number of meanings."""
    belief = FramePosterior(optimal)
    for step in _steps(optimal, 30):
        belief.add_step(*step)
    nulls = [tp.null_log_likelihood() for tp in belief.by_frame.values()]
    assert np.array_equal(nulls[0], nulls[1])
    assert np.ptp(nulls[0]) == 0.0  # and the same for every task


def test_one_frame_gives_that_frame_s_task_posterior(optimal):
    steps = _steps(optimal, 25, seed=1, buttons=(None, None, "wrong"))
    alone = TaskPosterior(optimal, FEEDBACK)
    belief = FramePosterior(optimal, {"feedback": FEEDBACK})
    for s, a, nxt, signal, button in steps:
        alone.add_step(s, a, nxt, signal, None if button is None else FEEDBACK.meaning_index(button))
        belief.add_step(s, a, nxt, signal, button)
    assert np.allclose(belief.posterior(), alone.posterior(), rtol=1e-10, atol=1e-15)
    assert np.isclose(belief.null_probability(), alone.null_probability())
    assert belief.frame_probabilities() == {"feedback": pytest.approx(1.0)}


def test_task_and_frame_masses_sum_to_one_and_task_sums_over_frames(optimal):
    belief = FramePosterior(optimal)
    for step in _steps(optimal, 20, seed=2):
        belief.add_step(*step)
    joint = belief.joint()
    assert np.isclose(sum(a.sum() + b.sum() for a, b in joint.values()), 1.0)
    assert np.isclose(sum(belief.frame_probabilities().values()), 1.0)
    assert np.allclose(belief.posterior(), sum(a + b for a, b in joint.values()))


def test_before_any_answer_both_frames_are_even(optimal):
    belief = FramePosterior(optimal)
    assert belief.frame_probabilities() == {"feedback": pytest.approx(0.5), "guidance": pytest.approx(0.5)}
    assert np.allclose(belief.posterior(), 1 / 624)


@pytest.mark.parametrize("button,frame", [("correct", "feedback"), ("wrong", "feedback"),
                                          ("left", "guidance"), ("release", "guidance")])
def test_a_known_button_tells_the_frame_at_once(optimal, button, frame):
    """Eq. 6: a button's meaning belongs to one frame; under another it can only be a slip."""
    belief = FramePosterior(optimal)
    (s, a, nxt, _, _), = _steps(optimal, 1, seed=3)
    belief.add_step(s, a, nxt, None, button)
    first = belief.frame_probabilities()[frame]
    assert first > 0.7
    for s, a, nxt, _, _ in _steps(optimal, 3, seed=4):
        belief.add_step(s, a, nxt, None, button)
    assert belief.frame_probabilities()[frame] > 0.999


def test_an_unknown_button_is_refused_and_changes_nothing(optimal):
    learner = Learner(LearnerConfig(frame="auto"))
    nxt = int(learner.world.next_state[5, 1])
    with pytest.raises(ValueError, match="not a known button"):
        learner.observe(5, 1, nxt, button="maybe")
    assert learner.n_steps == 0 and all(tp.n_steps == 0 for tp in learner.frames.by_frame.values())
    assert button_frame("grasp") == ("guidance", GUIDANCE.meaning_index("grasp"))


def test_asking_for_the_frame_does_not_move_the_belief(optimal):
    belief = FramePosterior(optimal)
    for step in _steps(optimal, 15, seed=5):
        belief.add_step(*step)
    q = belief.posterior().copy()
    belief.frame_probabilities(), belief.best_frame(), belief.null_probability()
    assert np.array_equal(q, belief.posterior())


SEPARATED = SyntheticSource(separation=6.0, seed=0)


@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_a_teacher_whose_frame_is_not_told_is_understood(frame):
    result = run(RunConfig(LearnerConfig(frame="auto"), iterations=100, teacher_frame=frame),
                 SEPARATED, np.random.default_rng(3))
    assert first_above(result.q_frame, 0.99) <= 60
    assert result.best_goal == result.goal and result.final_confidence > 0.9
    other = next(f for f in FRAMES if f != frame)
    assert result.q_frames[other][-1] < 0.01  # fixed share keeps it near FRAME_SWITCH, not at 0


@pytest.mark.slow
@pytest.mark.parametrize("frame", ["feedback", "guidance"])
def test_words_that_all_sound_the_same_tell_no_task(frame):
    """Identical words in either frame: the null keeps the mass, so no task and no frame passes
    0.9 at any step (issue 24; 20 runs x 200 in docs/results/frame/auto)."""
    same = SyntheticSource(separation=0.0, seed=1)
    for seed in range(2):
        result = run(RunConfig(LearnerConfig(frame="auto"), iterations=200, teacher_frame=frame),
                     same, np.random.default_rng(seed))
        assert result.q_top.max() < 0.9
        assert max(q.max() for q in result.q_frames.values()) < 0.9
        assert result.q_unknown[-1] > 0.5


def test_words_that_all_sound_the_same_tell_no_frame():
    """Seed 1 of the feedback case above, to answer 12: at null_prior ½ q(guidance) was 0.92 at
    answer 10 (a fair test's chance claim, docs/results/frame/auto/ville); the frame inferred's
    FRAME_NULL_PRIOR asks a frame's Bayes factor for ~400, not 8 (docs/results/frame/auto/null)."""
    result = run(RunConfig(LearnerConfig(frame="auto"), iterations=12, teacher_frame="feedback"),
                 SyntheticSource(separation=0.0, seed=1), np.random.default_rng(1))
    assert max(q.max() for q in result.q_frames.values()) < 0.9


def test_a_saved_word_model_carries_its_frame():
    first = run(RunConfig(LearnerConfig(frame="auto"), iterations=80, teacher_frame="guidance"),
                SEPARATED, np.random.default_rng(6))
    assert first.model.frame == "guidance"
    again = Learner(LearnerConfig(frame="auto"), reused=first.model)
    assert again.frames is None and again.frame.name == "guidance"
    assert again.frame_probabilities() == {"guidance": 1.0}
    with pytest.raises(ValueError, match="cannot be reused"):
        Learner(LearnerConfig(frame="feedback"), reused=first.model)


def _taught_history(n, frame="feedback", seed=7):
    """A session of separated synthetic words taught in ``frame`` (moves at random)."""
    from parlance.learner.frames import get_frame
    from parlance.learner.teacher import SimulatedTeacher, assign_words

    rng = np.random.default_rng(seed)
    f = get_frame(frame)
    world = default_world()
    goal, state = int(rng.integers(624)), int(rng.integers(624))
    teacher = SimulatedTeacher(f, optimal_actions(world)[goal], assign_words(f, SEPARATED.words, 1, rng),
                               SEPARATED)
    steps = []
    for _ in range(n):
        a = int(rng.integers(4))
        nxt = int(world.next_state[state, a])
        steps.append((state, a, nxt, teacher.answer(state, a, nxt, rng).signal, None))
        state = nxt
    return steps


def test_without_focus_across_frames_each_frame_is_scored_as_it_would_be_on_its_own(optimal):
    """Without focus across frames the frame posterior is its frames' posteriors side by side,
    bit for bit (docs/results/frame/fresh was measured so): it costs their sum."""
    from parlance.learner.posterior import FOCUS_FROM

    steps = _taught_history(FOCUS_FROM + 4)
    belief = FramePosterior(optimal, focus_across_frames=False)
    alone = {name: TaskPosterior(optimal, frame) for name, frame in FRAMES.items()}
    for step in steps:
        belief.add_step(*step)
        for tp in alone.values():
            tp.add_step(*step)
            tp.log_likelihood()
    for name, tp in alone.items():
        assert belief.by_frame[name].focus == tp.focus
        assert np.array_equal(belief.by_frame[name].log_likelihood(), tp.log_likelihood())


@pytest.mark.slow
def test_focus_across_frames_gives_the_belief_of_full_em_in_every_frame(optimal):
    """The frame the teacher does not use gets less focus the further its best is below the
    best of all (its classes hold no mass): far fewer of its classes run full EM, and the belief
    must be that of full EM in every frame."""
    from parlance.learner.posterior import FOCUS_FROM

    steps = _taught_history(FOCUS_FROM + 30)
    across = FramePosterior(optimal)   # the default
    own, plain = FramePosterior(optimal, focus_across_frames=False), FramePosterior(optimal, focus=None)
    for step in steps:
        for belief in (across, own, plain):
            belief.add_step(*step)
    assert across.by_frame["guidance"].focus < 1.0  # the guidance frame is far below: focused down
    assert own.by_frame["guidance"].focus == across.by_frame["feedback"].focus == FOCUS_NATS
    work = lambda belief: sum(belief.by_frame["guidance"].em_iterations_)  # classes x EM iterations
    assert work(across) < work(own) / 10
    np.testing.assert_allclose(across.posterior(), plain.posterior(), atol=1e-7)
    assert across.frame_probabilities()["feedback"] == pytest.approx(plain.frame_probabilities()["feedback"], abs=1e-9)


def test_a_switch_rate_near_zero_scores_as_no_share():
    """Fixed share mixes each frame's per-answer terms; the prequential score never revises a
    term, so with a rate of 1e-12 the belief is that of the frames' own scores."""
    steps = _taught_history(40, "guidance")
    plain = Learner(LearnerConfig(frame="auto", frame_switch=0.0))
    shared = Learner(LearnerConfig(frame="auto", frame_switch=1e-12))
    for step in steps:
        plain.observe(*step)
        shared.observe(*step)
    np.testing.assert_allclose(shared.posterior(), plain.posterior(), rtol=1e-9, atol=1e-12)
    assert shared.frame_probabilities()["guidance"] == pytest.approx(plain.frame_probabilities()["guidance"], abs=1e-9)


def test_a_switch_rate_needs_the_prequential_score(optimal):
    with pytest.raises(ValueError, match="prequential"):
        FramePosterior(optimal, switch_rate=0.01, score="batch")
    with pytest.raises(ValueError, match="switch_rate"):
        FramePosterior(optimal, switch_rate=1.0, score="prequential")


def test_with_a_switch_rate_the_robot_follows_a_teacher_who_changes_frame():
    """Feedback for 30 answers, then guidance with other words: without fixed share the
    guidance hypotheses carry their 30 mispredicted answers for ever. At null_prior ½, the run
    this was written for (fixed share does not see the null prior; the default's switching
    teachers are measured over 100 runs in docs/results/frame/auto/null)."""
    config = lambda rate: RunConfig(LearnerConfig(frame="auto", frame_switch=rate, null_prior=NULL_PRIOR),
                                    iterations=120, teacher_frame="feedback:30,guidance")
    stays, follows = (run(config(rate), SEPARATED, np.random.default_rng(4)) for rate in (0.0, None))
    assert stays.q_frames["guidance"][-1] < 0.01
    assert follows.q_frames["guidance"][-1] > 0.9


@pytest.mark.slow
@pytest.mark.parametrize("r, goal", [
    (1, 422),  # under the batch score (before 839fcf0) it ended on task 138 with q = 1.0
    (6, 71),   # before fixed share over frames (FRAME_SWITCH) it ended on task 406 at q = 0.9996
])
def test_a_teacher_who_changes_frame_never_leaves_the_robot_confidently_wrong(r, goal):
    """Run r of `parlance simulate --frame auto --teacher-frame feedback:40,guidance --runs 20
    --iterations 150 --seed 0 --speech-dir shipped --replay`."""
    from parlance.speech.source import DatabaseSource

    config = RunConfig(LearnerConfig(frame="auto"), iterations=150, teacher_frame="feedback:40,guidance")
    result = run(config, DatabaseSource.from_dir(None, replay=True),
                 np.random.default_rng(np.random.SeedSequence(0).spawn(r + 1)[r]))
    assert result.goal == goal  # the run of docs/results/frame/auto/switch-shipped.csv
    assert not result.confidently_wrong


@pytest.mark.slow
def test_a_feedback_teacher_s_frame_once_found_is_kept():
    """Run 0 of `parlance experiment frame --replay` (feedback, frame inferred; the shipped
    database's 12 takes a word replayed). Under the batch score (before 839fcf0) q(feedback) was
    1.0 at answer 60 and 1.6e-40 at 100 (lost so in 39 of 40 runs): guidance's four means split a
    word's takes where two actions are optimal, and the tighter covariance gained with n while
    the penalty grew with log n. The prequential score pays for a split only in the signals it
    then fails to predict."""
    from parlance.learner.experiments.runner import curve_run
    from parlance.learner.experiments.specs import EXPERIMENTS
    from parlance.speech.source import DatabaseSource

    curve = next(c for c in EXPERIMENTS["frame"].curves if c.label == "feedback, frame inferred: q(ξ*)")
    result = curve_run(curve.config, DatabaseSource.from_dir(None, replay=True), 0, 0)
    assert result.q_frame[59] > 0.99  # found
    assert result.q_frame[-1] > 0.5   # and kept
