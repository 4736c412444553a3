"""The session store (sessions/store.py), on both backends (tests/sessions/conftest.py)."""

from __future__ import annotations

import sqlite3
import threading

import numpy as np
import pytest

from parlance.sessions import (
    SCHEMA_VERSION, NewStep, NoRecording, Pending, SessionError, SessionNotFound, SessionStore,
    StepConflict, StepNotFound,
)
from parlance.sessions.errors import ModelNotFound


def make(store, **kw):
    args = dict(frame="feedback", modality="words", seed=1, start_state=10,
                pending=Pending(10, 1, 11))
    return store.create(**{**args, **kw})


def step(n, *, audio=b"RIFF....", button=None, signal=True, prev=11, action=0, state=10):
    return NewStep(n=n, previous_state=prev, action=action, state=state, button=button,
                   signal=np.arange(20, dtype=float) + n if signal else None, audio=audio,
                   audio_type="audio/wav" if audio else None, time=1000.0 + n,
                   confidence=0.1 * (n + 1), secret_p=None)


def test_a_new_session_waits_for_step_0(store):
    r = make(store, name="First", secret_goal=3)
    assert r.step == 0 and r.pending == Pending(10, 1, 11) and r.shows == 0
    assert r.name == "First" and r.secret_goal == 3 and r.reused_model_id is None
    assert store.get(r.id) == r


def test_default_names_count_sessions(store):
    assert [make(store).name, make(store).name] == ["Session 1", "Session 2"]


def test_list_rename_delete(store):
    a, b = make(store), make(store)
    assert [r.id for r in store.list()] == [a.id, b.id]
    assert store.rename(a.id, "Tower").name == "Tower"
    store.delete(a.id)
    assert [r.id for r in store.list()] == [b.id]
    with pytest.raises(SessionNotFound, match="no session"):
        store.get(a.id)
    with pytest.raises(SessionNotFound):
        store.rename(a.id, "x")
    with pytest.raises(SessionNotFound):
        store.delete(a.id)


def test_recording_a_step_advances_the_session_and_keeps_everything(store):
    r = make(store)
    r = store.record_step(r.id, step(0, button="correct"), Pending(10, 2, 10))
    assert r.step == 1 and r.pending == Pending(10, 2, 10)
    (s,) = store.steps(r.id)
    assert (s.n, s.previous_state, s.action, s.state, s.button) == (0, 11, 0, 10, "correct")
    assert np.array_equal(s.signal, np.arange(20.0)) and s.has_audio and s.time == 1000.0
    assert store.audio(r.id, 0) == (b"RIFF....", "audio/wav")
    assert store.history(r.id) == [(0, 0.1, None)]
    assert store.last_confidences() == {r.id: 0.1}
    assert store.recordings(r.id) == {0: b"RIFF...."}


def test_a_step_without_audio_or_signal(store):
    r = make(store)
    store.record_step(r.id, step(0, audio=None, signal=False, button="wrong"), Pending(10, 0, 10))
    (s,) = store.steps(r.id)
    assert s.signal is None and not s.has_audio
    with pytest.raises(NoRecording):
        store.audio(r.id, 0)
    with pytest.raises(StepNotFound):
        store.audio(r.id, 1)


def test_an_answer_to_another_step_conflicts_and_changes_nothing(store):
    r = make(store)
    r = store.record_step(r.id, step(0), Pending(10, 2, 10))
    for n in (0, 2):
        with pytest.raises(StepConflict) as info:
            store.record_step(r.id, step(n), Pending(1, 1, 2))
        assert info.value.expected == 1
    assert store.get(r.id) == r and len(store.steps(r.id)) == 1
    with pytest.raises(SessionNotFound):
        store.record_step("nope", step(0), Pending(1, 1, 2))


def test_of_concurrent_answers_to_one_step_exactly_one_is_stored(store):
    r = make(store)
    outcomes = []
    barrier = threading.Barrier(4)

    def answer():
        barrier.wait()
        try:
            store.record_step(r.id, step(0), Pending(10, 2, 10))
            outcomes.append("stored")
        except StepConflict:
            outcomes.append("conflict")

    threads = [threading.Thread(target=answer) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == ["conflict"] * 3 + ["stored"]
    assert store.get(r.id).step == 1


def test_a_move_replaces_the_pending_step_and_counts_the_show(store):
    r = make(store)
    r2 = store.move(r.id, 0, Pending(5, 3, 5))
    assert r2.pending == Pending(5, 3, 5) and r2.shows == 1 and r2.step == 0
    with pytest.raises(StepConflict):
        store.move(r.id, 1, Pending(5, 3, 5))


def test_deleting_a_session_deletes_its_steps_but_keeps_its_models(store):
    r = make(store)
    store.record_step(r.id, step(0), Pending(10, 2, 10))
    model_id = store.save_model(frame="feedback", model={"a": [1.0]}, source_session=r.id, goal=4)
    store.delete(r.id)
    assert store.model(model_id)["model"] == {"a": [1.0]}
    with pytest.raises(SessionNotFound):
        store.steps(r.id)
    with pytest.raises(ModelNotFound):
        store.model(model_id + 1)


def test_everything_survives_reopening(new_store):
    with new_store() as store:
        r = make(store, secret_goal=9)
        r = store.record_step(r.id, step(0), Pending(10, 2, 10))
        steps = store.steps(r.id)
    with new_store() as store:
        assert store.get(r.id) == r
        again = store.steps(r.id)
        assert [s.n for s in again] == [s.n for s in steps]
        assert np.array_equal(again[0].signal, steps[0].signal)
        assert store.schema_version == SCHEMA_VERSION


def test_the_sqlite_file_is_in_wal_mode(tmp_path):
    with SessionStore(tmp_path) as store:
        assert store._db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_newer_sqlite_schema_is_refused(tmp_path):
    SessionStore(tmp_path).open().close()
    conn = sqlite3.connect(tmp_path / "parlance.sqlite3")
    conn.execute(f"PRAGMA user_version={SCHEMA_VERSION + 1}")
    conn.close()
    with pytest.raises(SessionError, match="newer Parlance"):
        SessionStore(tmp_path).open()


def test_a_newer_postgresql_schema_is_refused(postgres_cluster):
    import psycopg

    url = postgres_cluster.create_schema()
    SessionStore("unused", database=url).open().close()
    with psycopg.connect(url, autocommit=True) as conn:
        conn.execute("UPDATE parlance_schema SET version = version + 1")
    with pytest.raises(SessionError, match="newer Parlance"):
        SessionStore("unused", database=url).open()


def test_an_unusable_data_dir_is_a_session_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(SessionError, match="Cannot write to the data directory .*file.data"):
        SessionStore(blocker / "data").open()
