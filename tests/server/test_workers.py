"""Learners and speech in worker processes (server/teaching/workers.py): the same answers as in one
process, sessions pinned to workers in turn, errors as the same types, a dead worker restarted."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from parlance.server.teaching import schemas
from parlance.server.teaching.service import TeachingService
from parlance.server.teaching.workers import WorkerDied, WorkerPool
from parlance.sessions import SessionNotFound, SessionStore, StepConflict

pytestmark = pytest.mark.slow

BUTTONS = ["correct", "wrong", "wrong", "correct", "wrong", "correct"]


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    local = SessionStore(tmp_path_factory.mktemp("local")).open()
    pooled = SessionStore(tmp_path_factory.mktemp("pooled")).open()
    pool = WorkerPool(2, pooled.data_dir, 64 * 2**20, warm_up=False)
    yield TeachingService(local, extractor=None), TeachingService(pooled, host=pool), pool
    pool.close()
    local.close()
    pooled.close()


def teach(service, seed, word=None, buttons=BUTTONS):
    from parlance.server.teaching.service import Recording

    v = service.create(schemas.SessionCreate(frame="feedback", modality="both", seed=seed))
    for b in buttons:
        v = service.answer(v.id, v.step, None if word is None else Recording(word, "audio/flac"), b)
    return v


def test_workers_answer_exactly_as_the_server_process_does(stores, word):
    from parlance.speech.features import SignalExtractor

    local, pooled, pool = stores
    local.host.extractor = SignalExtractor.default()
    workers = []
    for seed in range(4):
        a, b = teach(local, seed, word), teach(pooled, seed, word)
        assert (a.belief, a.action, a.state, a.belief_history) == (
            b.belief, b.action, b.state, b.belief_history)
        assert [s.meaning_p for s in local.steps(a.id)] == [s.meaning_p for s in pooled.steps(b.id)]
        workers.append(pool.worker_of(b.id))
    assert sorted(workers) == [0, 0, 1, 1]  # new sessions are pinned in turn: evenly spread
    stats = pool.stats()
    assert all(s["learners"] >= 2 for s in stats)


def test_errors_in_a_worker_arrive_as_the_same_types(stores):
    _, pooled, _ = stores
    with pytest.raises(SessionNotFound, match="no session"):
        pooled.get("nope")
    v = teach(pooled, 9, buttons=["correct"])
    with pytest.raises(StepConflict):
        pooled.answer(v.id, 0, None, "wrong")


def test_two_answers_to_one_step_across_threads_have_one_winner(stores):
    _, pooled, _ = stores
    v = teach(pooled, 11, buttons=["correct"])
    barrier, outcomes = threading.Barrier(4), []

    def answer(button):
        barrier.wait()
        try:
            pooled.answer(v.id, v.step, None, button)
            outcomes.append("stored")
        except StepConflict:
            outcomes.append("conflict")

    threads = [threading.Thread(target=answer, args=(b,)) for b in BUTTONS[:4]]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == ["conflict"] * 3 + ["stored"]
    assert pooled.get(v.id).step == v.step + 1


def test_a_killed_worker_is_started_again_and_its_sessions_replay_to_the_same_belief(stores):
    _, pooled, pool = stores
    v = teach(pooled, 12)
    for pid in pool.pids():
        os.kill(pid, signal.SIGKILL)
    with pytest.raises(WorkerDied, match="Try again"):
        pooled.get(v.id)
    for _ in range(len(pool)):  # each worker restarts on its next call
        try:
            again = pooled.get(v.id)
            break
        except WorkerDied:
            continue
    assert again.belief == v.belief and again.step == v.step
    for _ in range(len(pool)):  # every worker started again, for the tests after this one
        try:
            pool.stats()
            break
        except WorkerDied:
            continue


def test_an_auto_session_in_a_worker_answers_and_replays_as_in_the_server_process(stores, word):
    from parlance.server.teaching.service import Recording
    from parlance.speech.features import SignalExtractor

    local, pooled, _ = stores
    local.host.extractor = local.host.extractor or SignalExtractor.default()
    views = []
    for service in (local, pooled):
        v = service.create(schemas.SessionCreate(frame="auto", modality="both", seed=13))
        for b in ("left", None, "grasp", None):
            v = service.answer(v.id, v.step, Recording(word, "audio/flac"), b)
        service.host.forget(v.id)  # rebuilt from the stored steps
        views.append((v, service.get(v.id), service.steps(v.id)))
    (a, a_again, a_steps), (b, b_again, b_steps) = views
    assert a.belief.settled_frame == "guidance" and a.buttons == b.buttons
    assert (a.belief, a.action, a.state) == (b.belief, b.action, b.state)
    assert a_again.belief == a.belief and b_again.belief == b.belief
    assert [s.meaning_p for s in a_steps] == [s.meaning_p for s in b_steps]
    assert set(a_steps[0].meaning_p) == {"left", "right", "grasp", "release"}
