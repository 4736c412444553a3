"""The page for people using a screen reader or the keyboard: axe-core (shipped by
axe-playwright-python) finds no serious or critical violation on the landing page, the dialog
with the goal picker open, and a teaching page with answers. The embedded viser scene is viser's
own page and is left out."""

from __future__ import annotations

import pytest

from tests.webui.pages import start_session, wait_step

pytestmark = pytest.mark.browser

SERIOUS = {"serious", "critical"}


def serious_violations(page) -> list[str]:
    from axe_playwright_python.sync_playwright import Axe

    results = Axe().run(page, context={"exclude": [["#scene"]]})
    return [f"{v['id']} ({v['impact']}): {v['help']} — " + "; ".join(n["target"][0] for n in v["nodes"][:3])
            for v in results.response["violations"] if v["impact"] in SERIOUS]


def test_the_landing_page_the_dialog_and_a_teaching_page_have_no_serious_violations(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    page.locator("#sessions-dialog[open]").wait_for()
    assert serious_violations(page) == []  # the landing page: the dialog opens on a first visit
    page.get_by_label("Pick the arrangement you will teach").check()
    assert serious_violations(page) == []
    page.get_by_label("Pick the arrangement you will teach").uncheck()
    start_session(page, modality="both", scene=False)
    page.get_by_role("button", name="Correct").click()
    wait_step(page, 1)
    page.get_by_role("button", name="Wrong").click()
    wait_step(page, 2)
    page.locator("[data-testid=history] tr[data-step='1']").wait_for()
    assert serious_violations(page) == []


def test_a_work_it_out_session_with_its_frame_panel_and_both_frames_buttons_has_no_serious_violations(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    start_session(page, frame="auto", modality="both", scene=False)
    page.get_by_test_id("frame-belief").wait_for()
    assert serious_violations(page) == []
    page.get_by_role("button", name="Left").click()
    wait_step(page, 1)
    assert serious_violations(page) == []
