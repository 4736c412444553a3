"""Faults of the store and the data directory: a clear message naming the path and what to do,
a non-zero exit where the server cannot start, and not a byte of existing data changed
(sessions/store.py, server/teaching/learners.py, server/cli/serve.py)."""

from __future__ import annotations

import hashlib
import sqlite3
import subprocess
import sys

import pytest

from parlance.server.cli.process import free_port
from parlance.sessions import Pending, SessionStore
from tests.server.conftest import answer, new_session, snapshot
from tests.sessions.test_store import make, step


def checksums(data_dir) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(data_dir.iterdir()) if p.is_file()}


@pytest.mark.parametrize("method, path, body", [
    ("GET", "/api/sessions/nope", None), ("PATCH", "/api/sessions/nope", {"name": "x"}),
    ("DELETE", "/api/sessions/nope", None), ("GET", "/api/sessions/nope/steps", None),
    ("POST", "/api/sessions/nope/goal", None), ("GET", "/api/sessions/nope/export", None),
    ("POST", "/api/sessions/nope/undo", {"step": 1}),
])
def test_a_request_for_an_unknown_session_allocates_nothing(client, method, path, body):
    service = client.app.state.service
    for i in range(50):
        r = client.request(method, path.replace("nope", f"nope{i}"), json=body)
        assert r.status_code == 404, r.text
    assert len(service.locks) == 0 and len(service.learners) == 0


def test_a_full_disk_refuses_the_answer_with_a_message_and_stores_nothing_of_it(client, word):
    s = new_session(client, seed=1)
    s = answer(client, s, button="correct", audio=word).json()
    before = snapshot(client, s["id"])
    db = client.app.state.service.store._db
    pages = db.execute("PRAGMA page_count").fetchone()[0]
    db.execute(f"PRAGMA max_page_count={pages}")  # SQLite's own "database or disk is full"
    r = answer(client, s, button="wrong", audio=word)
    assert r.status_code == 503, r.text
    detail = r.json()["detail"]
    assert "full" in detail and "parlance.sqlite3" in detail and "Free some disk space" in detail
    assert snapshot(client, s["id"]) == before
    db.execute("PRAGMA max_page_count=1073741823")  # space freed: the same answer goes through
    assert answer(client, s, button="wrong", audio=word).json()["step"] == s["step"] + 1


def test_a_stored_signal_that_no_longer_reads_back_is_a_message_naming_the_file_and_session(
        client, word, tmp_path):
    broken = new_session(client, seed=2)
    broken = answer(client, broken, button="correct", audio=word).json()
    fine = answer(client, new_session(client, seed=3), button="wrong", audio=word).json()
    store = client.app.state.service.store
    store._db.execute("UPDATE steps SET signal = ? WHERE session_id = ?", (b"\x01" * 13, broken["id"]))
    store._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    client.app.state.service.learners.forget(broken["id"])  # as after a restart
    sums = checksums(store.data_dir)
    r = client.get(f"/api/sessions/{broken['id']}")
    assert r.status_code == 503
    detail = r.json()["detail"]
    assert broken["id"] in detail and str(store.path) in detail and "delete this session" in detail
    assert client.get(f"/api/sessions/{fine['id']}").status_code == 200  # the others go on
    assert checksums(store.data_dir) == sums
    assert client.delete(f"/api/sessions/{broken['id']}").status_code == 204


def _stored_sessions(data_dir) -> None:
    with SessionStore(data_dir) as store:
        for _ in range(3):
            r = make(store)
            for n in range(8):
                r = store.record_step(r.id, step(n, audio=bytes(range(256)) * 200), Pending(10, 2, 10))


def _serve(data_dir) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "parlance.server.cli", "serve", "--no-scene", "--port", str(free_port()),
         "--data-dir", str(data_dir)], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("damage", ["truncated", "overwritten", "not sqlite"])
def test_serve_refuses_a_damaged_sessions_file_naming_it_and_changes_not_a_byte(tmp_path, damage):
    data = tmp_path / "data"
    _stored_sessions(data)
    path = data / "parlance.sqlite3"
    content = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(content[: len(content) // 2])
    elif damage == "overwritten":
        path.write_bytes(content[:4096] + b"\xff" * 8192 + content[4096 + 8192:])
    else:
        path.write_bytes(b"these are not the sessions you are looking for\n" * 100)
    sums = checksums(data)
    done = _serve(data)
    assert done.returncode == 1, done.stderr
    assert str(path) in done.stderr and "damaged" in done.stderr and "backup" in done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert checksums(data) == sums


def test_serve_refuses_a_data_dir_it_cannot_write_saying_what_to_do(tmp_path):
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("a file where the data directory should be")
    done = _serve(blocker / "data")
    assert done.returncode == 1
    assert f"{blocker / 'data'}" in done.stderr and "--data-dir" in done.stderr
    assert "Traceback" not in done.stderr
    assert blocker.read_text() == "a file where the data directory should be"


def test_a_store_that_cannot_write_its_directory_says_so_before_touching_the_file(tmp_path, monkeypatch):
    """Permissions cannot be tested as root; the probe's error is injected instead."""
    import pathlib

    data = tmp_path / "data"
    _stored_sessions(data)
    sums = checksums(data)
    real = pathlib.Path.write_bytes

    def refuse(self, content):
        if self.name.startswith(".parlance-write-test"):
            raise PermissionError(13, "Permission denied")
        return real(self, content)

    monkeypatch.setattr(pathlib.Path, "write_bytes", refuse)
    from parlance.sessions import StoreUnusable

    with pytest.raises(StoreUnusable, match="Cannot write to the data directory .*Permission denied"):
        SessionStore(data).open()
    assert checksums(data) == sums
    assert sqlite3.connect(data / "parlance.sqlite3").execute("SELECT COUNT(*) FROM steps").fetchone()[0] == 24
