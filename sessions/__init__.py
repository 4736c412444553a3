"""Sessions: durable storage of teaching sessions (SQLite), the only package that does SQL.

`SessionStore` keeps, in one SQLite file in the data directory, every session, every answered
step (states, action, the recording as uploaded, its signal, the button, the time) and the
instruction models saved for reuse, each with the account that owns it; `accounts` keeps the
accounts, their sign-in tokens and the participant links in the same file. `archive` turns one session into a zip and back. The
exceptions in `errors` are the interface's failure cases; the server maps them to 4xx.

Nothing here knows about learning: states and actions are integers, signals float arrays.
"""

from parlance.sessions.accounts import ROLES, Accounts, Link, User
from parlance.sessions.errors import (
    AccountError, ArchiveError, LinkNotFound, ModelNotFound, NoRecording, NothingToUndo,
    SessionError, SessionNotFound, StepConflict, StepNotFound, StoreUnusable, UnknownAccount,
)
from parlance.sessions.records import NewStep, Pending, SessionRecord, StepRecord
from parlance.sessions.schema import SCHEMA_VERSION
from parlance.sessions.store import SessionStore

__all__ = [
    "ROLES", "Accounts", "Link", "User", "AccountError", "LinkNotFound", "UnknownAccount",
    "ArchiveError", "ModelNotFound", "NoRecording", "NothingToUndo", "SessionError", "SessionNotFound",
    "StepConflict", "StepNotFound", "StoreUnusable", "NewStep", "Pending", "SessionRecord", "StepRecord",
    "SCHEMA_VERSION", "SessionStore",
]
