"""A request's time with the database (sessions/budget.py): every store call of a request takes
its wait from one budget, so a database gone away, or one that hangs, gets the request refused
within the budget however many calls it makes, and a refused call changes nothing. SQLite never
waits on a network and ignores the budget. These are behaviour checks with generous bounds,
not benchmarks."""

from __future__ import annotations

import time

import psycopg
import pytest

from parlance.sessions import Pending, SessionStore, StoreUnusable
from parlance.sessions.budget import budget

from tests.sessions.test_store import make, step


def _backend(store) -> str:
    return store.backend.name


def test_a_spent_budget_refuses_on_postgresql_and_changes_nothing_sqlite_ignores_it(store):
    r = make(store)
    r = store.record_step(r.id, step(0), Pending(10, 2, 10))
    with budget(0.0):
        if _backend(store) == "sqlite":
            assert store.record_step(r.id, step(1), Pending(10, 1, 11)).step == 2
            return
        with pytest.raises(StoreUnusable, match="nothing was stored"):
            store.record_step(r.id, step(1), Pending(10, 1, 11))
    assert store.get(r.id).step == 1 and len(store.steps(r.id)) == 1


def test_a_statement_that_hangs_is_cancelled_within_the_budget_and_stores_nothing(
        postgres_cluster):
    """A row locked by another transaction: the answer's UPDATE waits for it until what is left
    of the budget is spent, then is cancelled (statement timeout), and its transaction rolled
    back. The connection's timeout is back to the default for the next request."""
    url = postgres_cluster.create_schema()
    with SessionStore("unused", database=url) as store:
        r = make(store)
        with psycopg.connect(url, autocommit=True) as other, other.transaction():
            other.execute("SELECT step FROM sessions WHERE id = %s FOR UPDATE", (r.id,))
            t0 = time.monotonic()
            with budget(1.0), pytest.raises(StoreUnusable, match="did not answer in time"):
                store.record_step(r.id, step(0), Pending(10, 2, 10))
            took = time.monotonic() - t0
        assert took < 1.0 + 1.5, took
        assert store.get(r.id).step == 0 and store.steps(r.id) == []
        with budget(4.0), store.reading() as db:
            assert db.execute("SHOW statement_timeout").fetchone()[0] == "4s"
        assert store.record_step(r.id, step(0), Pending(10, 2, 10)).step == 1


def test_a_request_on_a_stopped_database_is_refused_within_its_budget_then_nothing_is_lost(
        postgres_cluster, capfd):
    """Stop the cluster (as a crash): a request making several store calls gets its refusal
    within its budget in all, with the store's message; the store reconnects by itself once
    the database is back, and every step acknowledged before is there."""
    url = postgres_cluster.create_schema()
    with SessionStore("unused", database=url) as store:
        r = make(store)
        for n in range(3):
            r = store.record_step(r.id, step(n), Pending(10, 2, 10))
        postgres_cluster.stop("immediate")
        try:
            t0 = time.monotonic()
            refused = 0
            with budget(2.0):
                for _ in range(5):  # each call would have waited its own timeout
                    try:
                        store.get(r.id)
                    except StoreUnusable as exc:
                        assert "cannot be reached" in str(exc) and "nothing was stored" in str(exc)
                        refused += 1
            took = time.monotonic() - t0
            assert refused == 5
            assert took < 2.0 + 1.5, took  # the budget, and one probe for the reason
            t0 = time.monotonic()
            with budget(4.0), pytest.raises(StoreUnusable):  # known down: refused at once
                store.get(r.id)
            assert time.monotonic() - t0 < 4.0
        finally:
            postgres_cluster.start()
        deadline = time.monotonic() + 20
        while True:
            try:
                with budget(4.0):
                    again = store.get(r.id)
                break
            except StoreUnusable:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        assert again.step == 3 and [s.n for s in store.steps(r.id)] == [0, 1, 2]
        assert store.record_step(r.id, step(3), Pending(10, 2, 10)).step == 4
    said = capfd.readouterr().err
    assert "cannot be reached" in said and "is reachable again" in said


def test_a_connection_the_database_hung_up_on_is_not_used_even_when_just_returned(
        postgres_cluster, monkeypatch):
    """A process that did not see the database go (another server, a worker) holds connections
    returned a moment before the restart. With the idle check out of the way (CHECK_IDLE_S
    made an hour), only the socket tells them apart: the first read after the restart must
    succeed, not answer 503 (a fresh-clone CI run at 6338bfd did, through another server)."""
    from parlance.sessions.backends import postgres

    url = postgres_cluster.create_schema()
    monkeypatch.setattr(postgres, "CHECK_IDLE_S", 3600.0)
    with SessionStore("unused", database=url) as store:
        r = store.record_step(make(store).id, step(0), Pending(10, 2, 10))
        postgres_cluster.stop("immediate")   # nothing of this store asks while it is down
        postgres_cluster.start()             # its old backends, and their sockets, are gone
        with budget(4.0):
            assert store.get(r.id).step == 1
        assert [s.n for s in store.steps(r.id)] == [0]
