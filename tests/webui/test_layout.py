"""webui/style.css: the page on a phone (390 x 844) and on a laptop (1280 x 800): nothing wider
than the screen; on the phone the scene, the robot's move, speak and the known buttons come first,
in the first screen, and the belief follows below."""

from __future__ import annotations

import pytest

from tests.webui.pages import start_session

pytestmark = pytest.mark.browser

FITS = "document.documentElement.scrollWidth <= window.innerWidth"
BOX = "sel => { const r = document.querySelector(sel).getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }"


@pytest.mark.parametrize("viewport", [(390, 844), (1280, 800)])
def test_nothing_overflows_horizontally_in_the_dialog_or_the_teaching_page(
    live_server, browser_without_mic, open_page, viewport
):
    page, log = open_page(browser_without_mic, viewport=viewport, touch=viewport[0] < 600, scene=False)
    page.locator("#sessions-dialog[open]").wait_for()
    page.get_by_label("Pick the arrangement you will teach").check()  # the widest part
    assert page.evaluate(FITS), page.evaluate("[document.documentElement.scrollWidth, innerWidth]")
    dialog = page.evaluate(BOX, "#sessions-dialog")
    assert dialog[0] >= 0 and dialog[2] <= viewport[0]
    page.get_by_label("Pick the arrangement you will teach").uncheck()
    start_session(page, scene=False)
    assert page.evaluate(FITS), page.evaluate("[document.documentElement.scrollWidth, innerWidth]")
    for sel in ("#confidence", "#did-action", ".belief-head h2", "#session-mode"):
        assert page.evaluate(f"(e => e.scrollWidth <= e.clientWidth + 1)(document.querySelector('{sel}'))"), sel
    assert log.errors == []


@pytest.mark.parametrize("frame, buttons", [
    ("feedback", ("correct", "wrong")),
    ("auto", ("correct", "wrong", "left", "right", "grasp", "release")),  # both frames' buttons
])
def test_on_a_phone_the_scene_the_move_speak_and_the_buttons_fit_the_first_screen(
    live_server, browser_without_mic, open_page, frame, buttons
):
    page, log = open_page(browser_without_mic, viewport=(390, 844), touch=True, scene=False)
    start_session(page, frame=frame, modality="both", scene=False)
    first_screen = ["#scene", "#did-action", "[data-testid=speak]",
                    *(f"#buttons .known-{b}" for b in buttons)]
    for sel in first_screen:
        left, top, right, bottom = page.evaluate(BOX, sel)
        assert 0 <= left and right <= 390 and 0 <= top and bottom <= 844, (sel, top, bottom)
    scene = page.evaluate(BOX, "#scene")
    assert scene[3] - scene[1] >= 200, "the scene is too small to see the task"
    buttons_bottom = page.evaluate(BOX, "#buttons")[3]
    assert page.evaluate(BOX, "section.right")[1] >= buttons_bottom  # the belief comes after
    # The belief heading reads on one or two lines, not a word a line.
    heading = page.evaluate(
        "(e => [e.getBoundingClientRect().height, parseFloat(getComputedStyle(e).lineHeight) || 20])"
        "(document.querySelector('.belief-head h2'))")
    assert heading[0] <= 2.2 * heading[1]
