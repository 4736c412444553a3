"""webui/sessions-dialog.js: the new-session dialog offers the robot's ways of choosing its moves
(from /api/config) and the session is started with the one chosen."""

from __future__ import annotations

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
