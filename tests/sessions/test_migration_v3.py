"""Opening a schema-2 file (Parlance before accounts): migrated in place to schema 3, nothing
lost, and its sessions given to the first account (sessions/schema.py, sessions/accounts.py)."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from parlance.sessions import SCHEMA_VERSION, Pending, SessionNotFound, SessionStore
from parlance.speech.database import SpeechDatabase, shipped_database_dir

# The schema-2 file exactly as Parlance wrote it at 814b843 (sessions/schema.py's SCHEMA).
SCHEMA_2 = """
CREATE TABLE instruction_models (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    source_session TEXT,            -- the session it was learnt in (may since be deleted)
    goal INTEGER,                   -- the hypothesis it belongs to
    frame TEXT NOT NULL,
    model TEXT NOT NULL,            -- JSON, ReusedModel.to_dict()
    created REAL NOT NULL
);
CREATE TABLE sessions (
    id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    frame TEXT NOT NULL,
    modality TEXT NOT NULL,
    seed INTEGER NOT NULL,
    start_state INTEGER NOT NULL,
    secret_goal INTEGER,
    reused_from TEXT,
    reused_model_id INTEGER REFERENCES instruction_models(id),
    step INTEGER NOT NULL,          -- answered steps, also the number of the pending step
    previous_state INTEGER NOT NULL,
    action INTEGER NOT NULL,
    state INTEGER NOT NULL,
    shows INTEGER NOT NULL DEFAULT 0,
    created REAL NOT NULL,
    updated REAL NOT NULL,
    action_selection TEXT           -- the robot's strategy, NULL (schema 1) means "egreedy"
);
CREATE TABLE steps (
    session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
    n INTEGER NOT NULL,
    previous_state INTEGER NOT NULL,
    action INTEGER NOT NULL,
    state INTEGER NOT NULL,
    button TEXT,
    signal BLOB,                    -- float64 little-endian, 20 values
    audio BLOB,                     -- the recording exactly as uploaded
    audio_type TEXT,
    time REAL NOT NULL,
    confidence REAL NOT NULL,
    secret_p REAL,
    PRIMARY KEY (session_id, n)
);
"""


@pytest.fixture
def v2_file(tmp_path):
    """A schema-2 data dir with two sessions (a real recording in one), a saved model and a
    session reusing it."""
    data = tmp_path / "data"
    data.mkdir()
    flac = SpeechDatabase(shipped_database_dir()).recordings("good")[0].read_bytes()
    signal = (np.arange(20, dtype="<f8") / 7).tobytes()
    conn = sqlite3.connect(data / "parlance.sqlite3")
    conn.executescript(SCHEMA_2)
    conn.execute("INSERT INTO instruction_models VALUES (1, 'first', 77, 'feedback', "
                 "'{\"kind\": \"gaussian\"}', 50.0)")
    conn.execute("INSERT INTO sessions VALUES ('first', 'Tower', 'feedback', 'both', 5, 10, 77, "
                 "NULL, NULL, 2, 12, 1, 13, 1, 100.0, 101.0, 'greedy')")
    conn.execute("INSERT INTO sessions VALUES ('second', 'Again', 'feedback', 'words', 6, 20, "
                 "NULL, 'first', 1, 0, 20, 0, 21, 0, 102.0, 102.0, NULL)")
    conn.execute("INSERT INTO steps VALUES ('first', 0, 10, 1, 11, NULL, ?, ?, 'audio/flac', "
                 "100.5, 0.25, 0.01)", (signal, flac))
    conn.execute("INSERT INTO steps VALUES ('first', 1, 11, 0, 12, 'correct', NULL, NULL, NULL, "
                 "100.7, 0.5, 0.02)")
    conn.execute("PRAGMA user_version=2")
    conn.commit()
    conn.close()
    return data, flac, signal


def test_a_schema_2_file_is_migrated_in_place_and_reads_as_before(v2_file):
    data, flac, signal = v2_file
    with SessionStore(data) as store:
        assert store.schema_version == SCHEMA_VERSION == 3
        first, second = store.list()
        assert (first.id, first.name, first.step, first.pending, first.shows) == (
            "first", "Tower", 2, Pending(12, 1, 13), 1)
        assert (first.secret_goal, first.action_selection) == (77, "greedy")
        assert (second.reused_from, second.reused_model_id) == ("first", 1)
        s0, s1 = store.steps("first")
        assert s0.signal.tobytes() == signal and s0.has_audio and s1.button == "correct"
        assert store.audio("first", 0) == (flac, "audio/flac")
        assert store.model(1)["model"] == {"kind": "gaussian"}
        assert store.history("first") == [(0, 0.25, 0.01), (1, 0.5, 0.02)]
        assert first.owner is None and store.accounts.list() == []


def test_the_first_account_made_gets_every_session_and_model_of_the_migrated_file(v2_file):
    data, flac, _ = v2_file
    with SessionStore(data) as store:
        ada = store.accounts.add("ada", password="correct horse")
        bob = store.accounts.add("bob", password="correct horse")
        assert [r.owner for r in store.list()] == [ada.id, ada.id]
        assert [r.id for r in store.list(ada.id)] == ["first", "second"]
        assert store.list(bob.id) == []
        with pytest.raises(SessionNotFound):
            store.get("first", owner=bob.id)
    with SessionStore(data) as store:  # opening again migrates nothing more
        assert store.schema_version == 3 and store.audio("first", 0)[0] == flac
        owners = sqlite3.connect(data / "parlance.sqlite3").execute(
            "SELECT DISTINCT owner FROM instruction_models").fetchall()
        assert owners == [(ada.id,)]


def test_a_loopback_server_on_a_migrated_file_gives_its_sessions_to_the_owner_account(v2_file):
    data, _, _ = v2_file
    with SessionStore(data) as store:
        owner = store.accounts.loopback_owner()
        assert owner.name == "owner" and not owner.has_password
        assert [r.owner for r in store.list()] == [owner.id, owner.id]
        assert store.accounts.loopback_owner() == owner  # made once


def test_a_failed_migration_from_schema_2_leaves_the_file_as_it_was(v2_file, monkeypatch):
    from parlance.sessions import schema

    data, flac, _ = v2_file
    monkeypatch.setitem(schema.MIGRATIONS, 2, schema.MIGRATIONS[2] + ("NOT SQL",))
    with pytest.raises(Exception, match="parlance.sqlite3"):
        SessionStore(data).open()
    conn = sqlite3.connect(data / "parlance.sqlite3")
    assert conn.execute("PRAGMA user_version").fetchone()[0] == 2
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    conn.close()
    assert "users" not in tables
    monkeypatch.undo()
    with SessionStore(data) as store:
        assert store.audio("first", 0)[0] == flac
