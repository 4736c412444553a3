"""The browser boundary (server/http/boundary.py): a foreign Host (DNS rebinding) and a foreign
Origin (CSRF) are refused with a sentence and change nothing, CORS stays closed, the pages
carry their security headers; and viser's port is loopback only and silent in a real
`parlance serve` child process."""

from __future__ import annotations

import subprocess
import sys
import time

import httpx
import pytest

from parlance.server.cli.process import free_port, stop_server
from parlance.server.http.boundary import HostNames, PAGE_CSP, SCENE_CSP, split_host
from tests.server.conftest import answer, new_session, snapshot

EVIL = "http://evil.example"
BROWSER = "Mozilla/5.0 (X11; Linux x86_64) Chrome/120.0"


def test_a_foreign_host_is_refused_with_what_to_do_and_the_served_names_pass(client):
    r = client.get("/api/sessions", headers={"Host": "evil.example"})
    assert r.status_code == 403
    assert "DNS rebinding" in r.json()["detail"] and "--allowed-host evil.example" in r.json()["detail"]
    r = client.get("/", headers={"Host": "evil.example:8000"})
    assert r.status_code == 403
    for host in ("127.0.0.1:8000", "localhost:8000", "[::1]:8000", "LOCALHOST", "10.1.2.3:80",
                 "app.localhost:8000"):
        assert client.get("/api/config", headers={"Host": host}).status_code == 200, host


def test_a_rebinding_page_can_neither_read_nor_change_a_session(client):
    s = new_session(client)
    before = snapshot(client, s["id"])
    rebound = {"Host": "evil.example:8000", "Origin": "http://evil.example:8000",
               "User-Agent": BROWSER}
    for method, path in (("GET", f"/api/sessions/{s['id']}"), ("GET", "/api/sessions"),
                         ("DELETE", f"/api/sessions/{s['id']}")):
        r = client.request(method, path, headers=rebound)
        assert r.status_code == 403 and "does not answer to the name" in r.json()["detail"]
    assert snapshot(client, s["id"]) == before


def test_names_the_server_answers_to():
    names = HostNames("parlance.lab.example", (".study.example", "tablet"))
    assert all(map(names.allows, ["parlance.lab.example", "localhost", "a.study.example",
                                  "study.example", "tablet", "192.168.1.5", "::1", "x.localhost"]))
    assert not any(map(names.allows, ["evil.example", "lab.example", "evilstudy.example",
                                      "localhost.evil.example"]))
    assert HostNames("127.0.0.1", ("*",)).allows("anything.example")
    assert split_host("[::1]:8000") == ("::1", 8000) and split_host("h:x")[1] == -1


def test_a_cross_site_multipart_answer_is_refused_and_changes_nothing(client):
    """The issue's curl: a multipart POST is a "simple" request any page can send."""
    s = new_session(client)
    before = snapshot(client, s["id"])
    r = client.post(f"/api/sessions/{s['id']}/instructions",
                    data={"step": str(s["step"]), "button": "correct"},
                    headers={"Origin": EVIL, "User-Agent": BROWSER})
    assert r.status_code == 403
    assert "cross-site request forgery" in r.json()["detail"] and EVIL in r.json()["detail"]
    assert snapshot(client, s["id"]) == before
    assert answer(client, s, button="correct").status_code == 200  # the page itself may


@pytest.mark.parametrize("headers, says", [
    ({"Origin": "null"}, "another site"),
    ({"Origin": "http://127.0.0.1:9999"}, "another site"),   # another port is another origin
    ({"Origin": "https://127.0.0.1"}, "another site"),       # and another scheme
    ({"Referer": "http://evil.example/page"}, "Referer evil.example"),
    ({"Sec-Fetch-Site": "cross-site"}, "Sec-Fetch-Site"),
    ({"Sec-Fetch-Site": "same-site", "Sec-Fetch-Mode": "cors"}, "Sec-Fetch-Site"),
    ({"User-Agent": BROWSER}, "without an Origin"),
    ({"Cookie": "parlance=x"}, "without an Origin"),
])
def test_every_state_changing_route_refuses_a_request_from_elsewhere(client, headers, says):
    s = new_session(client)
    del client.headers["Origin"]  # the fixture's client is the page, signed in (a cookie)
    before = snapshot(client, s["id"])
    sid = s["id"]
    for method, path, kw in (
        ("POST", "/api/sessions", {"json": {"frame": "feedback"}}),
        ("PATCH", f"/api/sessions/{sid}", {"json": {"name": "x"}}),
        ("DELETE", f"/api/sessions/{sid}", {}),
        ("POST", f"/api/sessions/{sid}/undo", {"json": {"step": 0}}),
        ("POST", f"/api/sessions/{sid}/goal", {}),
        ("POST", f"/api/sessions/{sid}/instructions", {"data": {"step": "0", "button": "wrong"}}),
    ):
        r = client.request(method, path, headers=headers, **kw)
        assert r.status_code == 403, (method, path, r.text)
        assert says in r.json()["detail"]
    assert snapshot(client, s["id"]) == before
    assert len(client.get("/api/sessions").json()) == 1
    client.cookies.clear()  # a script: no cookie, no Origin, a token
    token = client.app.state.identity.url_token
    r = client.post(f"/api/sessions/{sid}/goal", headers={"Authorization": f"Bearer {token}"})
    assert r.status_code == 200


def test_the_pages_own_requests_pass(client):
    own = {"Origin": "http://127.0.0.1", "Sec-Fetch-Site": "same-origin", "Sec-Fetch-Mode": "cors",
           "User-Agent": BROWSER}  # and the sign-in cookie
    r = client.post("/api/sessions", json={"frame": "feedback", "modality": "both", "seed": 1},
                    headers=own)
    assert r.status_code == 201
    assert client.patch(f"/api/sessions/{r.json()['id']}", json={"name": "mine"},
                        headers={"Referer": "http://127.0.0.1/", "User-Agent": BROWSER}).status_code == 200


def test_cors_is_closed(client):
    r = client.options("/api/sessions", headers={"Origin": EVIL, "Access-Control-Request-Method": "POST"})
    assert r.status_code == 403 and "Cross-origin requests are not allowed" in r.json()["detail"]
    r = client.get("/api/sessions", headers={"Origin": EVIL})
    assert not any(k.lower().startswith("access-control-") for k in r.headers)


def test_another_sites_page_may_not_load_the_api_even_as_an_image(client):
    s = new_session(client)
    r = client.get(f"/api/sessions/{s['id']}/export",
                   headers={"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "no-cors",
                            "Sec-Fetch-Dest": "image"})
    assert r.status_code == 403 and "Another site's page" in r.json()["detail"]
    r = client.get(f"/api/sessions/{s['id']}/export",  # a link followed is a navigation
                   headers={"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "navigate"})
    assert r.status_code == 200


def test_every_answer_carries_the_security_headers_and_the_page_a_strict_csp(client):
    page = client.get("/")
    assert page.status_code == 200
    assert page.headers["content-security-policy"] == PAGE_CSP
    assert "'unsafe-inline'" not in PAGE_CSP and "frame-ancestors 'self'" in PAGE_CSP
    for r in (page, client.get("/api/config"), client.get("/api/sessions/nope"),
              client.get("/api/sessions", headers={"Host": "evil.example"})):
        assert r.headers["x-content-type-options"] == "nosniff"
        assert r.headers["referrer-policy"] == "same-origin"
        assert r.headers["x-frame-options"] == "SAMEORIGIN"
        assert "frame-ancestors 'self'" in r.headers["content-security-policy"]
    assert client.get("/scene/").headers["content-security-policy"] == SCENE_CSP
    assert "cdn.jsdelivr.net" in client.get("/docs").headers["content-security-policy"]


def test_the_page_has_no_inline_script_or_style(client):
    html = client.get("/").text
    assert "<style" not in html and " style=" not in html and "javascript:" not in html
    for tag in html.split("<script")[1:]:
        assert 'src="' in tag.split(">")[0] and tag.split(">", 1)[1].startswith("</script")


def test_the_scene_websocket_from_another_origin_or_host_is_refused(client):
    from starlette.testclient import WebSocketDenialResponse

    s = new_session(client)
    del client.headers["Origin"]
    url = f"ws://127.0.0.1/scene/session/{s['id']}"  # (TestClient's default host is refused)
    for headers, says in (({"Origin": EVIL}, "another site"), ({"Host": "evil.example"}, "name"),
                          ({"User-Agent": BROWSER}, "without an Origin")):
        with pytest.raises(WebSocketDenialResponse) as denied:
            with client.websocket_connect(url, headers=headers):
                pass
        assert denied.value.status_code == 403 and says in denied.value.json()["detail"]
    # From the page's own origin the boundary lets it through to the relay, which closes it
    # itself (the scene is off here): no refusal sentence.
    from starlette.websockets import WebSocketDisconnect

    with pytest.raises(WebSocketDisconnect) as closed:
        with client.websocket_connect(url, headers={"Origin": "http://127.0.0.1"}):
            pass
    assert closed.value.code == 1013


def _listening(port: int) -> set[str]:
    """Local addresses listening on ``port`` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            for line in f.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                address, hex_port = local.split(":")
                if state == "0A" and int(hex_port, 16) == port:
                    found.add(address)
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/net/tcp")
def test_visers_port_is_loopback_only_and_silent_even_when_serving_every_interface(tmp_path):
    """A real `parlance serve --host 0.0.0.0`: the app listens everywhere, viser on
    127.0.0.1 only, and viser's banner ("viser ... http://localhost:8080") is not printed."""
    port, viser_port = free_port(), free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "parlance.server.cli", "serve", "--host", "0.0.0.0",
         "--port", str(port), "--viser-port", str(viser_port), "--workers", "0",
         "--data-dir", str(tmp_path / "data")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready = proc.stdout.readline()
        assert f":{port}/" in ready, ready + proc.stderr.read() if proc.poll() is not None else ready
        scene_port = httpx.get(f"http://127.0.0.1:{port}/api/config", timeout=10).json()["viser_port"]
        assert scene_port is not None
        assert _listening(port) == {"00000000"}                  # the app: every interface
        assert _listening(scene_port) == {"0100007F"}            # viser: 127.0.0.1 only
        r = httpx.get(f"http://127.0.0.1:{port}/api/config", headers={"Host": "evil.example"})
        assert r.status_code == 403
    finally:
        stop_server(proc)
        out, err = proc.communicate(timeout=30)
    printed = (ready + out + err).replace(str((tmp_path / "data").resolve()), "DATA")
    assert "viser" not in printed.lower() and str(scene_port) not in printed
    assert "Server stopped" not in printed
