"""webui/speak.js: hands-free listening with Chromium's fake microphone, the microphone asked for
only when the person chooses to speak, and hold-to-speak by touch on a phone."""

from __future__ import annotations

import time

import httpx
import pytest

from tests.webui.conftest import read_wav, similarity
from tests.webui.pages import feedback_word, session_of, start_session, step_count, wait_step

pytestmark = pytest.mark.browser

COUNT_MICROPHONE_OPENS = """
window.__microphoneOpens = 0;
window.__audioContexts = 0;
const Context = window.AudioContext;
window.AudioContext = class extends Context {
  constructor(...args) { super(...args); window.__audioContexts += 1; }
};
window.__opened = [];   // performance.now() of each getUserMedia
window.__answered = []; // ... and of each change of the step count
const open = navigator.mediaDevices && navigator.mediaDevices.getUserMedia.bind(navigator.mediaDevices);
navigator.mediaDevices.getUserMedia = (c) => {
  window.__microphoneOpens += 1;
  window.__opened.push(performance.now());
  return open(c);
};
document.addEventListener("DOMContentLoaded", () => {
  const count = document.getElementById("step-count");
  if (!count) return; // the scene's frame
  let last = count.textContent;
  new MutationObserver(() => {
    if (count.textContent !== last) window.__answered.push(performance.now());
    last = count.textContent;
  }).observe(count, { childList: true, characterData: true, subtree: true });
});
"""


def recorded(live_server, session_id: str, n: int):
    got = httpx.get(f"{live_server.url}/api/sessions/{session_id}/steps/{n}/audio")
    assert got.status_code == 200
    return read_wav(got.content)[0]


def test_hands_free_posts_each_word_once_as_the_word_with_no_key_or_mouse_input(
    live_server, browser_with_mic, open_page, microphone, words
):
    page, log = open_page(browser_with_mic, init_script=COUNT_MICROPHONE_OPENS, scene=False)
    session_id = start_session(page, modality="words", scene=False)
    time.sleep(0.5)
    assert page.evaluate("window.__microphoneOpens") == 0  # not asked before the person chooses
    played = [feedback_word(session_of(live_server, session_id))]
    microphone.play(words[played[0]])
    page.get_by_label("Hands-free").check()  # the only input: from here on the page listens
    for n in range(3):
        wait_step(page, n + 1)
        # The page waits for the robot's move before it opens the microphone again: the next
        # word goes into the fake microphone now.
        played.append(feedback_word(session_of(live_server, session_id)))
        microphone.play(words[played[-1]])
    page.wait_for_function("document.body.dataset.listening === 'true'")
    page.get_by_label("Hands-free").uncheck()
    time.sleep(1.0)
    answered = step_count(page)
    assert answered in (3, 4)  # the fourth word may have been heard before the toggle went off
    assert session_of(live_server, session_id)["step"] == answered
    for n in range(3):
        rec = recorded(live_server, session_id, n)
        same = similarity(rec, read_wav(words[played[n]].read_bytes())[0])
        other = similarity(rec, read_wav(words["no" if played[n] == "yes" else "yes"].read_bytes())[0])
        assert same > 0.7 and same > other, f"step {n}: not the word played"
    assert page.evaluate("window.__microphoneOpens") >= 3
    # One AudioContext however often it listens (a browser allows only a few dozen at once).
    assert page.evaluate("window.__audioContexts") == 1
    # It listens again only once the robot's move is over (not while the arm moves).
    opened, answered = page.evaluate("[window.__opened, window.__answered]")
    for t in opened[1:]:
        before = [a for a in answered if a <= t]
        assert before and t - before[-1] >= 1000, (t, answered)
    assert log.errors == []


def test_switching_hands_free_on_asks_for_the_microphone_and_a_refusal_says_why(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, init_script=COUNT_MICROPHONE_OPENS, scene=False)
    start_session(page, modality="both", scene=False)
    assert page.evaluate("window.__microphoneOpens") == 0
    assert page.locator("#words-off").is_hidden()
    page.get_by_label("Hands-free").check()
    page.locator("#words-off").wait_for(state="visible")
    assert "blocked" in page.locator("#words-off").inner_text()
    assert page.evaluate("window.__microphoneOpens") == 1
    page.get_by_role("button", name="Correct").click()  # the buttons still teach
    wait_step(page, 1)


def test_holding_speak_with_a_finger_on_a_phone_records_the_word(
    live_server, browser_with_mic, open_page, microphone, words
):
    page, log = open_page(browser_with_mic, viewport=(390, 844), touch=True, scene=False)
    session_id = start_session(page, modality="both", scene=False)
    word = feedback_word(session_of(live_server, session_id))
    microphone.play(words[word])
    box = page.get_by_test_id("speak").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    touch = page.context.new_cdp_session(page)
    point = [{"x": x, "y": y, "id": 1}]
    touch.send("Input.dispatchTouchEvent", {"type": "touchStart", "touchPoints": point})
    page.wait_for_selector("[data-testid=speak][aria-pressed=true]", timeout=10_000)
    time.sleep(1.3)
    touch.send("Input.dispatchTouchEvent", {"type": "touchEnd", "touchPoints": []})
    wait_step(page, 1)
    rec = recorded(live_server, session_id, 0)
    assert similarity(rec, read_wav(words[word].read_bytes())[0]) > 0.7
    assert log.errors == []
