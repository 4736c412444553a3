"""What the page tests do as a person would: start a session through the dialog, hold speak,
wait for a step; and the simulated teacher's answers."""

from __future__ import annotations

import re
import time

import httpx

from parlance.learner.planning import optimal_actions
from parlance.learner.world import ACTIONS, default_world
from tests.webui.conftest import read_wav

GOAL = 100  # the task the simulated teacher has in mind


def start_session(page, frame="feedback", modality="both", reuse_from=None, scene=True):
    """Through the page: open the dialog, choose, start; returns the new session's id once the
    3D scene has drawn (software WebGL shares the page's main thread: until its first frames are
    compiled the page reacts slowly, which would stretch a recording). ``scene=False``: the tab
    was opened without the scene."""
    if not page.locator("#sessions-dialog[open]").count():
        page.get_by_role("button", name="Sessions…").click()
    page.locator(f"input[name=frame][value={frame}]").check()
    page.locator(f"input[name=modality][value={modality}]").check()
    if reuse_from:
        page.locator("#reuse-from").select_option(reuse_from)
    before = page.evaluate("location.hash")
    page.get_by_role("button", name="Start teaching").click()
    page.wait_for_function(
        "h => (location.hash.startsWith('#session=') && location.hash !== h)"
        " || !document.getElementById('error').hidden", arg=before)
    assert page.locator("#error").is_hidden(), page.locator("#error-text").inner_text()
    page.wait_for_selector("#teach:not([hidden])")
    session_id = page.evaluate("new URLSearchParams(location.hash.slice(1)).get('session')")
    if scene:
        wait_scene(page)
    return session_id


def wait_scene(page) -> None:
    """Until the embedded viser client has drawn a few frames."""
    frame = page.frame_locator("#scene")
    frame.locator("canvas").first.wait_for(timeout=30_000)
    page.frame(url=re.compile(r"/\?websocket=")).evaluate(
        "new Promise(r => { let n = 0; const f = () => (++n > 10 ? r() : requestAnimationFrame(f)); f(); })"
    )


def step_count(page) -> int:
    return int(page.get_by_test_id("step-count").inner_text())


def wait_step(page, n: int) -> None:
    """Until the page shows ``n`` answered steps and has finished the answer (it takes the next
    one: undo is enabled again once it is no longer busy)."""
    page.wait_for_function(
        f"() => (document.querySelector('[data-testid=step-count]').textContent === '{n}'"
        " && (!document.getElementById('undo').disabled || " + str(n) + " === 0))"
        " || !document.getElementById('error').hidden"
    )
    assert page.locator("#error").is_hidden(), page.locator("#error-text").inner_text()


def hold_speak(page, seconds: float) -> float:
    """Press and hold the speak control for ``seconds`` once recording; returns the release time
    (taken before the release: on a loaded machine the call can return after the server has
    already answered it)."""
    box = page.get_by_test_id("speak").bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.wait_for_selector("[data-testid=speak][aria-pressed=true]", timeout=10_000)
    time.sleep(seconds)
    released = time.time()
    page.mouse.up()
    return released


def feedback_word(session: dict) -> str:
    """The simulated teacher says "yes" when the robot's move was optimal for GOAL, else "no"."""
    optimal = optimal_actions(default_world())
    a = ACTIONS.index(session["action"])
    return "yes" if optimal[GOAL, session["previous_state"]["index"], a] else "no"


def session_of(live_server, session_id: str) -> dict:
    return httpx.get(f"{live_server.url}/api/sessions/{session_id}", headers=live_server.headers).json()


def wav_seconds(path) -> float:
    x, rate = read_wav(path.read_bytes())
    return len(x) / rate


class SpokenTeacher:
    """The simulated teacher, speaking into Chromium's fake microphone: the word for each move
    goes into the microphone while the server's answer to the previous word is held back (a
    playwright route), so the page, which opens the microphone only after that answer and the
    robot's move, always hears the word meant for the move it shows, however loaded the
    machine. After ``answers`` words it stays ``quiet``. ``played[n]`` is the word of step n."""

    def __init__(self, page, microphone, words: dict, answers: int | None = None, quiet=None):
        self.microphone, self.words, self.answers, self.quiet = microphone, words, answers, quiet
        self.played: list[str] = []
        self.sessions: list[dict] = []
        page.route(re.compile(r"/api/sessions/[^/]+/instructions$"), self._answered)

    def speak_for(self, session: dict) -> None:
        if self.answers is not None and len(self.played) >= self.answers:
            self.microphone.play(self.quiet)
            return
        self.played.append(feedback_word(session))
        self.microphone.play(self.words[self.played[-1]])

    def _answered(self, route) -> None:
        response = route.fetch()
        if response.ok:
            self.sessions.append(response.json())
            self.speak_for(self.sessions[-1])
        route.fulfill(response=response)
