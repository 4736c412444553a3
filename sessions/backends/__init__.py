"""Where the sessions are stored: one SQLite file in the data directory (the default, embedded)
or a PostgreSQL database that several servers share. `sessions.store.SessionStore` writes the
same SQL to either; a backend gives it connections, transactions, the schema (created or
migrated from `sessions.schema`'s one versioned SQL) and the messages for its failures.

The SQL differences are all in `sessions.backends.postgres` (placeholders, column types, the
schema version's home, row locks); SQLite's SQL is the reference.
"""

from __future__ import annotations

import os
import pathlib

POSTGRES_SCHEMES = ("postgresql://", "postgres://")
DATABASE_ENV = "PARLANCE_DATABASE_URL"
"""The environment variable `parlance serve` reads when ``--database`` is not given."""


def is_postgres(url: str | None) -> bool:
    return bool(url) and url.startswith(POSTGRES_SCHEMES)


def backend_for(data_dir: str | os.PathLike, database: str | None = None, **options):
    """The SQLite file in ``data_dir``, or the PostgreSQL database at ``database``."""
    if database:
        if not is_postgres(database):
            raise ValueError(f"'{database}' is not a PostgreSQL URL (postgresql://USER@HOST/"
                             "DATABASE); without --database the sessions are stored in SQLite "
                             "in the data directory.")
        from parlance.sessions.backends.postgres import PostgresBackend

        return PostgresBackend(database, **options)
    from parlance.sessions.backends.sqlite import SQLiteBackend

    return SQLiteBackend(pathlib.Path(data_dir))
