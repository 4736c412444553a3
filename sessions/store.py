"""The session store: sessions, steps, instruction models and accounts, in one SQLite file (WAL
mode, the default) or one PostgreSQL database that several servers share (`sessions.backends`:
the same SQL, the same API, the same guarantees).

Durability: every write is one transaction, committed (SQLite: WAL, ``synchronous=NORMAL``, see
`sessions.schema.SYNCHRONOUS`; PostgreSQL: flushed to its WAL) before the method returns, so
whatever the server acknowledged survives the process being killed at any moment (with SQLite
a power cut may lose the latest commits).
Answering a step is a compare-and-set on the session's step counter inside that transaction:
of two answers to the same step, exactly one is stored, the other raises `StepConflict`.

Ownership: every session and instruction model has an ``owner`` (an account of
`sessions.accounts`). The queries a teacher's request makes take that owner, so another
teacher's session is simply not found (`SessionNotFound`, the message of a missing one);
``owner=None`` means any owner (a researcher reading, or the server's own bookkeeping).

Deleting is for good in SQLite: the connection runs with ``secure_delete`` (freed pages are
zeroed) and a delete ends with a WAL checkpoint that truncates the -wal file, so a deleted
recording's bytes are left nowhere in the data directory. (PostgreSQL frees a deleted row's
space at its next VACUUM, which autovacuum runs; its bytes stay until then.)

Opening checks the file or database and creates or migrates its schema (`sessions.schema`).
"""

from __future__ import annotations

import json
import os
import pathlib
import sqlite3
import time
import uuid

from parlance.sessions import rows
from parlance.sessions.backends import backend_for
from parlance.sessions.errors import (
    ModelNotFound, NoRecording, NothingToUndo, SessionNotFound, StepConflict, StepNotFound,
    StoreUnusable,
)
from parlance.sessions.records import NewStep, Pending, SessionRecord, StepRecord
from parlance.sessions.rows import (
    INSERT_STEP, SELECT_SESSION, SESSION_COLUMNS, STEP_COLUMNS, opt_int, step_row,
)


def _owned(owner: int | None, column: str = "owner") -> tuple[str, tuple]:
    """The owner filter of a query and its parameters: ``owner=None`` passes every row."""
    return ("", ()) if owner is None else (f" AND {column} = ?", (int(owner),))


class SessionStore:
    """Sessions in ``data_dir/parlance.sqlite3``, or in the PostgreSQL database at ``database``
    (a URL). Thread-safe: SQLite's one connection is behind a lock, PostgreSQL's come from a
    pool of ``pool_size``."""

    def __init__(self, data_dir: str | os.PathLike, database: str | None = None,
                 pool_size: int = 8):
        self.data_dir = pathlib.Path(data_dir)
        self.backend = backend_for(self.data_dir, database,
                                   **({"max_size": pool_size} if database else {}))
        self.path = self.backend.path
        """The SQLite file (None with PostgreSQL)."""
        self.location = self.backend.location
        """Where the sessions are: the file, or the database's URL without its password."""

    # --- lifecycle ------------------------------------------------------------------------

    def open(self) -> "SessionStore":
        """Open (creating or migrating) the file or database. A damaged file, a directory
        that cannot be written, a full disk and a database that cannot be reached raise
        `StoreUnusable` naming where and what to do; a file that is refused is not written to."""
        self.backend.open()
        return self

    def close(self) -> None:
        self.backend.close()

    def __enter__(self) -> "SessionStore":
        return self if self.backend.is_open else self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def accounts(self):
        """Accounts, sign-in tokens and participant links, in the same file or database."""
        from parlance.sessions.accounts import Accounts

        return Accounts(self)

    @property
    def schema_version(self) -> int:
        return self.backend.schema_version()

    @property
    def _db(self) -> sqlite3.Connection:
        """The SQLite connection (tests that damage the file on purpose)."""
        return self.backend.conn

    def reading(self):
        """A connection for reads (nested calls share it)."""
        return self.backend.read()

    def writing(self):
        """One transaction; a full disk, a file gone bad or a database gone away meanwhile
        becomes `StoreUnusable` and the transaction is rolled back, so nothing of it is stored."""
        return self.backend.write()

    # --- sessions -------------------------------------------------------------------------

    def create(self, *, frame: str, modality: str, seed: int, start_state: int, pending: Pending,
               name: str | None = None, secret_goal: int | None = None,
               reused_from: str | None = None, reused_model_id: int | None = None,
               session_id: str | None = None, created: float | None = None,
               action_selection: str | None = None, owner: int | None = None) -> SessionRecord:
        """A new session of ``owner`` waiting for the answer to step 0 (``pending``)."""
        now = time.time()
        session_id = session_id or uuid.uuid4().hex[:12]
        with self.writing() as db:
            if name is None:
                where, args = _owned(owner)
                count = db.execute("SELECT COUNT(*) FROM sessions WHERE 1 = 1" + where,
                                   args).fetchone()[0]
                name = f"Session {count + 1}"
            db.execute(
                f"INSERT INTO sessions ({SESSION_COLUMNS}) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 0, ?, ?, ?, 0, ?, ?, ?, ?)",
                (session_id, name, frame, modality, int(seed), int(start_state), opt_int(secret_goal),
                 reused_from, reused_model_id, int(pending.previous_state), int(pending.action),
                 int(pending.state), created or now, now, action_selection, opt_int(owner)),
            )
        return self.get(session_id)

    def get(self, session_id: str, owner: int | None = None) -> SessionRecord:
        """The session; `SessionNotFound` if there is none, or none of ``owner``'s."""
        where, args = _owned(owner)
        with self.reading() as db:
            row = db.execute(
                f"SELECT {SELECT_SESSION} FROM sessions WHERE id = ?" + where, (session_id, *args)
            ).fetchone()
        if row is None:
            raise SessionNotFound(session_id)
        return rows.session(row)

    def list(self, owner: int | None = None) -> list[SessionRecord]:
        where, args = _owned(owner)
        with self.reading() as db:
            found = db.execute(
                f"SELECT {SELECT_SESSION} FROM sessions WHERE 1 = 1{where} ORDER BY created, id",
                args,
            ).fetchall()
        return [rows.session(r) for r in found]

    def rename(self, session_id: str, name: str) -> SessionRecord:
        with self.writing() as db:
            cur = db.execute("UPDATE sessions SET name = ?, updated = ? WHERE id = ?",
                             (name, time.time(), session_id))
            if cur.rowcount == 0:
                raise SessionNotFound(session_id)
        return self.get(session_id)

    def delete(self, session_id: str) -> None:
        """The session and all its steps, their bytes overwritten (see the module's docstring).
        Instruction models learnt in it stay (sessions that reused them still replay)."""
        with self.writing() as db:
            cur = db.execute("DELETE FROM sessions WHERE id = ?", (session_id,))
            if cur.rowcount == 0:
                raise SessionNotFound(session_id)
        self.checkpoint()

    def delete_owned(self, owner: int) -> list[str]:
        """Every session and instruction model of ``owner`` ("delete all my data"), in one
        transaction; the ids of the sessions deleted."""
        with self.writing() as db:
            ids = [r[0] for r in db.execute("SELECT id FROM sessions WHERE owner = ?", (owner,))]
            db.execute("DELETE FROM sessions WHERE owner = ?", (owner,))
            db.execute("UPDATE sessions SET reused_model_id = NULL WHERE reused_model_id IN "
                       "(SELECT id FROM instruction_models WHERE owner = ?)", (owner,))
            db.execute("DELETE FROM instruction_models WHERE owner = ?", (owner,))
        self.checkpoint()
        return ids

    def checkpoint(self) -> None:
        """After a delete: SQLite copies the WAL into the file and truncates it
        (`sessions.backends.sqlite.SQLiteBackend.checkpoint`); PostgreSQL has nothing to do."""
        self.backend.checkpoint()

    # --- steps ----------------------------------------------------------------------------

    def record_step(self, session_id: str, step: NewStep, pending: Pending) -> SessionRecord:
        """Store the answer to step ``step.n`` and the robot's next step, atomically.

        Raises `StepConflict` unless the session waits for exactly step ``step.n``.
        """
        now = time.time()
        with self.writing() as db:
            cur = db.execute(
                "UPDATE sessions SET step = step + 1, previous_state = ?, action = ?, state = ?, "
                "updated = ? WHERE id = ? AND step = ?",
                (int(pending.previous_state), int(pending.action), int(pending.state), now,
                 session_id, int(step.n)),
            )
            if cur.rowcount == 0:
                self._raise_conflict(db, session_id, step.n)
            db.execute(INSERT_STEP, step_row(session_id, step))
            return self.get(session_id)  # read in the transaction: if it fails, nothing is stored

    def move(self, session_id: str, expected_step: int, pending: Pending) -> SessionRecord:
        """Replace the pending step without answering it (the robot was asked to show its
        goal). Counts the show; `StepConflict` if a step was answered meanwhile."""
        with self.writing() as db:
            cur = db.execute(
                "UPDATE sessions SET previous_state = ?, action = ?, state = ?, shows = shows + 1, "
                "updated = ? WHERE id = ? AND step = ?",
                (int(pending.previous_state), int(pending.action), int(pending.state), time.time(),
                 session_id, int(expected_step)),
            )
            if cur.rowcount == 0:
                self._raise_conflict(db, session_id, expected_step)
            return self.get(session_id)

    def undo(self, session_id: str, expected_step: int) -> SessionRecord:
        """Withdraw the latest answer (step ``expected_step - 1``): delete it, with its
        recording, and make its move pending again, in one transaction. `StepConflict` unless
        the session has answered exactly ``expected_step`` steps; `NothingToUndo` at step 0."""
        with self.writing() as db:
            row = db.execute("SELECT step FROM sessions WHERE id = ?" + self.backend.for_update,
                             (session_id,)).fetchone()
            if row is None:
                raise SessionNotFound(session_id)
            if int(row[0]) != int(expected_step):
                raise StepConflict(session_id, expected=int(row[0]), given=int(expected_step))
            if expected_step == 0:
                raise NothingToUndo(session_id)
            n = int(expected_step) - 1
            prev, action, state = db.execute(
                "SELECT previous_state, action, state FROM steps WHERE session_id = ? AND n = ?",
                (session_id, n),
            ).fetchone()
            db.execute("DELETE FROM steps WHERE session_id = ? AND n = ?", (session_id, n))
            db.execute(
                "UPDATE sessions SET step = ?, previous_state = ?, action = ?, state = ?, "
                "updated = ? WHERE id = ?",
                (n, int(prev), int(action), int(state), time.time(), session_id),
            )
            return self.get(session_id)

    def steps(self, session_id: str, since: int = 0) -> list[StepRecord]:
        """Every answered step from number ``since`` on, in order (without the recordings'
        bytes)."""
        with self.reading() as db:
            self.get(session_id)
            found = db.execute(
                f"SELECT {STEP_COLUMNS} FROM steps WHERE session_id = ? AND n >= ? ORDER BY n",
                (session_id, int(since)),
            ).fetchall()
        try:
            return [rows.step(r) for r in found]
        except ValueError as exc:
            raise self.unreadable(session_id, exc) from exc

    def unreadable(self, session_id: str, reason) -> StoreUnusable:
        """The error for a session whose stored steps no longer read back as steps."""
        return StoreUnusable(
            f"Session '{session_id}' in {self.path} cannot be read back ({reason}); nothing was "
            "changed. Restore the file from a backup, or delete this session to go on teaching "
            "the others."
        )

    def history(self, session_id: str) -> list[tuple[int, float, float | None]]:
        """``(n, confidence, secret_p)`` after every answered step, in order."""
        with self.reading() as db:
            found = db.execute(
                "SELECT n, confidence, secret_p FROM steps WHERE session_id = ? ORDER BY n",
                (session_id,),
            ).fetchall()
        return [(int(n), float(c), p) for n, c, p in found]

    def last_confidences(self, owner: int | None = None) -> dict[str, float]:
        """Each session's confidence after its last answered step (sessions with steps only)."""
        where, args = _owned(owner, "sessions.owner")
        with self.reading() as db:
            found = db.execute(
                "SELECT s.session_id, s.confidence FROM steps s JOIN sessions ON sessions.id = "
                "s.session_id WHERE s.n = sessions.step - 1" + where, args
            ).fetchall()
        return {sid: float(c) for sid, c in found}

    def audio(self, session_id: str, n: int) -> tuple[bytes, str]:
        """The recording of step ``n`` exactly as uploaded, and its content type."""
        with self.reading() as db:
            self.get(session_id)
            row = db.execute(
                "SELECT audio, audio_type FROM steps WHERE session_id = ? AND n = ?",
                (session_id, int(n)),
            ).fetchone()
        if row is None:
            raise StepNotFound(session_id, n)
        if row[0] is None:
            raise NoRecording(session_id, n)
        return bytes(row[0]), row[1] or "application/octet-stream"

    def recordings(self, session_id: str) -> dict[int, bytes]:
        """Every recording of a session by step number (for export)."""
        with self.reading() as db:
            self.get(session_id)
            found = db.execute(
                "SELECT n, audio FROM steps WHERE session_id = ? AND audio IS NOT NULL ORDER BY n",
                (session_id,),
            ).fetchall()
        return {int(n): bytes(a) for n, a in found}

    # --- instruction models ---------------------------------------------------------------

    def save_model(self, *, frame: str, model: dict, source_session: str | None,
                   goal: int | None, owner: int | None = None) -> int:
        """Keep an instruction model (JSON-serialisable dict) for reuse; returns its id."""
        with self.writing() as db:
            return _insert_model(db, frame, model, source_session, goal, owner)

    def model(self, model_id: int) -> dict:
        """A saved model: ``{"id", "frame", "goal", "source_session", "model"}``."""
        with self.reading() as db:
            row = db.execute(
                "SELECT id, frame, goal, source_session, model FROM instruction_models WHERE id = ?",
                (int(model_id),),
            ).fetchone()
        if row is None:
            raise ModelNotFound(model_id)
        return {"id": row[0], "frame": row[1], "goal": row[2], "source_session": row[3],
                "model": json.loads(row[4])}

    # --- import ---------------------------------------------------------------------------

    def insert_imported(self, *, record: SessionRecord, steps: list[NewStep],
                        model: dict | None) -> SessionRecord:
        """Store a whole session read from an archive in one transaction (new id and owner
        given by the caller in ``record``). ``model``: the instruction model it reused, if any."""
        with self.writing() as db:
            model_id = None
            if model is not None:
                model_id = _insert_model(db, record.frame, model["model"],
                                         model.get("source_session"), model.get("goal"),
                                         record.owner)
            p = record.pending
            db.execute(
                f"INSERT INTO sessions ({SESSION_COLUMNS}) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (record.id, record.name, record.frame, record.modality, record.seed,
                 record.start_state, opt_int(record.secret_goal), record.reused_from, model_id,
                 record.step, p.previous_state, p.action, p.state, record.shows, record.created,
                 time.time(), record.action_selection, opt_int(record.owner)),
            )
            db.executemany(INSERT_STEP, [step_row(record.id, s) for s in steps])
        return self.get(record.id)

    def exists(self, session_id: str) -> bool:
        with self.reading() as db:
            return db.execute(
                "SELECT 1 FROM sessions WHERE id = ?", (session_id,)
            ).fetchone() is not None

    # --- helpers --------------------------------------------------------------------------

    @staticmethod
    def _raise_conflict(db, session_id: str, given: int):
        row = db.execute("SELECT step FROM sessions WHERE id = ?", (session_id,)).fetchone()
        if row is None:
            raise SessionNotFound(session_id)
        raise StepConflict(session_id, expected=int(row[0]), given=int(given))


def _insert_model(db, frame: str, model: dict, source_session: str | None,
                  goal, owner: int | None) -> int:
    return int(db.execute(
        "INSERT INTO instruction_models (source_session, goal, frame, model, created, owner) "
        "VALUES (?, ?, ?, ?, ?, ?) RETURNING id",
        (source_session, opt_int(goal), frame, json.dumps(model), time.time(), opt_int(owner)),
    ).fetchone()[0])
