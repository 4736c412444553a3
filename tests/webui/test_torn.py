"""The page says when it is torn (issue 21): once the answers stop moving the belief, it names
the 2 or 3 goals the robot cannot tell apart, in a live region that is there before the message
(so a screen reader announces it when it appears).

The history is the pinned stall of tests/learner/test_selection.py (synthetic words, a truthful
teacher whose goal is the start state, ε-greedy without the stall guard: the goal's q flat at
0.64 against five rivals from answer 78 on), imported through the page's own "Import a session"
as an exported session would be: a stored history is replayed whatever the guard would have
chosen, so the belief, and what the page says of it, are those of that stall."""

from __future__ import annotations

import pytest

from parlance.learner.agent import LearnerConfig
from parlance.sessions.archive import write_archive
from parlance.sessions.records import Pending, SessionRecord, StepRecord
from tests.webui.pages import session_of, wait_step
from tests.webui.test_accessibility import serious_violations

pytestmark = pytest.mark.browser

ANSWERS = 100  # the stall's history: flat from answer 78 on
STILL_MOVING = 40  # its first answers: the belief still moves, nothing to say yet
REGION = """() => { const el = document.getElementById('torn');
  return { role: el.getAttribute('role'), live: el.getAttribute('aria-live'),
           rendered: getComputedStyle(el).display !== 'none' && !el.closest('[hidden]'),
           text: el.textContent, same: el.dataset.seen === 'yes' }; }"""


@pytest.fixture(scope="module")
def stall():
    """(the stall's steps: (state, action, next state, signal, button), its goal)."""
    from tests.learner.test_selection import _goal_at_the_start

    steps = []
    result = _goal_at_the_start(None, 11, ANSWERS, LearnerConfig(stall_guard=False),
                                lambda learner, step: steps.append(step))
    return steps, result.goal


def archive(steps, name: str, pending: Pending) -> bytes:
    """The zip an export of a session with these answers would be."""
    t0 = 1.75e9
    record = SessionRecord(
        id=name.lower().replace(" ", "-"), name=name, frame="feedback", modality="words",
        seed=11, start_state=steps[0][0], secret_goal=None, reused_from=None,
        reused_model_id=None, step=len(steps), pending=pending, shows=0, created=t0,
        updated=t0 + len(steps), action_selection="egreedy")
    rows = [StepRecord(n=n, previous_state=s, action=a, state=s2, button=button, signal=signal,
                       has_audio=False, audio_type=None, time=t0 + n, confidence=0.0, secret_p=None)
            for n, (s, a, s2, signal, button) in enumerate(steps)]
    return write_archive(record, rows, {}, None)


def import_through_the_page(page, data: bytes, name: str, step: int) -> str:
    if not page.locator("#sessions-dialog[open]").count():
        page.get_by_role("button", name="Sessions…").click()
    page.locator("#import").set_input_files(files=[{
        "name": f"{name}.zip", "mimeType": "application/zip", "buffer": data}])
    page.wait_for_function("n => document.getElementById('session-name').textContent === n",
                           arg=name)
    wait_step(page, step)
    return page.evaluate("new URLSearchParams(location.hash.slice(1)).get('session')")


def test_a_stalled_session_names_the_goals_it_cannot_tell_apart_in_a_live_region(
    live_server, browser_without_mic, open_page, stall
):
    steps, goal = stall
    page, log = open_page(browser_without_mic, scene=False)
    moving = steps[:STILL_MOVING]
    first = import_through_the_page(page, archive(moving, "Still learning", Pending(*steps[STILL_MOVING][:3])),
                                    "Still learning", STILL_MOVING)
    assert session_of(live_server, first)["belief"]["torn"] == []
    region = page.evaluate(REGION)
    assert region["role"] == "status" and region["live"] == "polite"
    assert region["rendered"] and region["text"] == ""  # there, and silent
    page.evaluate("() => { document.getElementById('torn').dataset.seen = 'yes'; }")

    last = steps[-1][2]
    second = import_through_the_page(page, archive(steps, "Torn", Pending(last, 0, _next(last, 0))),
                                     "Torn", ANSWERS)
    belief = session_of(live_server, second)["belief"]
    torn = [t["goal"]["index"] for t in belief["torn"]]
    assert 2 <= len(torn) <= 3 and torn[0] == goal and belief["confidence"] < 0.9
    page.get_by_role("status").filter(has_text="I cannot tell these goals apart yet").wait_for()
    region = page.evaluate(REGION)
    assert region["same"] and region["rendered"]  # the message arrived in the region that was there
    text = region["text"]
    assert text.startswith("I cannot tell these goals apart yet: ")
    # It names exactly the torn goals, as the belief list below describes them, most likely first.
    names = {int(li.get_attribute("data-goal")): li.locator(".small.muted").inner_text()
             .removeprefix("most likely: ") for li in page.locator("[data-testid=belief] li").all()}
    quoted = [f"“{names[g]}”" for g in torn]
    assert all(q in text for q in quoted)
    assert [text.index(q) for q in quoted] == sorted(text.index(q) for q in quoted)
    assert text.count("“") == len(torn)
    more = belief["torn_count"] - len(torn)
    assert (f"(and {more} more)" in text) == (more > 0)
    assert serious_violations(page) == []
    assert log.errors == []


def _next(state: int, action: int) -> int:
    from parlance.learner.world import default_world

    return int(default_world().next_state[state, action])
