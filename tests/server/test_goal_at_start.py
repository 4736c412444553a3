"""Issue 21's browser target, at the service level: a truthful teacher speaking recorded words
whose goal is the session's own start state (a teacher who wants the cubes left as they are).
With the stall guard (the default) the seeded session passes q(goal) > 0.9 within the bound the
page's test allows (tests/webui/test_goal_at_start.py teaches the same session hands-free);
without the guard the same session, taught the same way, is not past 0.9 after 150 answers
(the issue's "never"), so it is the guard that gets it there."""

from __future__ import annotations

from dataclasses import replace

import pytest

from parlance.learner.agent import Learner
from parlance.server.teaching import schemas
from parlance.server.teaching.factory import make_learner
from parlance.server.teaching.service import Recording, TeachingService
from parlance.sessions import SessionStore
from tests.spoken_teacher import TruthfulSpeaker, q_of

WORDS = {"correct": "okay", "wrong": "wrong"}
"""The teacher's words: of the shipped speaker's, two the page's hands-free detector drops less
often than most as too short (tests/webui/test_listening.py pins why: "good" and "bad", the
scripted teacher's, are dropped 10 times in 12)."""
SEED = 20
"""The page's session (its start state, the robot's choices). With these takes the guard gets
it past 0.9 at answer 45; without the guard it is the issue's stall, q(goal) flat at 0.897
against a rival at about 0.1 from answer 41 on (0.899 at most)."""
BOUND = 60
"""Answers within which the page's session must pass 0.9: 45 here, and room for a plateau of
the guard's window (10 answers) more, since the takes as the page records them are not the
files' bytes and a take the page drops as too short is said again as the next take."""
OTHER_SEED = 9
"""Another seed that stalls without the guard: q(goal) flat at 0.082 from answer 28 on (a rival
holds the rest); with the guard past 0.9 at answer 63. Of seeds 0-23 with these words five never
pass 0.9 within 150 answers without the guard (2, 4, 9, 13, 20); with it all 24 do, in 27-76
answers (and in 4 of the 24 later than without it: 61, 76, 46, 74 answers against 52, 58, 27,
62)."""
NEVER = 150
"""Not past 0.9 after this many answers: the issue's "never"."""


def unguarded(frame, modality, reused, action_selection="egreedy"):
    """The app's learner without the stall guard."""
    learner = make_learner(frame, modality, reused, action_selection)
    return Learner(replace(learner.config, stall_guard=False), reused=reused)


def teach(data_dir, seed: int, answers: int, guard: bool = True) -> tuple[list[float], list[str]]:
    """q(goal) after each answer until it passes 0.9 (or ``answers`` of them), and the moves."""
    from parlance.speech.features import SignalExtractor

    with SessionStore(data_dir) as store:
        service = TeachingService(store, extractor=SignalExtractor.default(),
                                  learner_factory=make_learner if guard else unguarded)
        view = service.create(schemas.SessionCreate(frame="feedback", modality="words",
                                                    seed=seed)).model_dump()
        goal = view["previous_state"]["index"]  # the start state
        teacher = TruthfulSpeaker(goal, words=WORDS)
        q, moves = [], []
        for _ in range(answers):
            moves.append(view["action"])
            view = service.answer(view["id"], view["step"],
                                  Recording(teacher.take_for(view), "audio/flac"), None).model_dump()
            q.append(q_of(view, goal))
            if q[-1] > 0.9:
                break
    return q, moves


@pytest.mark.parametrize("seed, within", [(SEED, BOUND), (OTHER_SEED, NEVER)])
def test_a_goal_at_the_start_is_reached_with_the_guard_and_not_without_it(tmp_path, seed, within):
    guarded, _ = teach(tmp_path / "guarded", seed, within)
    assert guarded[-1] > 0.9, f"q(goal) {guarded[-1]:.3f} after {len(guarded)} answers"
    unguarded_q, _ = teach(tmp_path / "unguarded", seed, NEVER, guard=False)
    assert len(unguarded_q) == NEVER and max(unguarded_q) <= 0.9
