"""Every route × every attacker (issue 22, item 7): another teacher, an outsider, forged,
expired, revoked, tampered, oversized and malformed credentials, another site's page with the
victim's cookie (CSRF) and a rebinding page (a foreign Host). For each case: refused, 0
changed bytes in the store, no 5xx, and a sentence saying why. Routes come from the app
(tests/security/catalogue.py), so a route added later is attacked too.

Run with ``-s`` to see the matrix (routes × attackers: cases, accepted, 5xx, changed)."""

from __future__ import annotations

import secrets
import time
from collections import defaultdict

import pytest
from starlette.testclient import WebSocketDenialResponse
from starlette.websockets import WebSocketDisconnect

from tests.security.catalogue import Call, Victim, calls
from tests.security.conftest import EVIL, World
from tests.server.conftest import BASE_URL

PUBLIC = {"GET /api/config", "POST /api/auth/sign-in", "POST /api/auth/link",
          "POST /api/auth/sign-up", "POST /api/auth/token"}
"""The routes anyone may call (the page's settings and the ways to sign in). Every other route
is attacked as one that needs a credential."""
COOKIE = "parlance_session"
MISSING = "as for a missing id"
"""Alice's id named in a body (reuse_from): the same answer as for an id nobody has."""
OWN = "own"
"""A teacher's request about their own things (sign out, delete my data, import, ...): not an
attack on alice, and it changes the store; test_own_routes.py checks it leaves alice alone."""
MATRIX: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0, 0, 0]))


def _victim(world: World) -> Victim:
    archive = world.alice.client.get(f"/api/sessions/{world.alice.spare['id']}/export").content
    return Victim("alice", world.alice.session, _word(world), archive)


def _word(world: World) -> bytes:
    return world.alice.client.get(f"/api/sessions/{world.alice.session['id']}/steps/0/audio").content


def _send(world: World, call: Call, headers: dict, cookies: dict):
    """(status, message) of one call from a client that sends only ``headers``/``cookies``."""
    client = world.bare()
    client.cookies.clear()
    for k, v in cookies.items():
        client.cookies.set(k, v)
    try:
        if call.method == "WS":
            url = "ws://" + headers.get("Host", "127.0.0.1") + call.url
            try:
                with client.websocket_connect(url, headers=headers):
                    return 101, ""
            except WebSocketDenialResponse as denied:
                return denied.status_code, denied.json().get("detail", "")
            except WebSocketDisconnect as closed:
                # 1013: the relay was reached (the scene is off here): access was granted.
                return (101 if closed.code == 1013 else 403), closed.reason
        r = client.request(call.method, call.url, headers=headers, **call.kwargs)
        try:
            data = r.json() if r.content else {}
        except ValueError:
            data = {}
        message = data.get("detail", "") if isinstance(data, dict) else ""
        return r.status_code, message if isinstance(message, str) else str(message)
    finally:
        client.cookies.clear()


def _attack(world: World, attacker: str, headers_of, expected) -> list[str]:
    """Sends every route as ``attacker``; returns the failures (empty: all refused well)."""
    victim = _victim(world)
    marks = [world.alice.session["id"], world.alice.spare["id"], "alice's secret task"]
    failures = []
    for call in calls(world.app, victim):
        want = expected(call)
        if want == OWN:
            continue
        headers, cookies = headers_of(call)
        before = world.digest()
        status, message = _send(world, call, headers, cookies)
        changed = world.digest() != before
        if want == MISSING:
            nobody = _with_id(call, victim.session["id"], "0000deadbeef")
            status_missing, message_missing = _send(world, nobody, headers, cookies)
            want = {status_missing} - set(range(200, 400))
            if message.replace(victim.session["id"], "0000deadbeef") != message_missing:
                failures.append(f"{call.name}: {message!r} tells alice's id from a missing one")
        row = MATRIX[call.name][attacker]
        row[0] += 1
        row[1] += status < 400 and want is not None and status not in want
        row[2] += status >= 500
        row[3] += changed
        if want is None:  # a public route: may answer, but shows and changes nothing of alice's
            if status >= 500 or changed:
                failures.append(f"{call.name}: {status} changed={changed}")
            continue
        if status not in want or changed or (status >= 400 and len(message.split()) < 3):
            failures.append(f"{call.name}: {status} (want {sorted(want)}) changed={changed} "
                            f"message={message!r}")
    # Nothing an attacker read named alice's sessions.
    return failures + _leaks(world, attacker, headers_of, marks, victim)


def _leaks(world, attacker, headers_of, marks, victim) -> list[str]:
    found = []
    for call in calls(world.app, victim):
        if call.method != "GET" or call.aims:
            continue
        headers, cookies = headers_of(call)
        client = world.bare()
        for k, v in cookies.items():
            client.cookies.set(k, v)
        body = client.get(call.url, headers=headers).text
        client.cookies.clear()
        found += [f"{call.name} shows {m!r} to {attacker}" for m in marks if m in body]
    return found


def _with_id(call: Call, old: str, new: str) -> Call:
    import json

    kwargs = json.loads(json.dumps(call.kwargs, default=lambda b: b.hex()).replace(old, new))
    return Call(call.method, call.template, call.url.replace(old, new), kwargs, call.aims,
                call.protected)


def _bearer(token):
    return lambda call: ({"Authorization": f"Bearer {token}"}, {})


def _cookie(value, origin=BASE_URL):
    return lambda call: ({"Origin": origin}, {COOKIE: value})


def _refused_as_stranger(call: Call):
    """No credential that works: 401 (a websocket: refused before it opens)."""
    if call.name in PUBLIC:
        return None
    return {401, 403} if call.method == "WS" else {401}


def _refused_as_other_teacher(call: Call):
    """Another teacher's id is the 404 of a missing one (never a 403 that says it exists);
    a researcher's route is a 403; a route of one's own is not an attack (see leaks)."""
    if call.name in PUBLIC:
        return None
    if not call.aims:
        if "study" in call.template:
            return {403}
        return {200} if call.method == "GET" else OWN
    if call.method == "WS":
        return {403}
    if "{session_id}" in call.template:
        return {404}
    return MISSING  # as for an id that does not exist


@pytest.fixture(scope="module")
def credentials(world):
    accounts = world.app.state.service.store.accounts
    alice_id = accounts.by_name("alice").id
    expired = accounts.issue(alice_id, "api", lifetime=0.05)
    revoked = accounts.issue(alice_id, "api", lifetime=3600)
    accounts.revoke(revoked)
    time.sleep(0.1)
    tampered = world.alice.token[:-1] + ("A" if world.alice.token[-1] != "A" else "B")
    return {"expired": expired, "revoked": revoked, "tampered": tampered}


STRANGERS = {
    "outsider": lambda w, c: (lambda call: ({}, {})),
    "forged token": lambda w, c: _bearer(secrets.token_urlsafe(32)),
    "forged cookie": lambda w, c: _cookie(secrets.token_urlsafe(32)),
    "expired token": lambda w, c: _bearer(c["expired"]),
    "revoked token": lambda w, c: _bearer(c["revoked"]),
    "tampered token": lambda w, c: _bearer(c["tampered"]),
    "tampered cookie": lambda w, c: _cookie(c["tampered"]),
    "oversized token": lambda w, c: _bearer("a" * 100_000),
    "oversized cookie": lambda w, c: _cookie("a" * 4000),
    "malformed: Bearer alone": lambda w, c: (lambda call: ({"Authorization": "Bearer"}, {})),
    "malformed: Basic": lambda w, c: (lambda call: ({"Authorization": "Basic YWxpY2U6cHc="}, {})),
    "malformed: two tokens": lambda w, c: _bearer(f"{w.alice.token} {w.alice.token}"),
    "malformed: latin-1 bytes": lambda w, c: (lambda call: ({"Authorization": b"Bearer \xe9\xff\x00"}, {})),
}


@pytest.mark.parametrize("attacker", list(STRANGERS))
def test_no_credential_that_is_not_a_teachers_own_opens_any_route(world, credentials, attacker):
    failures = _attack(world, attacker, STRANGERS[attacker](world, credentials),
                       _refused_as_stranger)
    assert failures == []


@pytest.mark.parametrize("how", ["token", "cookie"])
def test_another_teacher_reaches_none_of_alices_ids_on_any_route(world, how):
    bob = world.bob
    headers_of = _bearer(bob.token) if how == "token" else _cookie(bob.cookie)
    assert _attack(world, f"bob ({how})", headers_of, _refused_as_other_teacher) == []


def test_another_sites_page_with_alices_cookie_is_refused_on_every_route(world):
    """CSRF: the browser adds alice's cookie to whatever another site's page sends."""
    def headers_of(call):
        if call.changes:
            return {"Origin": EVIL}, {COOKIE: world.alice.cookie}
        return ({"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "cors", "Origin": EVIL},
                {COOKIE: world.alice.cookie})
    assert _attack(world, "CSRF (alice's cookie)", headers_of, lambda call: {403}) == []


def test_a_rebinding_page_with_alices_cookie_is_refused_on_every_route(world):
    """DNS rebinding: evil.example now resolves to 127.0.0.1; its page is same-origin with
    itself, so the browser sends Host and Origin evil.example (and a cookie set for it)."""
    def headers_of(call):
        return {"Host": "evil.example", "Origin": "http://evil.example"}, {COOKIE: world.alice.cookie}
    assert _attack(world, "rebinding (foreign Host)", headers_of, lambda call: {403}) == []


def test_alice_herself_reads_every_route_the_attacks_aimed_at(world):
    """The control: the requests the attackers sent are the right ones (alice gets them)."""
    victim = _victim(world)
    for call in calls(world.app, victim):
        if call.method == "GET" and call.aims:
            r = world.alice.client.get(call.url)
            assert r.status_code == 200, (call.name, r.text)


def test_print_the_matrix(world):
    """Routes × attackers: cases, accepted, 5xx, changed stores (run the module with -s)."""
    by_attacker: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    print(f"\n{'route':50s} attackers cases accepted 5xx changed")
    for route in sorted(MATRIX):
        cells = list(MATRIX[route].items())
        total = [sum(c[i] for _, c in cells) for i in range(4)]
        for attacker, c in cells:
            by_attacker[attacker] = [t + x for t, x in zip(by_attacker[attacker], c)]
        print(f"{route:50s} {len(cells):9d} {total[0]:5d} {total[1]:8d} {total[2]:3d} {total[3]:7d}")
    print(f"\n{'attacker':28s} routes accepted 5xx changed")
    for attacker, (n, acc, err, ch) in sorted(by_attacker.items()):
        print(f"{attacker:28s} {n:6d} {acc:8d} {err:3d} {ch:7d}")
    totals = [sum(c[i] for c in by_attacker.values()) for i in range(4)]
    print("all: cases {}, accepted {}, 5xx {}, changed {}".format(*totals))
    assert totals[0] > 0 and totals[1:] == [0, 0, 0]


def test_every_route_but_the_public_ones_says_in_the_schema_that_it_needs_a_credential(world):
    """So /docs shows the lock, and this suite attacks a new route as a protected one."""
    victim = _victim(world)
    loose = [c.name for c in calls(world.app, victim)
             if c.method != "WS" and c.name not in PUBLIC and not c.protected]
    assert loose == []
