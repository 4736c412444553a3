"""Withdrawing the latest answer (sessions/store.py), and opening a file of the previous schema
(sessions/schema.py)."""

from __future__ import annotations

import sqlite3

import pytest

from parlance.sessions import (
    SCHEMA_VERSION, NothingToUndo, Pending, SessionStore, StepConflict, StoreUnusable,
)
from tests.sessions.test_store import make, step

# The schema-1 file exactly as Parlance 0.1.0 wrote it (sessions/store.py before action selection).
SCHEMA_1 = """
CREATE TABLE instruction_models (id INTEGER PRIMARY KEY AUTOINCREMENT, source_session TEXT,
    goal INTEGER, frame TEXT NOT NULL, model TEXT NOT NULL, created REAL NOT NULL);
CREATE TABLE sessions (id TEXT PRIMARY KEY, name TEXT NOT NULL, frame TEXT NOT NULL,
    modality TEXT NOT NULL, seed INTEGER NOT NULL, start_state INTEGER NOT NULL,
    secret_goal INTEGER, reused_from TEXT, reused_model_id INTEGER REFERENCES instruction_models(id),
    step INTEGER NOT NULL, previous_state INTEGER NOT NULL, action INTEGER NOT NULL,
    state INTEGER NOT NULL, shows INTEGER NOT NULL DEFAULT 0, created REAL NOT NULL,
    updated REAL NOT NULL);
CREATE TABLE steps (session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
    n INTEGER NOT NULL, previous_state INTEGER NOT NULL, action INTEGER NOT NULL,
    state INTEGER NOT NULL, button TEXT, signal BLOB, audio BLOB, audio_type TEXT,
    time REAL NOT NULL, confidence REAL NOT NULL, secret_p REAL, PRIMARY KEY (session_id, n));
"""


def test_undo_deletes_the_latest_step_and_its_recording_and_makes_its_move_pending_again(store):
    r = make(store)
    r = store.record_step(r.id, step(0, audio=b"RIFF-zero"), Pending(10, 2, 10))
    r = store.record_step(r.id, step(1, audio=b"RIFF-one", prev=10, action=2, state=10),
                          Pending(10, 3, 10))
    back = store.undo(r.id, 2)
    assert back.step == 1 and back.pending == Pending(10, 2, 10)
    assert [s.n for s in store.steps(r.id)] == [0]
    assert store.recordings(r.id) == {0: b"RIFF-zero"}
    assert store.history(r.id) == [(0, 0.1, None)]
    # and the step can be answered again
    again = store.record_step(r.id, step(1, prev=10, action=2, state=10), Pending(10, 1, 11))
    assert again.step == 2


def test_undo_of_another_step_than_the_current_conflicts_and_changes_nothing(store):
    r = make(store)
    r = store.record_step(r.id, step(0), Pending(10, 2, 10))
    for n in (0, 2):
        with pytest.raises(StepConflict):
            store.undo(r.id, n)
    assert store.get(r.id) == r and len(store.steps(r.id)) == 1


def test_undo_at_step_0_says_there_is_nothing_to_undo(store):
    r = make(store)
    with pytest.raises(NothingToUndo, match="nothing to undo"):
        store.undo(r.id, 0)
    assert store.get(r.id) == r


def _schema_1_file(path) -> None:
    path.mkdir(parents=True)
    conn = sqlite3.connect(path / "parlance.sqlite3")
    conn.executescript(SCHEMA_1)
    conn.execute("INSERT INTO sessions VALUES ('old', 'Old one', 'feedback', 'words', 5, 10, NULL, "
                 "NULL, NULL, 1, 11, 0, 10, 0, 100.0, 101.0)")
    conn.execute("INSERT INTO steps VALUES ('old', 0, 10, 1, 11, 'correct', NULL, x'52494646', "
                 "'audio/wav', 100.5, 0.25, NULL)")
    conn.execute("PRAGMA user_version=1")
    conn.commit()
    conn.close()


def _schema_1_database(url: str) -> None:
    """The same, in PostgreSQL: schema 1's tables in the backend's types, version 1."""
    import psycopg

    from parlance.sessions.backends.postgres import ddl

    with psycopg.connect(url, autocommit=True) as conn, conn.transaction():
        for statement in SCHEMA_1.split(";"):
            if statement.strip():
                conn.execute(ddl(statement))
        conn.execute("INSERT INTO sessions VALUES ('old', 'Old one', 'feedback', 'words', 5, 10, "
                     "NULL, NULL, NULL, 1, 11, 0, 10, 0, 100.0, 101.0)")
        conn.execute("INSERT INTO steps VALUES ('old', 0, 10, 1, 11, 'correct', NULL, %s, "
                     "'audio/wav', 100.5, 0.25, NULL)", (b"RIFF",))
        conn.execute("CREATE TABLE parlance_schema (version INTEGER NOT NULL)")
        conn.execute("INSERT INTO parlance_schema VALUES (1)")


@pytest.fixture(params=["sqlite", "postgresql"])
def schema_1_store(request, tmp_path):
    """A callable opening a store on a file or database of schema 1 holding one session."""
    url = None
    if request.param == "sqlite":
        _schema_1_file(tmp_path / "data")
    else:
        url = request.getfixturevalue("postgres_cluster").create_schema()
        _schema_1_database(url)
    return lambda: SessionStore(tmp_path / "data", database=url)


def test_a_schema_1_store_is_migrated_in_place_and_its_sessions_read_as_before(schema_1_store):
    with schema_1_store() as store:
        assert store.schema_version == SCHEMA_VERSION == 3
        old = store.get("old")
        assert old.action_selection is None  # stored before the choice: replays as "egreedy"
        assert (old.name, old.seed, old.step, old.pending) == ("Old one", 5, 1, Pending(11, 0, 10))
        (s,) = store.steps("old")
        assert (s.button, s.confidence, s.has_audio) == ("correct", 0.25, True)
        assert store.audio("old", 0) == (b"RIFF", "audio/wav")
        new = make(store, action_selection="random")
    with schema_1_store() as store:  # opening again migrates nothing more
        assert store.get(new.id).action_selection == "random"
        assert store.get("old") == old


def test_a_failed_migration_leaves_the_file_as_it_was(tmp_path, monkeypatch):
    from parlance.sessions import schema

    data = tmp_path / "data"
    _schema_1_file(data)
    monkeypatch.setitem(schema.MIGRATIONS, 1,
                        ("ALTER TABLE sessions ADD COLUMN action_selection TEXT", "NOT SQL"))
    with pytest.raises(StoreUnusable, match="parlance.sqlite3"):
        SessionStore(data).open()
    conn = sqlite3.connect(data / "parlance.sqlite3")
    assert conn.execute("PRAGMA user_version").fetchone()[0] == 1
    columns = [row[1] for row in conn.execute("PRAGMA table_info(sessions)")]
    conn.close()
    assert "action_selection" not in columns
    monkeypatch.undo()  # the real migration then succeeds on the untouched file
    with SessionStore(data) as store:
        assert store.get("old").step == 1 and len(store.steps("old")) == 1
