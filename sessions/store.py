"""The session store: one SQLite file (WAL mode) holding sessions, steps and instruction models.

Durability: every write is one transaction, committed (WAL, ``synchronous=NORMAL``: see
`sessions.schema.SYNCHRONOUS`) before the method returns, so whatever the server acknowledged
survives the process being killed at any moment (a power cut may lose the latest commits).
Answering a step is a compare-and-set on the session's step counter inside that transaction:
of two answers to the same step, exactly one is stored, the other raises `StepConflict`.

Opening checks the file and creates or migrates its schema (`sessions.schema`).
"""

from __future__ import annotations

import json
import os
import pathlib
import sqlite3
import time
import uuid

import numpy as np

from parlance.sessions.errors import (
    ModelNotFound, NoRecording, NothingToUndo, SessionNotFound, StepConflict, StepNotFound,
    StoreUnusable,
)
from parlance.sessions.backends import backend_for
from parlance.sessions.records import NewStep, Pending, SessionRecord, StepRecord

_SESSION_COLUMNS = (
    "id, name, frame, modality, seed, start_state, secret_goal, reused_from, reused_model_id, "
    "step, previous_state, action, state, shows, created, updated, action_selection"
)
_SELECT_SESSION = (
    _SESSION_COLUMNS + ", (SELECT time FROM steps WHERE session_id = sessions.id AND "
    "n = sessions.step - 1)"
)
"""A session's columns and when its latest step was answered (`SessionRecord.last_answered`)."""
_STEP_COLUMNS = (
    "n, previous_state, action, state, button, signal, audio IS NOT NULL, audio_type, time, "
    "confidence, secret_p"
)


class SessionStore:
    """Sessions in ``data_dir/parlance.sqlite3``. Thread-safe: one connection behind a lock
    (SQLite serialises writers anyway, and every operation here takes well under a
    millisecond: a commit writes the WAL file without an fsync)."""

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
               action_selection: str | None = None) -> SessionRecord:
        """A new session waiting for the answer to step 0 (``pending``)."""
        now = time.time()
        session_id = session_id or uuid.uuid4().hex[:12]
        with self.writing() as db:
            if name is None:
                count = db.execute("SELECT COUNT(*) FROM sessions").fetchone()[0]
                name = f"Session {count + 1}"
            db.execute(
                f"INSERT INTO sessions ({_SESSION_COLUMNS}) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 0, ?, ?, ?, 0, ?, ?, ?)",
                (session_id, name, frame, modality, int(seed), int(start_state), _opt_int(secret_goal),
                 reused_from, reused_model_id, int(pending.previous_state), int(pending.action),
                 int(pending.state), created or now, now, action_selection),
            )
        return self.get(session_id)

    def get(self, session_id: str) -> SessionRecord:
        with self.reading() as db:
            row = db.execute(
                f"SELECT {_SELECT_SESSION} FROM sessions WHERE id = ?", (session_id,)
            ).fetchone()
        if row is None:
            raise SessionNotFound(session_id)
        return _session(row)

    def list(self) -> list[SessionRecord]:
        with self.reading() as db:
            rows = db.execute(
                f"SELECT {_SELECT_SESSION} FROM sessions ORDER BY {self.backend.session_order}"
            ).fetchall()
        return [_session(r) for r in rows]

    def rename(self, session_id: str, name: str) -> SessionRecord:
        with self.writing() as db:
            cur = db.execute("UPDATE sessions SET name = ?, updated = ? WHERE id = ?",
                             (name, time.time(), session_id))
            if cur.rowcount == 0:
                raise SessionNotFound(session_id)
        return self.get(session_id)

    def delete(self, session_id: str) -> None:
        """The session and all its steps. Instruction models learnt in it stay (sessions that
        reused them still replay)."""
        with self.writing() as db:
            cur = db.execute("DELETE FROM sessions WHERE id = ?", (session_id,))
            if cur.rowcount == 0:
                raise SessionNotFound(session_id)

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
            db.execute(
                "INSERT INTO steps (session_id, n, previous_state, action, state, button, signal, "
                "audio, audio_type, time, confidence, secret_p) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                _step_row(session_id, step),
            )
        return self.get(session_id)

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

    def steps(self, session_id: str) -> list[StepRecord]:
        """Every answered step, in order (without the recordings' bytes)."""
        with self.reading() as db:
            self.get(session_id)
            rows = db.execute(
                f"SELECT {_STEP_COLUMNS} FROM steps WHERE session_id = ? ORDER BY n", (session_id,)
            ).fetchall()
        try:
            return [_step(r) for r in rows]
        except ValueError as exc:
            raise self.unreadable(session_id, exc) from exc

    def unreadable(self, session_id: str, reason) -> StoreUnusable:
        """The error for a session whose stored steps no longer read back as steps."""
        return StoreUnusable(
            f"Session '{session_id}' in {self.location} cannot be read back ({reason}); nothing was "
            "changed. Restore the file from a backup, or delete this session to go on teaching "
            "the others."
        )

    def history(self, session_id: str) -> list[tuple[int, float, float | None]]:
        """``(n, confidence, secret_p)`` after every answered step, in order."""
        with self.reading() as db:
            rows = db.execute(
                "SELECT n, confidence, secret_p FROM steps WHERE session_id = ? ORDER BY n",
                (session_id,),
            ).fetchall()
        return [(int(n), float(c), p) for n, c, p in rows]

    def last_confidences(self) -> dict[str, float]:
        """Each session's confidence after its last answered step (sessions with steps only)."""
        with self.reading() as db:
            rows = db.execute(
                "SELECT s.session_id, s.confidence FROM steps s JOIN sessions ON sessions.id = "
                "s.session_id WHERE s.n = sessions.step - 1"
            ).fetchall()
        return {sid: float(c) for sid, c in rows}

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
            rows = db.execute(
                "SELECT n, audio FROM steps WHERE session_id = ? AND audio IS NOT NULL ORDER BY n",
                (session_id,),
            ).fetchall()
        return {int(n): bytes(a) for n, a in rows}

    # --- instruction models ---------------------------------------------------------------

    def save_model(self, *, frame: str, model: dict, source_session: str | None,
                   goal: int | None) -> int:
        """Keep an instruction model (JSON-serialisable dict) for reuse; returns its id."""
        with self.writing() as db:
            cur = db.execute(
                "INSERT INTO instruction_models (source_session, goal, frame, model, created) "
                "VALUES (?, ?, ?, ?, ?) RETURNING id",
                (source_session, _opt_int(goal), frame, json.dumps(model), time.time()),
            )
            return int(cur.fetchone()[0])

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
        """Store a whole session read from an archive in one transaction (new id given by the
        caller in ``record``). ``model``: the instruction model it reused, if any."""
        with self.writing() as db:
            model_id = None
            if model is not None:
                cur = db.execute(
                    "INSERT INTO instruction_models (source_session, goal, frame, model, created) "
                    "VALUES (?, ?, ?, ?, ?) RETURNING id",
                    (model.get("source_session"), _opt_int(model.get("goal")), record.frame,
                     json.dumps(model["model"]), time.time()),
                )
                model_id = int(cur.fetchone()[0])
            p = record.pending
            db.execute(
                f"INSERT INTO sessions ({_SESSION_COLUMNS}) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (record.id, record.name, record.frame, record.modality, record.seed,
                 record.start_state, _opt_int(record.secret_goal), record.reused_from, model_id,
                 record.step, p.previous_state, p.action, p.state, record.shows, record.created,
                 time.time(), record.action_selection),
            )
            db.executemany(
                "INSERT INTO steps (session_id, n, previous_state, action, state, button, signal, "
                "audio, audio_type, time, confidence, secret_p) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [_step_row(record.id, s) for s in steps],
            )
        return self.get(record.id)

    def exists(self, session_id: str) -> bool:
        with self.reading() as db:
            return db.execute(
                "SELECT 1 FROM sessions WHERE id = ?", (session_id,)
            ).fetchone() is not None

    # --- helpers --------------------------------------------------------------------------

    @staticmethod
    def _raise_conflict(db: sqlite3.Connection, session_id: str, given: int):
        row = db.execute("SELECT step FROM sessions WHERE id = ?", (session_id,)).fetchone()
        if row is None:
            raise SessionNotFound(session_id)
        raise StepConflict(session_id, expected=int(row[0]), given=int(given))


def _opt_int(value) -> int | None:
    return None if value is None else int(value)


def _session(row) -> SessionRecord:
    (sid, name, frame, modality, seed, start, secret, reused_from, model_id, step, prev, action,
     state, shows, created, updated, action_selection, last_answered) = row
    return SessionRecord(
        id=sid, name=name, frame=frame, modality=modality, seed=int(seed), start_state=int(start),
        secret_goal=secret, reused_from=reused_from, reused_model_id=model_id, step=int(step),
        pending=Pending(int(prev), int(action), int(state)), shows=int(shows),
        created=float(created), updated=float(updated), action_selection=action_selection,
        last_answered=None if last_answered is None else float(last_answered),
    )


def _signal_blob(signal: np.ndarray | None) -> bytes | None:
    if signal is None:
        return None
    return np.ascontiguousarray(signal, dtype="<f8").tobytes()


def _step_row(session_id: str, s: NewStep) -> tuple:
    return (session_id, int(s.n), int(s.previous_state), int(s.action), int(s.state), s.button,
            _signal_blob(s.signal), s.audio, s.audio_type, float(s.time), float(s.confidence),
            None if s.secret_p is None else float(s.secret_p))


def _step(row) -> StepRecord:
    """A stored step; ValueError (naming the step) if its signal is not a vector of numbers."""
    n, prev, action, state, button, signal, has_audio, audio_type, t, conf, secret_p = row
    if signal is not None and (not isinstance(signal, bytes) or len(signal) % 8 or not signal):
        raise ValueError(f"the signal of step {n} is damaged")
    return StepRecord(
        n=int(n), previous_state=int(prev), action=int(action), state=int(state), button=button,
        signal=None if signal is None else np.frombuffer(signal, dtype="<f8").copy(),
        has_audio=bool(has_audio), audio_type=audio_type, time=float(t), confidence=float(conf),
        secret_p=secret_p,
    )
