"""A teacher's own state-changing routes (import, delete all my data, my settings, sign out,
...) are not attacks, but they must leave every other teacher's things as they were: carol
runs each of them, and everything alice can read is then byte for byte the same."""

from __future__ import annotations

from tests.security.catalogue import Victim, calls
from tests.security.conftest import PASSWORD
from tests.server.conftest import BASE_URL, new_session

PUBLIC = {"POST /api/auth/sign-in", "POST /api/auth/link", "POST /api/auth/sign-up",
          "POST /api/auth/token"}


def _alices_view(world) -> list:
    a, sid = world.alice.client, world.alice.session["id"]
    return [a.get("/api/sessions").json(), a.get(f"/api/sessions/{sid}").json(),
            a.get(f"/api/sessions/{sid}/steps").json(),
            a.get(f"/api/sessions/{sid}/steps/0/audio").content,
            a.get(f"/api/sessions/{world.alice.spare['id']}").json()]


def test_a_teachers_own_routes_leave_another_teachers_things_alone(world):
    from fastapi.testclient import TestClient

    world.app.state.service.store.accounts.add("carol", "teacher", PASSWORD)
    carol = TestClient(world.app, base_url=BASE_URL)
    carol.headers["Origin"] = BASE_URL
    assert carol.post("/api/auth/sign-in", json={"name": "carol", "password": PASSWORD}).status_code == 200
    own = new_session(carol, seed=9, name="carol's")
    archive = carol.get(f"/api/sessions/{own['id']}/export").content
    word = world.alice.client.get(f"/api/sessions/{world.alice.session['id']}/steps/0/audio").content
    before = _alices_view(world)
    mine = [c for c in calls(world.app, Victim("carol", own, word, archive))
            if c.changes and not c.aims and c.method != "WS" and c.name not in PUBLIC]
    mine.sort(key=lambda c: c.name == "POST /api/auth/sign-out")  # signing out last
    assert {"DELETE /api/me/data", "POST /api/sessions/import"} <= {c.name for c in mine}
    for call in mine:
        r = carol.request(call.method, call.url, **call.kwargs)
        assert r.status_code < 500, (call.name, r.text)
        assert _alices_view(world) == before, call.name
    carol.close()
