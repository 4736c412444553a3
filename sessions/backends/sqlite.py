"""The embedded backend: one SQLite file (WAL mode) in the data directory, one connection
behind a lock (SQLite serialises writers anyway, and every operation takes well under a
millisecond: a commit writes the WAL file without an fsync, `sessions.schema.SYNCHRONOUS`).
Writers take the file's write lock at BEGIN (``BEGIN IMMEDIATE``), so a read inside a write
transaction is already locked: no row locks are needed."""

from __future__ import annotations

import pathlib
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from parlance.sessions.errors import SessionError, StoreUnusable
from parlance.sessions.schema import DATABASE_NAME, advice, check_usable, set_up, transaction


class SQLiteBackend:
    name = "sqlite"
    for_update = ""
    """What a SELECT that must lock the rows it reads ends with (nothing here, see above)."""
    session_order = "created, rowid"

    def __init__(self, data_dir: pathlib.Path):
        self.data_dir = pathlib.Path(data_dir)
        self.path = self.data_dir / DATABASE_NAME
        self.location = str(self.path)
        self._lock = threading.RLock()
        self._conn: sqlite3.Connection | None = None

    def open(self) -> None:
        """Open (creating or migrating) the file. A damaged file, a directory that cannot be
        written and a full disk raise `StoreUnusable` naming the path and what to do; a file
        that is refused is not written to."""
        check_usable(self.data_dir, self.path)
        try:
            conn = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        except sqlite3.Error as exc:
            raise StoreUnusable(f"Cannot open {self.path}: {exc}. Check that the data "
                                "directory exists and can be written, or use another "
                                "--data-dir.") from exc
        try:
            set_up(conn, self.path)
        except BaseException as exc:
            conn.close()
            if isinstance(exc, sqlite3.Error) and not isinstance(exc, SessionError):
                raise StoreUnusable(advice(self.path, exc)) from exc
            raise
        self._conn = conn

    @property
    def is_open(self) -> bool:
        return self._conn is not None

    def close(self) -> None:
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    @property
    def conn(self) -> sqlite3.Connection:
        if self._conn is None:
            raise RuntimeError("the session store is not open")
        return self._conn

    @contextmanager
    def read(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            yield self.conn

    @contextmanager
    def write(self) -> Iterator[sqlite3.Connection]:
        """One transaction; a full disk (or a file gone bad meanwhile) becomes `StoreUnusable`
        and the transaction is rolled back, so nothing of it is stored."""
        try:
            with self._lock, transaction(self.conn) as conn:
                yield conn
        except sqlite3.Error as exc:
            raise StoreUnusable(advice(self.path, exc)) from exc

    def checkpoint(self) -> None:
        """Copy the WAL into the file and truncate it, so that pages a delete zeroed are zero
        in the file and their old contents are not left in the -wal file. Another connection
        reading meanwhile (a worker replaying) can keep the WAL alive until its read ends:
        SQLite then checkpoints as much as it can, and the next checkpoint finishes."""
        with self.read() as db:
            db.execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchone()

    def schema_version(self) -> int:
        with self.read() as db:
            return db.execute("PRAGMA user_version").fetchone()[0]
