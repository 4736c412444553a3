"""Sign-in and ownership through the HTTP API (server/auth/, server/http/access.py,
server/http/auth_routes.py): an outsider gets 401 on every route but the public ones, another
teacher gets the 404 of a missing session on every route that names one, and nothing of theirs
changes."""

from __future__ import annotations

import re
import warnings

import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from parlance.server.http.app import create_app
from parlance.server.settings import Settings
from tests.server.conftest import BASE_URL, account_client, answer, new_session, snapshot

PUBLIC = {"/api/config", "/api/auth/sign-in", "/api/auth/link", "/api/auth/sign-up",
          "/api/auth/token"}


def routes(app) -> list[tuple[str, str]]:
    """(method, path) of every route in the OpenAPI schema."""
    return [(method.upper(), path) for path, item in app.openapi()["paths"].items()
            for method in item if method in ("get", "post", "patch", "delete", "put")]


def fill(path: str, session_id: str) -> str:
    return re.sub(r"\{n\}", "0", re.sub(r"\{link_id\}", "1", path.replace("{session_id}", session_id)))


def test_every_route_but_the_public_ones_tells_an_outsider_to_sign_in(client, word):
    s = new_session(client)
    answer(client, s, button="correct", audio=word)
    before = snapshot(client, s["id"])
    outsider = TestClient(client.app, base_url=BASE_URL)
    checked = 0
    for method, path in routes(client.app):
        if path in PUBLIC:
            continue
        r = outsider.request(method, fill(path, s["id"]))
        assert r.status_code == 401, (method, path, r.text)
        assert "Sign in" in r.json()["detail"] and r.headers["www-authenticate"] == "Bearer"
        checked += 1
    assert checked >= 20
    assert outsider.get("/api/config").status_code == 200
    assert snapshot(client, s["id"]) == before


def test_another_teachers_session_is_a_404_with_the_message_of_a_missing_one_on_every_route(
        client, word):
    s = new_session(client)
    answer(client, s, button="correct", audio=word)
    before = snapshot(client, s["id"])
    bob = account_client(client.app, "bob")
    checked = 0
    for method, path in routes(client.app):
        if "{session_id}" not in path:
            continue
        theirs = bob.request(method, fill(path, s["id"]), data={"step": "1", "button": "wrong"}
                             if path.endswith("/instructions") else None,
                             json={"step": 1} if path.endswith("/undo") else
                             {"name": "mine now"} if method == "PATCH" else None)
        missing = bob.request(method, fill(path, "000000000000"))
        assert theirs.status_code == 404, (method, path, theirs.text)
        assert theirs.json()["detail"] == missing.json()["detail"].replace(
            "000000000000", s["id"]), (method, path)
        checked += 1
    assert checked >= 10
    assert bob.get("/api/sessions").json() == []
    assert snapshot(client, s["id"]) == before


def test_a_session_of_another_teacher_cannot_be_reused_and_reads_as_missing(client, word):
    s = new_session(client)
    answer(client, s, button="correct", audio=word)
    bob = account_client(client.app, "bob")
    theirs = bob.post("/api/sessions", json={"frame": "feedback", "modality": "words",
                                             "reuse_from": s["id"]})
    missing = bob.post("/api/sessions", json={"frame": "feedback", "modality": "words",
                                              "reuse_from": "000000000000"})
    assert theirs.status_code == missing.status_code == 422
    assert theirs.json()["detail"] == missing.json()["detail"].replace("000000000000", s["id"])


def test_an_imported_session_belongs_to_the_importer(client, word):
    s = new_session(client)
    answer(client, s, button="correct", audio=word)
    archive = client.get(f"/api/sessions/{s['id']}/export").content
    bob = account_client(client.app, "bob")
    mine = bob.post("/api/sessions/import", files={"archive": ("s.zip", archive, "application/zip")})
    assert mine.status_code == 201
    assert [x["id"] for x in bob.get("/api/sessions").json()] == [mine.json()["id"]]
    assert client.get(f"/api/sessions/{mine.json()['id']}").status_code == 404


def test_signing_in_sets_an_httponly_lax_cookie_and_a_wrong_password_signs_in_no_one(client):
    client.app.state.service.store.accounts.add("ada", password="correct horse")
    browser = TestClient(client.app, base_url=BASE_URL)
    wrong = browser.post("/api/auth/sign-in", json={"name": "ada", "password": "wrong horse"})
    unknown = browser.post("/api/auth/sign-in", json={"name": "eve", "password": "wrong horse"})
    assert wrong.status_code == unknown.status_code == 401
    assert wrong.json() == unknown.json() and "set-cookie" not in wrong.headers
    r = browser.post("/api/auth/sign-in", json={"name": "ada", "password": "correct horse"})
    assert r.status_code == 200 and r.json()["name"] == "ada" and r.json()["role"] == "teacher"
    cookie = r.headers["set-cookie"].lower()
    assert "httponly" in cookie and "samesite=lax" in cookie and "secure" not in cookie
    assert browser.get("/api/me").json()["name"] == "ada"
    assert browser.post("/api/auth/sign-out").status_code == 204
    assert browser.get("/api/me").status_code == 401  # the cookie's token is revoked


def test_the_cookie_is_secure_under_tls(client):
    client.app.state.service.store.accounts.add("ada", password="correct horse")
    browser = TestClient(client.app, base_url="https://127.0.0.1")
    r = browser.post("/api/auth/sign-in", json={"name": "ada", "password": "correct horse"})
    assert "secure" in r.headers["set-cookie"].lower()


def test_a_script_gets_an_api_token_and_sends_it_as_bearer(client):
    client.app.state.service.store.accounts.add("ada", password="correct horse")
    anon = TestClient(client.app, base_url=BASE_URL)
    r = anon.post("/api/auth/token", data={"username": "ada", "password": "correct horse"})
    assert r.status_code == 200 and r.json()["token_type"] == "bearer"
    bearer = {"Authorization": f"Bearer {r.json()['access_token']}"}
    assert anon.get("/api/me", headers=bearer).json()["name"] == "ada"
    assert anon.get("/api/me", headers={"Authorization": "Bearer forged"}).status_code == 401
    assert anon.get("/api/me", headers={"Authorization": "Bearer " + "x" * 5000}).status_code == 401
    assert anon.post("/api/auth/token", data={"username": "ada", "password": "nope"}).status_code == 401
    schemes = client.app.openapi()["components"]["securitySchemes"]
    assert {"type": "http", "scheme": "bearer"}.items() <= schemes["API token"].items()


def test_only_a_url_token_can_be_traded_for_a_cookie(client):
    """A script's token or a cookie's value is not a link: it cannot be traded at /link."""
    ada = client.app.state.service.store.accounts.add("ada", password="correct horse")
    api = client.app.state.service.store.accounts.issue(ada.id, "api")
    anon = TestClient(client.app, base_url=BASE_URL)
    assert anon.post("/api/auth/link", json={"token": api}).status_code == 401
    url = client.app.state.identity.url_token
    assert anon.post("/api/auth/link", json={"token": url}).json()["name"] == "owner"


def test_sign_up_only_when_the_owner_allows_it(tmp_path):
    for allowed in (False, True):
        app = create_app(Settings(data_dir=tmp_path / str(allowed), warm_up=False,
                                  allow_sign_up=allowed))
        with TestClient(app, base_url=BASE_URL) as c:
            r = c.post("/api/auth/sign-up", json={"name": "zoe", "password": "a long password"})
            assert r.status_code == (201 if allowed else 403), r.text
            assert c.get("/api/config").json()["auth"]["sign_up"] is allowed
            assert c.get("/api/me").status_code == (200 if allowed else 401)


def test_a_server_on_the_network_prints_no_token_and_needs_a_password(tmp_path):
    app = create_app(Settings(data_dir=tmp_path / "data", warm_up=False, host="0.0.0.0"))
    with TestClient(app, base_url=BASE_URL) as c:
        assert app.state.identity.url_token is None
        assert app.state.service.store.accounts.list() == []  # no owner account made
        assert c.get("/api/sessions").status_code == 401
        assert c.get("/api/config").json()["auth"]["loopback"] is False


def test_a_researcher_reads_and_exports_everyones_sessions_but_teaches_only_their_own(client, word):
    s = new_session(client, name="Owner's")
    answer(client, s, button="correct", audio=word)
    ra = account_client(client.app, "ra", role="researcher")
    listed = ra.get("/api/study/sessions").json()
    assert [(x["id"], x["owner"]) for x in listed] == [(s["id"], "owner")]
    assert ra.get(f"/api/sessions/{s['id']}").status_code == 200
    assert ra.get(f"/api/sessions/{s['id']}/steps/0/audio").content == word
    assert ra.post(f"/api/sessions/{s['id']}/instructions",
                   data={"step": "1", "button": "wrong"}).status_code == 404
    csv = ra.get("/api/study/steps.csv")
    assert csv.status_code == 200 and csv.text.splitlines()[0].startswith("session_id,")
    assert csv.text.splitlines()[1].startswith(f"{s['id']},Owner's,owner,feedback,both")
    zipped = ra.get("/api/study/export")
    import io
    import zipfile
    names = zipfile.ZipFile(io.BytesIO(zipped.content)).namelist()
    assert sorted(names) == sorted([f"owner/{s['id']}.zip", "steps.csv"])
    for path in ("/api/study/sessions", "/api/study/export", "/api/study/steps.csv",
                 "/api/study/links"):
        assert client.get(path).status_code == 403  # a teacher is not a researcher


def test_a_participant_link_signs_in_to_own_sessions_only_until_revoked(client):
    owners = new_session(client)
    ra = account_client(client.app, "ra", role="researcher")
    rb = account_client(client.app, "rb", role="researcher")
    link = ra.post("/api/study/links", json={"label": "P01"}).json()
    token = link["url"].partition("?token=")[2]
    assert link["url"].startswith(BASE_URL) and token
    tablet = TestClient(client.app, base_url=BASE_URL)
    me = tablet.post("/api/auth/link", json={"token": token}).json()
    assert me["role"] == "participant" and me["name"] == link["participant"]
    assert tablet.get("/api/sessions").json() == []
    assert tablet.get(f"/api/sessions/{owners['id']}").status_code == 404
    assert tablet.get("/api/study/sessions").status_code == 403
    mine = new_session(tablet)
    assert [x["owner"] for x in ra.get("/api/study/sessions").json()] == ["owner", me["name"]]
    assert [k["id"] for k in ra.get("/api/study/links").json()] == [link["id"]]
    assert ra.get("/api/study/links").json()[0]["url"] is None  # shown once, never kept
    assert rb.get("/api/study/links").json() == []
    assert rb.delete(f"/api/study/links/{link['id']}").status_code == 404  # not theirs
    assert ra.delete(f"/api/study/links/{link['id']}").json()["revoked"] is not None
    assert tablet.get("/api/sessions").status_code == 401  # signed out
    assert TestClient(client.app, base_url=BASE_URL).post(
        "/api/auth/link", json={"token": token}).status_code == 401
    assert ra.get(f"/api/sessions/{mine['id']}").status_code == 200  # the data stays
    assert ra.delete(f"/api/sessions/{mine['id']}").status_code == 204  # deleted on request


def test_delete_all_my_data_deletes_mine_only(client, word):
    s = new_session(client)
    answer(client, s, button="correct", audio=word)
    reuse = new_session(client, modality="words", reuse_from=s["id"])
    bob = account_client(client.app, "bob")
    kept = new_session(bob)
    r = client.delete("/api/me/data")
    assert r.status_code == 200 and sorted(r.json()["sessions"]) == sorted([s["id"], reuse["id"]])
    assert client.get("/api/sessions").json() == []
    assert client.get(f"/api/sessions/{s['id']}").status_code == 404
    assert [x["id"] for x in bob.get("/api/sessions").json()] == [kept["id"]]
    assert client.get("/api/me").status_code == 200  # the account itself stays


def _data_bytes(data_dir) -> bytes:
    return b"".join(p.read_bytes() for p in data_dir.rglob("*") if p.is_file())


def test_deleting_a_session_leaves_its_recordings_nowhere_in_the_data_dir(client, word):
    data_dir = client.app.state.settings.data_dir
    s = new_session(client)
    answer(client, s, button="correct", audio=word)
    marker = word[len(word) // 2: len(word) // 2 + 64]  # audio bytes, not the FLAC header
    assert marker in _data_bytes(data_dir)
    assert client.delete(f"/api/sessions/{s['id']}").status_code == 204
    assert marker not in _data_bytes(data_dir)


def test_with_keep_audio_off_no_recording_is_stored_and_learning_still_works(
        tmp_path, database, word):
    from tests.server.conftest import signed_in

    app = create_app(Settings(data_dir=tmp_path / "data", warm_up=False, keep_audio=False))
    takes = [database.recordings(w)[i].read_bytes() for w, i in (("good", 0), ("bad", 0),
                                                                  ("good", 1))]
    with signed_in(TestClient(app, base_url=BASE_URL)) as c:
        assert c.get("/api/config").json()["auth"]["keep_audio"] is False
        assert c.get("/api/me").json()["recordings_kept"] is False
        s = new_session(c, modality="words")
        for take in takes:  # real teachers never say a word the same way twice
            s = answer(c, s, audio=take).json()
        assert s["step"] == 3
        steps = c.get(f"/api/sessions/{s['id']}/steps").json()
        assert len(steps) == 3 and not any(x["has_audio"] for x in steps)
        assert c.get(f"/api/sessions/{s['id']}/steps/0/audio").status_code == 404
        stored = _data_bytes(tmp_path / "data")
        assert not any(t[1000:1064] in stored for t in takes)
        reused = new_session(c, modality="words", reuse_from=s["id"])  # the words are reusable
        assert reused["reused_from"] == s["id"]


def test_an_account_may_keep_no_audio_of_its_own(client, word):
    assert client.patch("/api/me", json={"keep_audio": False}).json()["recordings_kept"] is False
    s = new_session(client)
    answer(client, s, audio=word)
    assert client.get(f"/api/sessions/{s['id']}/steps").json()[0]["has_audio"] is False


@pytest.mark.parametrize("path", ["/api/me", "/api/me/data", "/api/auth/sign-out"])
def test_the_account_routes_refuse_an_outsider(client, path):
    outsider = TestClient(client.app, base_url=BASE_URL)
    method = {"/api/me": "GET", "/api/me/data": "DELETE", "/api/auth/sign-out": "POST"}[path]
    assert outsider.request(method, path).status_code == 401
