"""Two teaching services on one store, as two servers on one database are (in one process, so
it takes a second): each notices what the other stored before it serves a belief
(server/teaching/learners.py). A learner behind by answers given elsewhere observes just those;
one whose latest step was undone and answered anew elsewhere is replayed."""

from __future__ import annotations

import pytest

from parlance.server.teaching import schemas
from parlance.server.teaching.service import TeachingService
from parlance.sessions import SessionStore, StepConflict


@pytest.fixture(params=["sqlite", "postgresql"])
def two_services(request, tmp_path):
    url = None
    if request.param == "postgresql":
        url = request.getfixturevalue("postgres_cluster").create_schema()
    stores = [SessionStore(tmp_path / "data", database=url).open() for _ in range(2)]
    yield [TeachingService(s, extractor=None) for s in stores]
    for s in stores:
        s.close()


def same(a: schemas.Session, b: schemas.Session) -> None:
    assert (a.step, a.state, a.action) == (b.step, b.state, b.action)
    assert [g.goal.index for g in a.belief.top] == [g.goal.index for g in b.belief.top]
    assert [g.p for g in a.belief.top] == pytest.approx([g.p for g in b.belief.top], rel=1e-9)


def test_answers_given_through_the_other_service_are_caught_up_on_not_replayed(two_services):
    a, b = two_services
    s = a.create(schemas.SessionCreate(frame="feedback", modality="buttons", seed=4))
    for i in range(8):
        here, there = (a, b) if i % 2 == 0 else (b, a)
        v = here.answer(s.id, i, None, "correct" if i % 3 else "wrong")
        same(there.get(s.id), v)
    # each built the learner once (b at its first look), then only observed the new steps
    assert a.learners.replays == 1 and b.learners.replays == 1


def test_an_answer_undone_and_given_anew_through_the_other_service_is_replayed(two_services):
    a, b = two_services
    s = a.create(schemas.SessionCreate(frame="feedback", modality="buttons", seed=5))
    for i in range(3):
        a.answer(s.id, i, None, "correct")
    b.undo(s.id, 3)
    anew = b.answer(s.id, 2, None, "wrong")  # three steps again, the last one different
    replays = a.learners.replays
    same(a.get(s.id), anew)
    assert a.learners.replays == replays + 1
    with pytest.raises(StepConflict):  # a's view of the step moved on too
        a.answer(s.id, 2, None, "correct")
