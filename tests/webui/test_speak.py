"""webui/speak.js: hands-free listening with Chromium's fake microphone, the microphone asked for
only when the person chooses to speak, and hold-to-speak by touch on a phone."""

from __future__ import annotations

import time

import httpx
import numpy as np
import pytest

from tests.webui.conftest import read_wav, similarity
from tests.webui.pages import (
    SpokenTeacher,
    feedback_word,
    session_of,
    start_session,
    step_count,
    wait_step,
)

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
  window.__meterLive = 0; // chunks the level meter showed while recording or listening
  const meter = document.getElementById("meter-bar");
  new MutationObserver(() => { if (parseFloat(meter.style.width) > 2) window.__meterLive += 1; })
    .observe(meter, { attributes: true, attributeFilter: ["style"] });
});
"""


def recorded(live_server, session_id: str, n: int):
    got = httpx.get(f"{live_server.url}/api/sessions/{session_id}/steps/{n}/audio",
                        headers=live_server.headers)
    assert got.status_code == 200
    return read_wav(got.content)[0]


def test_hands_free_posts_each_word_once_as_the_word_with_no_key_or_mouse_input(
    live_server, browser_with_mic, open_page, microphone, words, tmp_path
):
    import soundfile

    quiet = tmp_path / "room.wav"  # a quiet room (-80 dBFS) for 2 s: never a word
    noise = np.random.default_rng(0).standard_normal(32000) * 1e-4
    soundfile.write(quiet, noise.astype("float32"), 16000, subtype="PCM_16")
    page, log = open_page(browser_with_mic, init_script=COUNT_MICROPHONE_OPENS, scene=False)
    session_id = start_session(page, modality="words", scene=False)
    time.sleep(0.5)
    assert page.evaluate("window.__microphoneOpens") == 0  # not asked before the person chooses
    teacher = SpokenTeacher(page, microphone, words, answers=3, quiet=quiet)
    teacher.speak_for(session_of(live_server, session_id))
    page.get_by_label("Hands-free").check()  # the only input: from here on the page listens
    wait_step(page, 3)
    # Listening on to the quiet room posts nothing.
    page.wait_for_function("() => window.__opened.length >= 4")
    time.sleep(3.0)
    assert step_count(page) == 3
    page.get_by_label("Hands-free").uncheck()
    assert session_of(live_server, session_id)["step"] == 3
    for n, word in enumerate(teacher.played):
        rec = recorded(live_server, session_id, n)
        same = similarity(rec, read_wav(words[word].read_bytes())[0])
        other = similarity(rec, read_wav(words["no" if word == "yes" else "yes"].read_bytes())[0])
        assert same > 0.7 and same > other, f"step {n}: not the word played"
    assert page.evaluate("window.__microphoneOpens") >= 3
    assert page.evaluate("window.__meterLive") > 0  # the level meter shows what it hears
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
