"""webui/session-view.js: the teacher's reliability beside the belief, the history's flag on an
answer the robot believes was a mistake (with its undo), and a known button shown as known."""

from __future__ import annotations

import httpx
import pytest

from parlance.learner.planning import optimal_actions
from parlance.learner.world import ACTIONS, default_world
from tests.webui.pages import GOAL, step_count, wait_step

pytestmark = pytest.mark.browser

OPTIMAL = optimal_actions(default_world())


def truthful(session: dict) -> str:
    ok = OPTIMAL[GOAL, session["previous_state"]["index"], ACTIONS.index(session["action"])]
    return "correct" if ok else "wrong"


def test_the_page_shows_the_reliability_and_flags_a_press_the_teacher_got_wrong_on_purpose(
    live_server, browser_without_mic, open_page
):
    # Truthful presses over HTTP until the robot is sure of GOAL (one wrong press then leaves it
    # above 0.9), then the page.
    api = httpx.Client(base_url=live_server.url, timeout=60, headers=live_server.headers)
    session = api.post("/api/sessions", json={"frame": "feedback", "modality": "buttons",
                                              "seed": 5}).json()
    for n in range(150):
        if session["belief"]["confidence"] > 0.99:
            break
        session = api.post(f"/api/sessions/{session['id']}/instructions",
                           data={"step": n, "button": truthful(session)}).json()
    assert session["belief"]["confidence"] > 0.99 and session["belief"]["top"][0]["goal"]["index"] == GOAL

    page, log = open_page(browser_without_mic, f"/#session={session['id']}", scene=False)
    line = page.get_by_test_id("reliability")
    line.wait_for(state="visible")
    agreement = session["belief"]["reliability"]["agreement"]
    assert f"Your answers agree with each other {agreement * 100:.0f}% of the time" in line.inner_text()
    assert page.locator("[data-testid=history] tr.flagged").count() == 0

    n = step_count(page)
    wrong = {"correct": "Wrong", "wrong": "Correct"}[truthful(session)]
    page.get_by_role("button", name=wrong, exact=True).click()
    wait_step(page, n + 1)
    row = page.locator(f"[data-testid=history] tr[data-step='{n}']")
    row.wait_for()
    assert "flagged" in row.get_attribute("class")
    assert "The robot thinks this answer was a mistake" in row.get_by_test_id("mistake-flag").inner_text()
    assert page.locator("[data-testid=history] tr.flagged").count() == 1
    # the press is shown as the known button it is, not as a guess with a percentage
    assert row.locator(".chip").inner_text() == f"{wrong.lower()} (button)"
    after = api.get(f"/api/sessions/{session['id']}").json()["belief"]["reliability"]["agreement"]
    assert after < agreement
    page.wait_for_function(
        "a => document.querySelector('[data-testid=reliability]').dataset.value === String(a)", arg=after)

    row.get_by_role("button", name=f"Undo your answer to step {n + 1}").click()
    wait_step(page, n)
    page.wait_for_function("() => !document.querySelector('[data-testid=history] tr.flagged')")
    assert api.get(f"/api/sessions/{session['id']}").json()["step"] == n
    assert log.errors == []
