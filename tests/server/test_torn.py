"""The page says when it is torn (issue 21): once the answers stop moving the belief and no goal
is above 0.9, the session's view names the goals the robot cannot tell apart yet."""

from __future__ import annotations

import numpy as np
import pytest

from parlance.learner import separation
from parlance.learner.separation import STALL_WINDOW
from parlance.server.teaching import schemas
from parlance.server.teaching.service import TeachingService
from parlance.sessions import SessionStore


@pytest.fixture
def service(tmp_path):
    with SessionStore(tmp_path / "data") as store:
        yield TeachingService(store, extractor=None)


def answered(service, n):
    v = service.create(schemas.SessionCreate(frame="feedback", modality="buttons", seed=3))
    for k in range(n):
        v = service.answer(v.id, v.step, None, "correct" if k % 2 else "wrong")
    return v


def test_a_belief_that_still_moves_names_no_torn_goals(service):
    v = answered(service, 3)
    assert v.belief.torn == [] and v.belief.torn_count == 0
    assert v.belief.frames == {"feedback": 1.0}


def test_a_belief_that_stopped_moving_names_the_goals_it_cannot_tell_apart(service):
    v = answered(service, 3)
    learner = service.learners.get(service.store.get(v.id))
    q = learner.posterior()
    assert q.max() < 0.9
    learner.trace_[:] = [float(q.max())] * STALL_WINDOW  # flat for the guard's whole window
    view = service.get(v.id)
    top = np.argsort(-q, kind="stable")
    assert 2 <= len(view.belief.torn) <= 3 and view.belief.torn_count >= len(view.belief.torn)
    assert [g.goal.index for g in view.belief.torn] == [int(g) for g in top[:len(view.belief.torn)]]


class Calls:
    """The host, counting the calls made to it (with worker processes, each is a round trip)."""

    def __init__(self, host):
        self.host, self.made = host, []

    def __getattr__(self, name):
        attr = getattr(self.host, name)
        if not callable(attr):
            return attr

        def call(*args, **kwargs):
            self.made.append(name)
            return attr(*args, **kwargs)
        return call


def test_an_answer_is_one_call_to_the_host_and_its_view_says_whether_it_is_torn(service):
    v = answered(service, 3)
    service.host = host = Calls(service.host)
    v = service.answer(v.id, v.step, None, "correct")
    assert host.made == ["answer"]  # the torn goals came with the belief, not in a call of their own
    learner = service.learners.get(service.store.get(v.id))
    assert ([g.goal.index for g in v.belief.torn], v.belief.torn_count) == separation.torn(learner)
    assert v.belief.frames == {"feedback": 1.0}
    host.made.clear()
    learner.trace_[-STALL_WINDOW:] = [float(learner.posterior().max())] * STALL_WINDOW
    view = service.get(v.id)
    assert host.made == ["belief"] and len(view.belief.torn) >= 2
