"""Where the sessions' learners and the speech front-end run: the CPU-heavy part of teaching.

`LocalHost` runs them in this process (`server.learners.LearnerCache`); `server.workers.WorkerPool`
runs one `LocalHost` in each of several worker processes, each session pinned to one of them.
The service talks to either through the same calls, each about one session's stored record
(the store stays the source of truth: a host that has no learner, or an outdated one, replays
it from the store). Every call is deterministic given its arguments: the robot's randomness
arrives as a seeded Generator.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from parlance.learner import separation

from parlance.server.teaching.learners import DEFAULT_MEMORY_BYTES, LearnerCache
from parlance.server.teaching.views import action_selection_of
from parlance.sessions import SessionRecord, SessionStore


RELIABILITY_FROM = 10  # answers before the robot's belief in the teacher is more than its prior


def teacher_reliability(learner) -> dict:
    """What the robot believes of the teacher (`learner.posterior.reliability`), and ``shown``:
    whether it is more than the prior, i.e. RELIABILITY_FROM answers or more, and the robot no
    longer unsure whether the words mean anything (under "they mean nothing" a word says
    nothing of the teacher)."""
    r = learner.reliability()
    # Rounded: its sums run through BLAS, whose threads order them per process, so a worker and
    # the server process (or a replay) could differ in the last bits of what is shown as a percent.
    return {"agreement": round(float(r.agreement), 9), "word_error": round(float(r.word_error), 9),
            "button_error": round(float(r.button_error), 9), "words": int(r.words), "buttons": int(r.buttons),
            "shown": bool(learner.n_steps >= RELIABILITY_FROM and learner.unknown_probability() <= 0.5)}


def reading(learner) -> dict:
    """What the robot says of its belief beyond q: the goals it cannot tell apart once its
    answers stop moving it (issue 21: the first few named, how many in all), how it thinks
    the teacher teaches and whether that is settled (issue 24), and what it believes of the
    teacher (issue 20). Computed where the learner is, with the answer or belief it goes
    with, so a view costs no call of its own."""
    torn, count = separation.torn(learner)
    return {"torn": torn, "torn_count": count,
            "frames": {k: float(v) for k, v in learner.frame_probabilities().items()},
            "settled": learner.settled_frame(), "reliability": teacher_reliability(learner)}


class LocalHost:
    """Learners and speech in this process. ``factory(frame, modality, reused, action_selection)``
    builds a session's empty learner; ``reused_model(dict)`` a frozen instruction model."""

    def __init__(self, store: SessionStore, extractor, factory: Callable, reused_model: Callable,
                 memory_bytes: int = DEFAULT_MEMORY_BYTES):
        self.extractor = extractor
        self.factory = factory
        self.reused_model = reused_model
        self.learners = LearnerCache(
            store, lambda record, reused: factory(record.frame, record.modality, reused,
                                                  action_selection_of(record)),
            reused_model, max_bytes=memory_bytes)

    def signal(self, data: bytes) -> np.ndarray:
        """The (20,) signal of a recording (speech's front-end)."""
        return self.extractor.signal(data)

    def first_action(self, frame: str, modality: str, reused: dict | None, selection: str,
                     start: int, rng: np.random.Generator) -> int:
        learner = self.factory(frame, modality, None if reused is None else self.reused_model(reused),
                               selection)
        return int(learner.choose_action(start, rng))

    def belief(self, record: SessionRecord) -> tuple[np.ndarray, float, dict]:
        """(the (624,) mass of each task, the mass on no task, its `reading`) after the stored
        steps: all a view of the session needs, in one call (one round trip to a worker)."""
        learner = self.learners.get(record)
        return np.asarray(learner.posterior()), float(learner.unknown_probability()), \
            reading(learner)

    def answer(self, record: SessionRecord, signal, button, rng: np.random.Generator,
               answered_at: float) -> tuple[np.ndarray, float, int, dict]:
        """Observe the answer to the pending step and choose the next action from where it
        led: (belief, unknown, next action, `reading`). The caller stores the step with the
        time ``answered_at``, or calls `forget`."""
        learner = self.learners.get(record)
        p = record.pending
        try:
            learner.observe(p.previous_state, p.action, p.state, signal=signal, button=button)
            q = np.asarray(learner.posterior())
            action = int(learner.choose_action(p.state, rng))
            said = reading(learner)
        except BaseException:
            self.learners.forget(record.id)  # the learner may be ahead of the store
            raise
        self.learners.touch(record.id, learner, answered_at)
        return q, float(learner.unknown_probability()), action, said

    def show(self, record: SessionRecord, rng: np.random.Generator) -> tuple[int, int]:
        """(the most likely goal, the action chosen from it)."""
        learner = self.learners.get(record)
        goal = int(learner.best_goal())
        return goal, int(learner.choose_action(goal, rng))

    def meanings(self, record: SessionRecord) -> tuple[tuple[str, ...], np.ndarray]:
        """(the meanings' names, p(meaning | step) as (steps, meanings)), in the frame the
        robot reads the teacher in (with the frame inferred, the most likely one)."""
        learner = self.learners.get(record)
        return tuple(learner.frame.meanings), np.asarray(learner.step_meanings())

    def mistakes(self, record: SessionRecord) -> tuple[np.ndarray, bool]:
        """((steps,) p(each answer was a mistake) as the robot believes it, whether the robot
        knows enough of the teacher to flag any: :func:`teacher_reliability`'s ``shown``)."""
        learner = self.learners.get(record)
        return (np.asarray(learner.mistake_probabilities()),
                teacher_reliability(learner)["shown"])

    def reusable(self, record: SessionRecord) -> tuple[int, dict, str | None, dict]:
        """(the most likely goal, its instruction model as a dict, the settled frame or None,
        q(frame)) for reuse; the model carries the frame it was read in."""
        learner = self.learners.get(record)
        return (int(learner.best_goal()), learner.reusable_model().to_dict(),
                learner.settled_frame(), learner.frame_probabilities())

    def forget(self, session_id: str) -> None:
        self.learners.forget(session_id)

    drop = forget
    """After the session is deleted."""

    def stats(self) -> dict:
        return {"learners": len(self.learners), "learner_bytes": self.learners.nbytes,
                "replays": self.learners.replays}

    def close(self) -> None:
        pass

