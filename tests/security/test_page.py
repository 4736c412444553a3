"""The page in a real Chromium, signed in as alice (her sign-in cookie), on a server where bob
teaches too: it lists, opens and shows nothing of bob's, even when its address names his
session."""

from __future__ import annotations

import re

import httpx
import pytest

from tests.webui.conftest import BASE_ARGS, CHROMIUM, LiveServer

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")]

PASSWORD = "correct horse battery staple"


def _teacher(server: LiveServer, name: str) -> tuple[str, dict]:
    server.app.state.service.store.accounts.add(name, "teacher", PASSWORD)
    client = httpx.Client(base_url=server.url, headers={"Origin": server.url})
    r = client.post("/api/auth/sign-in", json={"name": name, "password": PASSWORD})
    assert r.status_code == 200, r.text
    session = client.post("/api/sessions", json={"frame": "feedback", "modality": "both",
                                                 "seed": 5, "name": f"{name}'s secret task"})
    assert session.status_code == 201, session.text
    client.post(f"/api/sessions/{session.json()['id']}/instructions",
                data={"step": "0", "button": "correct"})
    return client.cookies["parlance_session"], session.json()


def test_the_page_signed_in_as_alice_shows_nothing_of_bobs(tmp_path):
    from playwright.sync_api import sync_playwright

    with LiveServer(tmp_path / "data") as server, sync_playwright() as p:
        alice_cookie, alice_session = _teacher(server, "alice")
        _, bob_session = _teacher(server, "bob")
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BASE_ARGS)
        context = browser.new_context()
        context.add_cookies([{"name": "parlance_session", "value": alice_cookie,
                              "url": server.url}])
        context.route(re.compile(r"/scene/\?"), lambda route: route.fulfill(  # no WebGL
            body="<!doctype html><html lang=en><title>3D scene</title></html>",
            content_type="text/html"))
        bodies: list[str] = []
        page = context.new_page()
        page.on("response", lambda r: bodies.append(r.text()) if "/api/" in r.url else None)
        try:
            page.goto(server.url + "/")
            page.wait_for_selector("body[data-ready=true]")
            if not page.locator("#sessions-dialog[open]").count():
                page.get_by_role("button", name="Sessions…").click()
            listed = page.locator("#session-list").inner_text()
            assert "alice's secret task" in listed and "bob" not in listed
            options = page.locator("#reuse-from option").all_inner_texts()
            assert any("alice" in o for o in options) and not any("bob" in o for o in options)
            # An address naming bob's session opens nothing of his.
            page.goto(f"{server.url}/#session={bob_session['id']}")
            page.reload()
            page.wait_for_selector("body[data-ready=true]")
            assert "bob's secret task" not in page.locator("body").inner_text()
            assert page.locator("#teach").is_hidden()
        finally:
            context.close()
            browser.close()
    assert bodies and not any(bob_session["id"] in b or "bob's" in b for b in bodies)
    assert any(alice_session["id"] in b for b in bodies)
