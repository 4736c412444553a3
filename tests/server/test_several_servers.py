"""Two real `parlance serve` processes on one PostgreSQL database (issue 23): either answers any
session, neither serves a belief the other has moved on from, two answers to one step through
both give one 409, and the database going away gives 503s, then recovery, losing nothing
acknowledged (sessions/backends/postgres.py, server/teaching/learners.py's staleness check).

Server A runs its learners in the HTTP process (--workers 0), server B in a worker process
(--workers 1), so both paths to the store are covered. Every request to either carries the
token of the URL that A printed: sign-in state is in the database, so B knows it too.
"""

from __future__ import annotations

import threading
import time

import httpx
import pytest

from parlance.server.cli.process import auth_headers, free_port, server_log, start_server, stop_server
from parlance.server.teaching.service import TeachingService
from parlance.sessions import SessionStore
from tests.server.conftest import assert_same_belief

pytestmark = pytest.mark.slow
HEADERS: dict[str, str] = {}
"""Server A's owner token, for both servers (set by the `servers` fixture)."""


@pytest.fixture(scope="module")
def servers(postgres_cluster, tmp_path_factory):
    url = postgres_cluster.create_database()
    started = []
    try:
        for workers in ("0", "1"):
            port = free_port()
            proc, _ = start_server(tmp_path_factory.mktemp("unused"), port, timeout=180.0,
                                   extra=("--no-scene", "--workers", workers, "--database", url))
            started.append((proc, f"http://127.0.0.1:{port}"))
            HEADERS.update(auth_headers(started[0][0]))
        yield url, started
    finally:
        for proc, _ in started:
            stop_server(proc)


def post(base: str, session: dict, button: str, step: int | None = None) -> httpx.Response:
    step = session["step"] if step is None else step
    return httpx.post(f"{base}/api/sessions/{session['id']}/instructions",
                      data={"step": str(step), "button": button}, headers=HEADERS, timeout=30)


def view(base: str, session_id: str) -> dict:
    r = httpx.get(f"{base}/api/sessions/{session_id}", headers=HEADERS, timeout=30)
    assert r.status_code == 200, r.text
    return r.json()


def assert_same_session(a: dict, b: dict) -> None:
    for key in ("step", "previous_state", "action", "state", "belief_history"):
        assert a[key] == b[key], key
    assert_same_belief(a["belief"], b["belief"])


def replayed(url: str, session_id: str):
    """The belief a fresh learner gets from the stored steps alone."""
    with SessionStore("unused", database=url) as store:
        return TeachingService(store, extractor=None).get(session_id)


def new_session(base: str, seed: int) -> dict:
    r = httpx.post(f"{base}/api/sessions", json={"frame": "feedback", "modality": "buttons",
                                                 "seed": seed}, headers=HEADERS, timeout=30)
    assert r.status_code == 201, r.text
    return r.json()


def test_answers_alternating_between_two_servers_are_never_served_stale(servers):
    url, ((_, a), (_, b)) = servers
    session = new_session(a, seed=11)
    for i in range(10):
        here, there = (a, b) if i % 2 == 0 else (b, a)
        r = post(here, session, "correct" if i % 3 else "wrong")
        assert r.status_code == 200, r.text
        session = r.json()
        assert_same_session(view(there, session["id"]), session)  # the other one noticed
    final = replayed(url, session["id"])
    assert final.step == session["step"] == 10
    assert [g.goal.index for g in final.belief.top] == [g["goal"]["index"] for g in session["belief"]["top"]]
    assert [g.p for g in final.belief.top] == pytest.approx([g["p"] for g in session["belief"]["top"]], rel=1e-6)


def test_an_answer_undone_and_given_again_through_the_other_server_is_noticed(servers):
    _, ((_, a), (_, b)) = servers
    session = new_session(a, seed=12)
    for _ in range(4):
        session = post(a, session, "correct").json()  # A's learner has seen these 4
    r = httpx.post(f"{b}/api/sessions/{session['id']}/undo", json={"step": 4}, headers=HEADERS,
                   timeout=30)
    assert r.status_code == 200, r.text
    again = post(b, r.json(), "wrong").json()  # step 3 again, another answer: 4 steps again
    assert again["step"] == 4
    assert_same_session(view(a, session["id"]), again)


def test_two_answers_to_one_step_through_two_servers_give_one_409(servers):
    _, ((_, a), (_, b)) = servers
    session = new_session(a, seed=13)
    for round_ in range(3):
        barrier = threading.Barrier(2)
        results = []

        def answer(base, button):
            barrier.wait()
            results.append(post(base, session, button))

        threads = [threading.Thread(target=answer, args=(a, "correct")),
                   threading.Thread(target=answer, args=(b, "wrong"))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert sorted(r.status_code for r in results) == [200, 409], [r.text for r in results]
        winner = next(r for r in results if r.status_code == 200).json()
        assert winner["step"] == round_ + 1
        assert_same_session(view(a, session["id"]), winner)
        assert_same_session(view(b, session["id"]), winner)
        session = winner


def test_a_database_restart_gives_503s_in_seconds_then_recovery_and_the_server_says_so(
        servers, postgres_cluster):
    _, ((proc_a, a), (_, b)) = servers
    session = new_session(a, seed=14)
    acknowledged = []
    for i in range(3):
        session = post(a if i % 2 else b, session, "correct").json()
        acknowledged.append(session["step"])
    postgres_cluster.stop("immediate")  # as a crash: the next start replays its WAL
    try:
        for base in (a, b):
            t0 = time.monotonic()
            r = post(base, session, "wrong")
            took = time.monotonic() - t0
            assert r.status_code == 503, r.text
            assert took < 5.0, took
            assert "cannot be reached" in r.json()["detail"]
        r = httpx.get(f"{b}/api/sessions/{session['id']}", headers=HEADERS, timeout=30)
        assert r.status_code == 503 and "try again" in r.json()["detail"]
    finally:
        postgres_cluster.start()
    deadline = time.monotonic() + 20
    while True:  # each server reconnects on its own
        r = post(a, session, "wrong")
        if r.status_code == 200 or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert r.status_code == 200, r.text
    session = r.json()
    assert session["step"] == acknowledged[-1] + 1  # nothing acknowledged lost, nothing doubled
    assert_same_session(view(b, session["id"]), session)
    steps = httpx.get(f"{b}/api/sessions/{session['id']}/steps", headers=HEADERS, timeout=30)
    assert len(steps.json()) == 4
    stop_server(proc_a)  # the last test of the module: read what A said meanwhile
    said = server_log(proc_a, tail=100_000)
    assert "cannot be reached" in said and "answers are refused (503)" in said
    assert "is reachable again" in said and "Traceback" not in said
