"""webui/account.js: the page signs in through the token of its address (and drops it from the
address bar), shows a sign-in form without one, says who is signed in, and deletes a session or
all of one's data after asking; another teacher's sessions never show."""

from __future__ import annotations

import httpx
import pytest

from tests.webui.pages import start_session

pytestmark = pytest.mark.browser


def test_the_printed_url_signs_in_and_its_token_leaves_the_address_bar(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    assert "token" not in page.url
    assert page.get_by_test_id("account-name").inner_text() == "Signed in as owner"
    assert page.locator("#sign-in").is_hidden()
    assert log.errors == []


def test_without_a_token_the_page_asks_to_sign_in_and_a_password_signs_in(
    live_server, browser_without_mic
):
    accounts = live_server.app.state.service.store.accounts
    if "ada" not in {u.name for u in accounts.list()}:
        accounts.add("ada", password="ada's long password")
    theirs = httpx.post(f"{live_server.url}/api/sessions", headers=live_server.headers,
                        json={"frame": "feedback", "modality": "buttons", "name": "Owner only"})
    assert theirs.status_code == 201
    context = browser_without_mic.new_context()
    context.set_default_timeout(60_000)
    page = context.new_page()
    try:
        page.goto(live_server.url + "/")
        page.wait_for_selector("#sign-in:not([hidden])")
        assert "?token=" in page.locator("#sign-in-help").inner_text()  # a loopback server
        page.get_by_label("Name").fill("ada")
        page.get_by_label("Password").fill("wrong password")
        page.get_by_role("button", name="Sign in", exact=True).click()
        page.wait_for_selector("#error:not([hidden])")
        assert "Wrong name or password" in page.locator("#error-text").inner_text()
        page.get_by_label("Password").fill("ada's long password")
        page.get_by_role("button", name="Sign in", exact=True).click()
        page.wait_for_selector("body[data-ready=true]")
        assert page.get_by_test_id("account-name").inner_text() == "Signed in as ada"
        names = page.locator("#session-list .s-name").all_inner_texts()
        assert "Owner only" not in names  # the owner's session is not ada's to see
    finally:
        context.close()


def test_delete_this_session_and_delete_all_my_data_ask_first_then_delete(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    first = start_session(page, modality="buttons", scene=False)
    answers = []
    page.on("dialog", lambda d: (answers.append(d.message), d.dismiss() if len(answers) == 1
                                 else d.accept()))
    page.get_by_role("button", name="Delete this session…").click()  # dismissed: kept
    assert httpx.get(f"{live_server.url}/api/sessions/{first}",
                     headers=live_server.headers).status_code == 200
    page.get_by_role("button", name="Delete this session…").click()  # accepted
    page.wait_for_selector("#sessions-dialog[open]")
    assert httpx.get(f"{live_server.url}/api/sessions/{first}",
                     headers=live_server.headers).status_code == 404
    start_session(page, modality="buttons", scene=False)
    page.get_by_role("button", name="Delete all my data…").click()
    page.wait_for_function("document.getElementById('message').textContent.startsWith('Deleted')")
    assert "cannot be undone" in answers[-1]
    assert httpx.get(f"{live_server.url}/api/sessions", headers=live_server.headers).json() == []
    assert log.errors == []
