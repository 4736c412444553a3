"""webui/sessions-dialog.js and goal-picker.js: the new-session dialog offers the robot's ways of
choosing its moves (from /api/config) and starts the session with the one chosen; the goal
picker says what each click did."""

from __future__ import annotations

import re

import httpx
import pytest

from tests.webui.pages import session_of, start_session

pytestmark = pytest.mark.browser


def test_the_dialog_offers_each_action_selection_with_the_default_checked_and_uses_the_choice(
    live_server, browser_without_mic, open_page
):
    config = httpx.get(f"{live_server.url}/api/config").json()
    page, log = open_page(browser_without_mic, scene=False)
    choices = page.locator("input[name=action_selection]")
    assert sorted(choices.evaluate_all("els => els.map(e => e.value)")) == sorted(config["action_selections"])
    checked = page.locator("input[name=action_selection]:checked").get_attribute("value")
    assert checked == config["default_action_selection"]
    other = next(s for s in config["action_selections"] if s != checked)
    page.locator(f"input[name=action_selection][value={other}]").check()
    session_id = start_session(page, scene=False)
    assert session_of(live_server, session_id)["action_selection"] == other
    assert log.errors == []


def test_the_goal_picker_says_what_each_click_did_and_the_session_gets_that_goal(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    page.get_by_label("Pick the arrangement you will teach").check()
    page.get_by_role("button", name="blue", exact=True).click()
    page.get_by_role("button", name=re.compile(r"Put the blue cube on position 1 ")).click()
    assert page.locator("#picker-said").inner_text() == "Blue is now on position 1, on red."
    page.get_by_role("button", name="Put the arm at position 3").click()
    assert page.locator("#picker-said").inner_text() == "The arm ends over position 3."
    assert "arm at 3; 1: blue on red; 2: green" in page.locator("#picker-preview").inner_text()
    session_id = start_session(page, scene=False)
    goal = session_of(live_server, session_id)["secret_goal"]
    assert (goal["arm"], goal["held"], goal["stacks"]) == (2, None, [["red", "blue"], ["green"], [], []])
    assert log.errors == []
