"""Accounts: who teaches. Users with a role and a password hash, the tokens that sign them in
(a browser's cookie, a script's API token, the URL a loopback server prints), and the
participant links a researcher hands out. They live in the sessions file beside what they own.

Nothing secret is stored as it is: a password is kept as an argon2id hash (argon2-cffi), a
token as the SHA-256 of a `secrets.token_urlsafe` value (32 random bytes: a fast hash is
enough for a value nobody can guess, and lets every request find its token by an index).

Roles: a *teacher* teaches their own sessions; a *researcher* also reads and exports everyone's
and makes participant links; a *participant* is a teacher made by a link, without a password.
"""

from __future__ import annotations

import hashlib
import secrets
import time
from dataclasses import dataclass

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError

from parlance.sessions.errors import AccountError, LinkNotFound, UnknownAccount

ROLES = ("teacher", "researcher", "participant")
SIGN_IN_SECONDS = 14 * 86400
"""A browser stays signed in for two weeks (then signs in again)."""
API_TOKEN_SECONDS = 365 * 86400
"""A script's token lasts a year unless revoked."""
MIN_PASSWORD = 8
MAX_NAME = 64

_HASHER = PasswordHasher()  # argon2id, RFC 9106's low-memory profile (~50 ms, 64 MiB)
_DUMMY = _HASHER.hash("parlance: no such account")
"""Checked against when the name is unknown, so that an unknown name costs as long as a
wrong password (no telling which names exist by timing)."""
_USER = "u.id, u.name, u.role, u.keep_audio, u.password_hash IS NOT NULL"


@dataclass(frozen=True)
class User:
    id: int
    name: str
    role: str
    keep_audio: bool
    """False: this account's recordings are not kept (only their signals)."""
    has_password: bool


@dataclass(frozen=True)
class Link:
    """A participant link: following its URL signs ``participant`` in, until it is revoked."""

    id: int
    participant: str
    label: str | None
    created: float
    revoked: float | None


def token_hash(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "surrogatepass")).hexdigest()


def new_token() -> str:
    return secrets.token_urlsafe(32)


class Accounts:
    """The accounts in a `SessionStore`'s file (same connection, same lock)."""

    def __init__(self, store):
        self._store = store

    # --- users ----------------------------------------------------------------------------

    def add(self, name: str, role: str = "teacher", password: str | None = None) -> User:
        """A new account. The first account made also gets every session and instruction
        model that has no owner yet (those of a data dir from before accounts)."""
        name = _check_name(name)
        if role not in ROLES:
            raise AccountError(f"'{role}' is not a role; use {', '.join(ROLES)}.")
        hashed = None if password is None else _HASHER.hash(_check_password(password))
        with self._store.writing() as db:
            if db.execute("SELECT 1 FROM users WHERE name = ?", (name,)).fetchone():
                raise AccountError(f"There is already an account '{name}'; choose another name.")
            first = db.execute("SELECT COUNT(*) FROM users").fetchone()[0] == 0
            user_id = int(db.execute(
                "INSERT INTO users (name, role, password_hash, keep_audio, created) "
                "VALUES (?, ?, ?, 1, ?) RETURNING id", (name, role, hashed, time.time())
            ).fetchone()[0])
            if first:
                db.execute("UPDATE sessions SET owner = ? WHERE owner IS NULL", (user_id,))
                db.execute("UPDATE instruction_models SET owner = ? WHERE owner IS NULL", (user_id,))
        return self.get(user_id)

    def get(self, user_id: int) -> User:
        with self._store.reading() as db:
            row = db.execute(f"SELECT {_USER} FROM users u WHERE u.id = ?", (user_id,)).fetchone()
        if row is None:
            raise UnknownAccount(str(user_id))
        return _user(row)

    def by_name(self, name: str) -> User:
        with self._store.reading() as db:
            row = db.execute(f"SELECT {_USER} FROM users u WHERE u.name = ?", (name,)).fetchone()
        if row is None:
            raise UnknownAccount(name)
        return _user(row)

    def list(self) -> list[User]:
        with self._store.reading() as db:
            rows = db.execute(f"SELECT {_USER} FROM users u ORDER BY u.id").fetchall()
        return [_user(r) for r in rows]

    def set_password(self, name: str, password: str) -> None:
        hashed = _HASHER.hash(_check_password(password))
        with self._store.writing() as db:
            if db.execute("UPDATE users SET password_hash = ? WHERE name = ?",
                          (hashed, name)).rowcount == 0:
                raise UnknownAccount(name)

    def check_password(self, name: str, password: str) -> User | None:
        """The account if ``password`` is its password, else None (same cost either way)."""
        with self._store.reading() as db:
            row = db.execute("SELECT id, password_hash FROM users WHERE name = ?",
                             (name,)).fetchone()
        hashed = row[1] if row is not None and row[1] else _DUMMY
        try:
            _HASHER.verify(hashed, password)
        except (VerificationError, InvalidHashError):
            return None
        if row is None or hashed is _DUMMY:
            return None
        if _HASHER.check_needs_rehash(hashed):
            self.set_password(name, password)
        return self.get(int(row[0]))

    def set_keep_audio(self, user_id: int, keep: bool) -> User:
        with self._store.writing() as db:
            db.execute("UPDATE users SET keep_audio = ? WHERE id = ?", (int(bool(keep)), user_id))
        return self.get(user_id)

    def loopback_owner(self) -> User:
        """Who the URL printed by a loopback server signs in: the first account that is not
        a participant, made (``owner``, no password) when there is none."""
        with self._store.reading() as db:
            row = db.execute(f"SELECT {_USER} FROM users u WHERE u.role != 'participant' "
                             "ORDER BY u.id LIMIT 1").fetchone()
        if row is not None:
            return _user(row)
        name = "owner"
        while True:
            try:
                return self.add(name)
            except AccountError:  # a participant took the name
                name = f"owner-{secrets.token_hex(2)}"

    # --- tokens ---------------------------------------------------------------------------

    def issue(self, user_id: int, kind: str, lifetime: float | None = None,
              label: str | None = None, token: str | None = None) -> str:
        """A new token of ``kind`` (cookie | api | url) for the account; only its hash is kept,
        so this is the one time it can be read. ``lifetime``: seconds, None until revoked.
        ``token``: a value chosen by the owner of the server (``$PARLANCE_TOKEN``) instead."""
        if token is not None and len(token) < 16:
            raise AccountError("A chosen token needs at least 16 characters.")
        token = token or new_token()
        now = time.time()
        with self._store.writing() as db:
            db.execute("DELETE FROM tokens WHERE expires IS NOT NULL AND expires <= ?", (now,))
            db.execute("INSERT INTO tokens (hash, user_id, kind, label, created, expires) "
                       "VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (hash) DO UPDATE SET "
                       "user_id = excluded.user_id, kind = excluded.kind, label = excluded.label, "
                       "created = excluded.created, expires = excluded.expires",
                       (token_hash(token), user_id, kind, label, now,
                        None if lifetime is None else now + lifetime))
        return token

    def identify(self, token: str, kind: str | None = None) -> User | None:
        """The account a token (of ``kind``, or any) signs in, if it is known and not expired."""
        where, args = ("", ()) if kind is None else (" AND t.kind = ?", (kind,))
        with self._store.reading() as db:
            row = db.execute(
                f"SELECT {_USER} FROM tokens t JOIN users u ON u.id = t.user_id "
                "WHERE t.hash = ? AND (t.expires IS NULL OR t.expires > ?)" + where,
                (token_hash(token), time.time(), *args),
            ).fetchone()
        return None if row is None else _user(row)

    def revoke(self, token: str) -> None:
        with self._store.writing() as db:
            db.execute("DELETE FROM tokens WHERE hash = ?", (token_hash(token),))

    def revoke_all(self, user_id: int, kind: str | None = None) -> int:
        """Sign the account out everywhere (of one kind of token, or all); how many tokens."""
        where, args = ("", ()) if kind is None else (" AND kind = ?", (kind,))
        with self._store.writing() as db:
            return db.execute("DELETE FROM tokens WHERE user_id = ?" + where,
                              (user_id, *args)).rowcount

    # --- participant links ----------------------------------------------------------------

    def create_link(self, created_by: int, label: str | None = None) -> tuple[Link, str]:
        """A new participant (an account of their own) and the token of the link that signs
        them in; the token is not kept, only its hash."""
        token = new_token()
        name = f"participant-{secrets.token_hex(3)}"
        with self._store.writing() as db:
            participant = db.execute(
                "INSERT INTO users (name, role, password_hash, keep_audio, created) "
                "VALUES (?, 'participant', NULL, 1, ?) RETURNING id", (name, time.time())
            ).fetchone()[0]
            link_id = int(db.execute(
                "INSERT INTO participant_links (hash, participant, created_by, label, created) "
                "VALUES (?, ?, ?, ?, ?) RETURNING id",
                (token_hash(token), participant, created_by, label, time.time()),
            ).fetchone()[0])
        return self._link(link_id, created_by), token

    def links(self, created_by: int) -> list[Link]:
        with self._store.reading() as db:
            ids = [r[0] for r in db.execute("SELECT id FROM participant_links WHERE created_by = ? "
                                            "ORDER BY id", (created_by,))]
        return [self._link(i, created_by) for i in ids]

    def revoke_link(self, link_id: int, created_by: int) -> Link:
        """The link stops working and its participant is signed out (their sessions stay)."""
        with self._store.writing() as db:
            row = db.execute("SELECT participant FROM participant_links WHERE id = ? AND "
                             "created_by = ?", (link_id, created_by)).fetchone()
            if row is None:
                raise LinkNotFound(link_id)
            db.execute("UPDATE participant_links SET revoked = COALESCE(revoked, ?) WHERE id = ?",
                       (time.time(), link_id))
            db.execute("DELETE FROM tokens WHERE user_id = ?", (row[0],))
        return self._link(link_id, created_by)

    def follow_link(self, token: str) -> User | None:
        """The participant a link's token signs in, unless the link was revoked."""
        with self._store.reading() as db:
            row = db.execute(f"SELECT {_USER} FROM participant_links l JOIN users u ON u.id = "
                             "l.participant WHERE l.hash = ? AND l.revoked IS NULL",
                             (token_hash(token),)).fetchone()
        return None if row is None else _user(row)

    def _link(self, link_id: int, created_by: int) -> Link:
        with self._store.reading() as db:
            row = db.execute("SELECT l.id, u.name, l.label, l.created, l.revoked FROM "
                             "participant_links l JOIN users u ON u.id = l.participant "
                             "WHERE l.id = ? AND l.created_by = ?", (link_id, created_by)).fetchone()
        if row is None:
            raise LinkNotFound(link_id)
        return Link(int(row[0]), row[1], row[2], float(row[3]), row[4])


def _user(row) -> User:
    return User(id=int(row[0]), name=row[1], role=row[2], keep_audio=bool(row[3]),
                has_password=bool(row[4]))


def _check_name(name: str) -> str:
    name = (name or "").strip()
    if not name or len(name) > MAX_NAME or any(c.isspace() or not c.isprintable() for c in name):
        raise AccountError(f"An account name is 1 to {MAX_NAME} printable characters without "
                           "spaces (e.g. 'ada' or 'ada.lovelace').")
    return name


def _check_password(password: str) -> str:
    if len(password or "") < MIN_PASSWORD:
        raise AccountError(f"A password needs at least {MIN_PASSWORD} characters.")
    return password
