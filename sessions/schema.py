"""The sessions file itself: its schema, the migrations from older schemas, and the checks
made when it is opened (a damaged file or an unwritable directory is refused before a byte is
written), with the messages that say what to do.

The schema version lives in SQLite's ``user_version``; a file written by a newer Parlance is
refused rather than misread, and a file of an older schema is migrated in place, in one
transaction (`MIGRATIONS`), the first time it is opened.
"""

from __future__ import annotations

import os
import pathlib
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager

from parlance.sessions.errors import SessionError, StoreUnusable

SCHEMA_VERSION = 3
DATABASE_NAME = "parlance.sqlite3"

ACCOUNT_TABLES = """
CREATE TABLE users (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    role TEXT NOT NULL,             -- teacher | researcher | participant
    password_hash TEXT,             -- argon2id (PHC string), NULL: no password sign-in
    keep_audio INTEGER NOT NULL DEFAULT 1,
    created REAL NOT NULL
);
CREATE TABLE tokens (
    hash TEXT PRIMARY KEY,          -- sha256 hex of the token (the token itself is never stored)
    user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
    kind TEXT NOT NULL,             -- cookie | api | url
    label TEXT,
    created REAL NOT NULL,
    expires REAL                    -- NULL: until revoked
);
CREATE TABLE participant_links (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    hash TEXT NOT NULL UNIQUE,      -- sha256 hex of the link's token
    participant INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
    created_by INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
    label TEXT,
    created REAL NOT NULL,
    revoked REAL
);
CREATE INDEX tokens_user ON tokens (user_id)
"""
"""Schema 3's accounts: who teaches (`sessions.accounts`)."""

SCHEMA = ACCOUNT_TABLES + """;
CREATE TABLE instruction_models (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    owner INTEGER REFERENCES users(id),  -- NULL only until the first account claims it
    source_session TEXT,            -- the session it was learnt in (may since be deleted)
    goal INTEGER,                   -- the hypothesis it belongs to
    frame TEXT NOT NULL,
    model TEXT NOT NULL,            -- JSON, ReusedModel.to_dict()
    created REAL NOT NULL
);
CREATE TABLE sessions (
    id TEXT PRIMARY KEY,
    owner INTEGER REFERENCES users(id),  -- NULL only until the first account claims it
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
CREATE INDEX sessions_owner ON sessions (owner, created)
"""

MIGRATIONS = {
    # from schema 1: the robot's action selection per session (absent before: "egreedy")
    1: ("ALTER TABLE sessions ADD COLUMN action_selection TEXT",),
    # from schema 2: accounts, tokens, participant links, and an owner on what a teacher stores
    # (NULL until the first account is made: `AccountStore.add_user` gives it everything)
    2: tuple(s for s in ACCOUNT_TABLES.split(";") if s.strip()) + (
        "ALTER TABLE sessions ADD COLUMN owner INTEGER REFERENCES users(id)",
        "ALTER TABLE instruction_models ADD COLUMN owner INTEGER REFERENCES users(id)",
        "CREATE INDEX sessions_owner ON sessions (owner, created)",
    ),
}
"""Statements that take a file from schema ``version`` to ``version + 1``."""


def check_usable(data_dir: pathlib.Path, path: pathlib.Path) -> None:
    """Refuse, without writing a byte to it, a file that is not an intact SQLite database,
    and a data directory where nothing can be written (`StoreUnusable`)."""
    try:
        data_dir.mkdir(parents=True, exist_ok=True)
        probe = data_dir / f".parlance-write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise StoreUnusable(
            f"Cannot write to the data directory {data_dir} ({exc.strerror or exc}). "
            "Give this user write permission there, free some disk space, or start with "
            "--data-dir pointing to a writable directory."
        ) from exc
    if not path.exists():
        return
    try:
        # immutable: read the main file only, creating no -wal or -shm beside it
        ro = sqlite3.connect(f"file:{path}?mode=ro&immutable=1", uri=True)
        try:
            result = ro.execute("PRAGMA quick_check").fetchone()[0]
        finally:
            ro.close()
    except sqlite3.Error as exc:
        raise StoreUnusable(damaged(path, str(exc))) from exc
    if result != "ok":
        raise StoreUnusable(damaged(path, result))


SYNCHRONOUS = "NORMAL"
"""In WAL mode, NORMAL writes each commit to the -wal file before the commit returns and
fsyncs only at checkpoints: an acknowledged answer survives the server being killed at any
moment (SIGKILL, a crash: tests/server/test_sigkill_loop.py); a power cut or an OS crash may
lose the commits since the last checkpoint (at most ~1000 pages of WAL). FULL (an fsync per commit) cost 1 to 3 ms per answer, held
the store's lock meanwhile, and protects only against the latter."""


def set_up(conn: sqlite3.Connection, path: pathlib.Path) -> None:
    """The connection's settings (WAL, `SYNCHRONOUS`, deleted content overwritten), and the
    schema created or migrated."""
    conn.execute("PRAGMA journal_mode=WAL")
    conn.execute(f"PRAGMA synchronous={SYNCHRONOUS}")
    conn.execute("PRAGMA foreign_keys=ON")
    conn.execute("PRAGMA secure_delete=ON")  # a deleted recording's pages are zeroed
    conn.execute("PRAGMA busy_timeout=5000")
    version = conn.execute("PRAGMA user_version").fetchone()[0]
    if version == 0:
        with transaction(conn):
            if conn.execute("PRAGMA user_version").fetchone()[0] == 0:
                for statement in SCHEMA.split(";"):
                    if statement.strip():
                        conn.execute(statement)
                conn.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
    elif version > SCHEMA_VERSION:
        raise SessionError(
            f"The sessions in {path} were written by a newer Parlance (schema "
            f"{version}, this one reads {SCHEMA_VERSION}); upgrade Parlance or use another "
            "--data-dir."
        )
    elif version < SCHEMA_VERSION:
        _migrate(conn)


@contextmanager
def transaction(conn: sqlite3.Connection) -> Iterator[sqlite3.Connection]:
    """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK on any exception (autocommit connection)."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield conn
        conn.execute("COMMIT")
    except BaseException:
        if conn.in_transaction:  # SQLite itself rolls back on some errors (a full disk)
            conn.execute("ROLLBACK")
        raise


def damaged(path: pathlib.Path, reason: str) -> str:
    return (f"The sessions file {path} is damaged ({reason}); nothing was changed in it. "
            "Restore it from a backup, or move it away to start with no sessions (or start "
            "with another --data-dir).")


def advice(path: pathlib.Path, exc: sqlite3.Error) -> str:
    """A sentence for an SQLite error: what it means for the person and what to do."""
    text = str(exc)
    if "full" in text:
        return (f"The disk holding {path} is full, so nothing more can be stored; this answer "
                "was not saved. Free some disk space and answer again.")
    if "readonly" in text or "read-only" in text:
        return (f"{path} cannot be written ({text}). Give this user write permission on it "
                "and its directory, or use another --data-dir.")
    if "malformed" in text or "not a database" in text:
        return damaged(path, text)
    return f"The sessions file {path} cannot be used ({text})."


def _migrate(conn: sqlite3.Connection) -> None:
    """Bring an older schema up to `SCHEMA_VERSION`, one version at a time, in one transaction
    (a crash half-way leaves the file as it was)."""
    with transaction(conn):
        version = conn.execute("PRAGMA user_version").fetchone()[0]
        while version < SCHEMA_VERSION:
            for statement in MIGRATIONS[version]:
                conn.execute(statement)
            version += 1
        conn.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
