"""webui/teaching.js and session-view.js: undo the latest answer (button and Ctrl+Z), and what the
page says during the first answers ("I can't tell yet", from the learner's belief.unknown)."""

from __future__ import annotations

import pytest

from tests.webui.pages import session_of, start_session, step_count, wait_step

pytestmark = pytest.mark.browser

BELIEF = ("Array.from(document.querySelectorAll('[data-testid=belief] li'))"
          ".map(li => [Number(li.dataset.goal), Number(li.dataset.p)])")


def same_belief(a, b) -> bool:
    return [g for g, _ in a] == [g for g, _ in b] and all(
        abs(p - q) <= 1e-9 for (_, p), (_, q) in zip(a, b))


def test_undo_and_ctrl_z_withdraw_the_latest_answer_and_the_belief_goes_back_exactly(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    session_id = start_session(page, modality="buttons", scene=False)
    undo = page.get_by_role("button", name="Undo last answer")
    assert undo.is_disabled()  # nothing to undo at step 0
    page.get_by_role("button", name="Correct").click()
    wait_step(page, 1)
    after_one = session_of(live_server, session_id)
    belief_one = page.evaluate(BELIEF)
    did_one = page.locator("#did-action").inner_text()

    for withdraw in (lambda: undo.click(), lambda: page.keyboard.press("Control+z")):
        page.get_by_role("button", name="Wrong").click()
        wait_step(page, 2)
        assert not same_belief(page.evaluate(BELIEF), belief_one)
        page.wait_for_function("() => !document.getElementById('undo').disabled")  # the answer is done
        withdraw()
        wait_step(page, 1)
        page.wait_for_function("() => document.querySelectorAll('[data-testid=history] tr[data-step]').length === 1")
        assert same_belief(page.evaluate(BELIEF), belief_one)
        assert page.locator("#did-action").inner_text() == did_one  # the same move, to answer again
        now = session_of(live_server, session_id)
        assert (now["previous_state"], now["action"], now["state"]) == (
            after_one["previous_state"], after_one["action"], after_one["state"])
        assert same_belief([(t["goal"]["index"], t["p"]) for t in now["belief"]["top"]],
                           [(t["goal"]["index"], t["p"]) for t in after_one["belief"]["top"]])
        assert "withdrawn" in page.locator("#message").inner_text()
    assert step_count(page) == 1
    assert log.errors == []


def test_the_first_answers_say_what_the_robot_is_doing_and_show_its_can_t_tell_yet_mass(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    session_id = start_session(page, modality="both", scene=False)
    notice = page.locator("#first-answers")
    assert notice.is_visible()
    assert "learning what your words mean" in notice.inner_text().lower()
    assert "about 10 answers" in notice.inner_text()
    for n in range(2):
        page.get_by_role("button", name="Correct").click()
        wait_step(page, n + 1)
        unknown = session_of(live_server, session_id)["belief"]["unknown"]
        line = page.locator("#unknown")
        assert line.is_visible()
        assert float(line.get_attribute("data-value")) == pytest.approx(unknown, abs=1e-12)
        assert f"I can't tell yet: {unknown * 100:.0f}%" in line.inner_text()
    assert f"({2} so far)" in notice.inner_text()


def test_a_buttons_only_session_has_no_words_to_learn_and_says_nothing_about_them(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    start_session(page, modality="buttons", scene=False)
    assert page.locator("#first-answers").is_hidden()
