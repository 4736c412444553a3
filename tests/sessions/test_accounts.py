"""Accounts, tokens, participant links (sessions/accounts.py) and what the store's queries do
with an owner (sessions/store.py)."""

from __future__ import annotations

import time

import pytest

from parlance.sessions import AccountError, LinkNotFound, SessionNotFound, SessionStore
from parlance.sessions.accounts import token_hash
from tests.sessions.test_store import make, step
from parlance.sessions import Pending


def test_a_password_is_stored_only_as_an_argon2_hash_and_checks_out(store):
    ada = store.accounts.add("ada", password="correct horse")
    assert ada.role == "teacher" and ada.has_password
    with store.reading() as db:
        (stored,) = db.execute("SELECT password_hash FROM users").fetchone()
    assert stored.startswith("$argon2id$") and "correct horse" not in stored
    assert store.accounts.check_password("ada", "correct horse") == ada
    assert store.accounts.check_password("ada", "wrong horse") is None
    assert store.accounts.check_password("nobody", "correct horse") is None


def test_names_are_unique_roles_known_and_passwords_long_enough(store):
    store.accounts.add("ada", password="12345678")
    with pytest.raises(AccountError, match="already an account"):
        store.accounts.add("ada", password="12345678")
    with pytest.raises(AccountError, match="not a role"):
        store.accounts.add("bob", role="admin")
    with pytest.raises(AccountError, match="at least 8"):
        store.accounts.add("bob", password="short")
    with pytest.raises(AccountError, match="without spaces"):
        store.accounts.add("bo b")
    assert [u.name for u in store.accounts.list()] == ["ada"]


def test_a_token_is_kept_only_as_its_hash_and_signs_in_until_revoked_or_expired(store):
    ada = store.accounts.add("ada")
    token = store.accounts.issue(ada.id, "api")
    with store.reading() as db:
        rows = db.execute("SELECT hash FROM tokens").fetchall()
    assert rows == [(token_hash(token),)] and token not in rows[0][0]
    assert store.accounts.identify(token) == ada
    assert store.accounts.identify(token + "x") is None
    store.accounts.revoke(token)
    assert store.accounts.identify(token) is None
    brief = store.accounts.issue(ada.id, "cookie", lifetime=0.05)
    assert store.accounts.identify(brief) == ada
    time.sleep(0.1)
    assert store.accounts.identify(brief) is None


def test_a_participant_link_signs_in_its_participant_until_it_is_revoked(store):
    ra = store.accounts.add("ra", role="researcher")
    other = store.accounts.add("rb", role="researcher")
    link, token = store.accounts.create_link(ra.id, label="P1 tablet")
    participant = store.accounts.follow_link(token)
    assert participant.role == "participant" and participant.name == link.participant
    cookie = store.accounts.issue(participant.id, "cookie")
    assert store.accounts.links(ra.id) == [link] and store.accounts.links(other.id) == []
    with pytest.raises(LinkNotFound):  # another researcher's link is not found
        store.accounts.revoke_link(link.id, other.id)
    revoked = store.accounts.revoke_link(link.id, ra.id)
    assert revoked.revoked is not None
    assert store.accounts.follow_link(token) is None
    assert store.accounts.identify(cookie) is None  # signed out too


def test_another_owners_session_is_not_found_and_lists_are_per_owner(store):
    ada, bob = store.accounts.add("ada"), store.accounts.add("bob")
    a = make(store, owner=ada.id)
    b = make(store, owner=bob.id)
    assert a.owner == ada.id and a.name == b.name == "Session 1"
    assert store.get(a.id, owner=ada.id) == a
    with pytest.raises(SessionNotFound) as missing:
        store.get("no-such-id", owner=bob.id)
    with pytest.raises(SessionNotFound) as foreign:
        store.get(a.id, owner=bob.id)
    assert str(foreign.value) == str(missing.value).replace("no-such-id", a.id)
    assert [r.id for r in store.list(ada.id)] == [a.id]
    assert [r.id for r in store.list()] == [a.id, b.id]  # no owner: everyone's (a researcher)
    store.record_step(a.id, step(0), Pending(10, 2, 10))
    assert store.last_confidences(bob.id) == {} and set(store.last_confidences(ada.id)) == {a.id}


def test_delete_owned_removes_every_session_and_model_of_that_owner_only(store):
    ada, bob = store.accounts.add("ada"), store.accounts.add("bob")
    a = make(store, owner=ada.id)
    store.record_step(a.id, step(0, audio=b"RIFF-ada"), Pending(10, 2, 10))
    model = store.save_model(frame="feedback", model={"k": 1}, source_session=a.id, goal=3,
                             owner=ada.id)
    make(store, owner=ada.id, reused_from=a.id, reused_model_id=model)
    b = make(store, owner=bob.id)
    assert len(store.delete_owned(ada.id)) == 2
    assert [r.id for r in store.list()] == [b.id]
    with store.reading() as db:
        assert db.execute("SELECT COUNT(*) FROM instruction_models").fetchone() == (0,)
        assert db.execute("SELECT COUNT(*) FROM steps").fetchone() == (0,)


def test_a_deleted_recording_is_nowhere_in_the_data_dir(tmp_path):
    """secure_delete zeroes the freed pages and the checkpoint truncates the -wal file
    (SQLite's file; PostgreSQL's files are the database server's business)."""
    store = SessionStore(tmp_path / "data").open()
    ada = store.accounts.add("ada")
    marker = b"PARLANCE-SECRET-VOICE-" * 2000  # 44 kB: overflow pages, like a real recording
    keep = make(store, owner=ada.id)
    store.record_step(keep.id, step(0, audio=b"RIFF-kept"), Pending(10, 2, 10))
    for i in range(3):
        gone = make(store, owner=ada.id)
        store.record_step(gone.id, step(0, audio=marker + bytes([i])), Pending(10, 2, 10))
        store.checkpoint() if i == 1 else None  # some copies in the file, some in the WAL
        store.delete(gone.id)
    files = [p for p in store.data_dir.iterdir() if p.is_file()]
    assert files and all(b"PARLANCE-SECRET-VOICE" not in p.read_bytes() for p in files)
    assert store.audio(keep.id, 0)[0] == b"RIFF-kept"
    store.close()
