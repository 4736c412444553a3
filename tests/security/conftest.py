"""The attacker's world: one app (auth on, as `parlance serve` runs it, the scene off), two
teachers (alice, the victim, and bob) with taught sessions and recordings, an outsider, and a
digest of everything the store holds, to show that an attack changed nothing.

The digest reads the database's *content* through a read-only connection (every table's rows,
sorted) rather than the file's bytes: with SQLite's write-ahead log, the bytes of
``parlance.sqlite3`` and its ``-wal`` move when a checkpoint copies pages, without any row
changing, and a committed write may sit in the ``-wal`` only. Every other file of the data dir
is hashed by its bytes.
"""

from __future__ import annotations

import hashlib
import sqlite3
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from parlance.server.http.app import create_app
from parlance.server.settings import Settings
from tests.server.conftest import BASE_URL, answer, database, new_session, word  # noqa: F401 (fixtures)

PASSWORD = "correct horse battery staple"
EVIL = "http://evil.example"


@dataclass
class Teacher:
    name: str
    client: TestClient
    """Signed in by password (the sign-in cookie), sending the page's Origin."""
    token: str
    """An API token (Authorization: Bearer)."""
    cookie: str
    session: dict = field(default_factory=dict)
    """A taught session: two answers, one with a recording."""
    spare: dict = field(default_factory=dict)
    """A second session, untouched."""


@dataclass
class World:
    app: object
    data_dir: Path
    alice: Teacher
    bob: Teacher
    outsider: TestClient
    """No credentials at all."""

    def digest(self) -> str:
        return store_digest(self.data_dir)

    def bare(self) -> TestClient:
        """A client that sends nothing by itself (no cookie, no Origin)."""
        return self.outsider


def store_digest(data_dir: Path) -> str:
    """What the data dir holds: the database's rows (read-only, WAL included) and the bytes of
    every other file."""
    h = hashlib.sha256()
    files = sorted(p for p in data_dir.rglob("*") if p.is_file())
    for db in [p for p in files if p.suffix in (".sqlite3", ".db")]:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            tables = [r[0] for r in con.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
            for table in tables:
                rows = sorted(repr(row) for row in con.execute(f'SELECT * FROM "{table}"'))
                h.update(f"{table}:{len(rows)}\n".encode())
                for row in rows:
                    h.update(row.encode())
        finally:
            con.close()
    for p in files:
        if p.suffix not in (".sqlite3", ".db") and not p.name.endswith(("-wal", "-shm", "-journal")):
            h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()


def _teacher(app, name: str, word: bytes, seed: int) -> Teacher:
    accounts = app.state.service.store.accounts
    user = accounts.add(name, "teacher", PASSWORD)
    client = TestClient(app, base_url=BASE_URL)
    client.headers["Origin"] = BASE_URL
    r = client.post("/api/auth/sign-in", json={"name": name, "password": PASSWORD})
    assert r.status_code == 200, r.text
    cookie = client.cookies.get("parlance_session")
    token = accounts.issue(user.id, "api", lifetime=3600, label="security tests")
    session = new_session(client, seed=seed, name=f"{name}'s secret task")
    session = answer(client, session, button="correct", audio=word).json()
    session = answer(client, session, button="wrong").json()
    spare = new_session(client, seed=seed + 1, name=f"{name}'s spare")
    return Teacher(name, client, token, cookie, session, spare)


@pytest.fixture(scope="module")
def world(tmp_path_factory, word):
    data_dir = tmp_path_factory.mktemp("security-data")
    app = create_app(Settings(data_dir=data_dir, warm_up=False))
    with TestClient(app, base_url=BASE_URL) as outsider:  # runs the lifespan once for all
        alice = _teacher(app, "alice", word, 21)
        bob = _teacher(app, "bob", word, 41)
        yield World(app, data_dir, alice, bob, outsider)
        for t in (alice, bob):
            t.client.close()
