"""The learners in memory (server/teaching/learners.py): bounded by their arrays' bytes, replayed from
the store when missing, at the cost of the few EMs the stall guard reads (the posterior after each of
the last STALL_WINDOW steps), not one per step."""

from __future__ import annotations

import pytest

from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.separation import STALL_WINDOW
from parlance.server.teaching import schemas
from parlance.server.teaching.learners import SessionLocks, learner_nbytes
from parlance.server.teaching.service import TeachingService
from parlance.sessions import SessionNotFound, SessionStore

BUTTONS = ["correct", "wrong", "wrong", "correct", "wrong", "correct", "correct", "wrong"] * 3


class CountingLearner(Learner):
    """Remembers at which history lengths its posterior (and so EM) was evaluated."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.evaluated_at: list[int] = []

    def posterior(self):
        if not self.evaluated_at or self.evaluated_at[-1] != self.n_steps:
            self.evaluated_at.append(self.n_steps)
        return super().posterior()


def counting_factory(frame, modality, reused, action_selection="egreedy"):
    config = LearnerConfig(frame=frame, use_words=modality != "buttons",
                           use_buttons=modality != "words", action_selection=action_selection)
    return CountingLearner(config, reused=reused)


@pytest.fixture
def store(tmp_path):
    with SessionStore(tmp_path / "data") as s:
        yield s


def teach(service, n_sessions, steps):
    views = []
    for k in range(n_sessions):
        v = service.create(schemas.SessionCreate(frame="feedback", modality="buttons", seed=k))
        for b in BUTTONS[:steps]:
            v = service.answer(v.id, v.step, None, b)
        views.append(v)
    return views


def test_a_replay_after_eviction_evaluates_the_posterior_only_where_the_stall_guard_reads_it(store):
    service = TeachingService(store, extractor=None, learner_factory=counting_factory)
    (taught,) = teach(service, 1, 20)
    service.learners.forget(taught.id)
    replays = service.learners.replays
    again = service.get(taught.id)
    learner = service.learners.get(store.get(taught.id))
    # 20 steps observed; the belief after each of the last STALL_WINDOW, which the guard reads
    assert learner.evaluated_at == list(range(20 - STALL_WINDOW + 1, 21))
    assert again.belief == taught.belief and service.learners.replays == replays + 1


def test_learners_are_evicted_by_memory_least_recently_taught_first_and_replay_the_same(store):
    sessions = teach(TeachingService(store, extractor=None), 4, 12)
    measure = TeachingService(store, extractor=None)  # replayed learners, as the small one has
    sizes = [learner_nbytes(measure.learners.get(store.get(s.id))) for s in sessions]
    assert min(sizes) > 0
    budget = int((sizes[2] + sizes[3]) * 1.02)  # the last two fit, not the last three
    assert budget < sizes[1] + sizes[2] + sizes[3]
    small = TeachingService(store, extractor=None, learner_memory_bytes=budget)
    for s in sessions:
        assert small.get(s.id).belief == s.belief
    assert len(small.learners) == 2 and small.learners.nbytes <= budget
    small.get(sessions[3].id)  # the most recent is still there: no replay
    assert small.learners.replays == 4
    small.get(sessions[0].id)  # the oldest was evicted: replayed, same belief
    assert small.learners.replays == 5


def test_the_learner_in_use_is_kept_even_over_the_budget(store):
    service = TeachingService(store, extractor=None, learner_memory_bytes=1)
    (s,) = teach(service, 1, 5)
    assert len(service.learners) == 1
    replays = service.learners.replays
    v = service.answer(s.id, s.step, None, "correct")
    assert v.step == 6 and service.learners.replays == replays


def test_a_learners_bytes_grow_with_its_history_and_leave_out_what_learners_share(store):
    service = TeachingService(store, extractor=None)
    short, long_ = teach(service, 2, 2)[0], teach(service, 1, 24)[0]
    a = learner_nbytes(service.learners.get(store.get(short.id)))
    b = learner_nbytes(service.learners.get(store.get(long_.id)))
    optimal = service.learners.get(store.get(short.id)).optimal.nbytes
    assert b > a and a < optimal  # the (624, 624, 4) table is shared, not counted


def test_locks_exist_only_for_stored_sessions_and_go_with_them(store):
    locks = SessionLocks(store)
    with pytest.raises(SessionNotFound):
        locks("nope")
    service = TeachingService(store, extractor=None)
    (s,) = teach(service, 1, 1)
    assert len(service.locks) == 1
    service.delete(s.id)
    assert len(service.locks) == 0
