"""The teaching page in a real browser: what a person sees and does (issue 6)."""

from __future__ import annotations

import re
import time
from urllib.parse import urlparse

import httpx
import numpy as np
import pytest

from parlance.learner.planning import optimal_actions
from parlance.learner.world import ACTIONS, default_world
from tests.webui.conftest import read_wav, similarity
from tests.webui.pages import (
    GOAL,
    feedback_word,
    hold_speak,
    session_of,
    start_session,
    step_count,
    wait_step,
    wav_seconds,
)

pytestmark = pytest.mark.browser

LOCAL_HOSTS = {"127.0.0.1", "localhost"}


def test_page_loads_with_no_request_leaving_the_machine_and_the_scene_renders(
    live_server, browser_with_mic, open_page, tmp_path
):
    page, log = open_page(browser_with_mic)
    sockets = []
    page.on("websocket", lambda ws: sockets.append(ws.url))
    session_id = start_session(page)

    deadline = time.time() + 30
    while live_server.scene.viewers(session_id) < 1 and time.time() < deadline:
        time.sleep(0.1)
    assert live_server.scene.viewers(session_id) == 1, "the iframe's viser client did not connect"
    frame = page.frame_locator("#scene")
    frame.locator("canvas").first.wait_for(timeout=30_000)
    time.sleep(1.5)  # a few frames of rendering
    shot = tmp_path / "scene.png"
    page.locator("#scene").screenshot(path=str(shot))
    page.screenshot(path=str(tmp_path / "page.png"))

    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    assert pixels.std() > 20, "the scene looks blank"
    # The (lit) table's beige covers a good part of the picture.
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    table = (r > g + 5) & (g > b + 10) & (r > 150)
    assert table.mean() > 0.1, "the table is not in the picture"

    for url in log.requests + sockets:
        parsed = urlparse(url)
        assert parsed.scheme in ("http", "ws", "data", "blob"), url
        if parsed.scheme in ("http", "ws"):
            assert parsed.hostname in LOCAL_HOSTS, f"a request left the machine: {url}"
    assert any(f"/session/{session_id}" in url for url in sockets)
    assert log.errors == []


def test_teaching_by_voice_changes_step_count_history_and_belief(
    live_server, browser_with_mic, open_page, microphone, words
):
    page, log = open_page(browser_with_mic)
    session_id = start_session(page, modality="words")
    assert page.get_by_role("button", name="Correct").count() == 0  # words only
    belief_values = ("Array.from(document.querySelectorAll('[data-testid=belief] li'))"
                     ".map(li => li.dataset.goal + ':' + li.dataset.p).join(' ')")
    before = page.evaluate(belief_values)
    played, latencies = [], []
    # The first answers may leave the belief exactly where it was: with a handful of signals,
    # one Gaussian for all of them is every hypothesis's best fit. Speak until it moves, and
    # until the top task is off 1/624: while "they mean nothing" holds, the tasks' values can
    # differ from the start in their last bit only, which changes the list but not the belief.
    uniform = str(1 / 624)

    def unmoved() -> bool:
        return (page.evaluate(belief_values) == before
                or page.get_by_test_id("confidence").get_attribute("data-value") == uniform)

    n = -1
    while n < 2 or (unmoved() and n < 11):
        n += 1
        session = session_of(live_server, session_id)
        word = feedback_word(session)
        microphone.play(words[word])
        if n != 2:
            released = hold_speak(page, wav_seconds(words[word]) + 0.3)
        else:  # the space bar holds to speak as well
            page.keyboard.down("Space")
            page.wait_for_selector("[data-testid=speak][aria-pressed=true]", timeout=10_000)
            time.sleep(wav_seconds(words[word]) + 0.3)
            released = time.time()  # before the release, as hold_speak
            page.keyboard.up("Space")
        wait_step(page, n + 1)
        deadline = time.time() + 10  # the animation thread may start just after the answer
        while live_server.scene.started.get(session_id, 0.0) < released and time.time() < deadline:
            time.sleep(0.01)
        latencies.append(live_server.scene.started.get(session_id, 0.0) - released)
        played.append(word)
        rows = page.get_by_test_id("history").locator("tbody tr[data-step]")
        page.wait_for_function(
            f"() => document.querySelectorAll('[data-testid=history] tbody tr[data-step]').length === {n + 1}"
            " || !document.getElementById('error').hidden"
        )
        assert page.locator("#error").is_hidden(), page.locator("#error-text").inner_text()
        assert rows.count() == n + 1

    answered = len(played)
    assert step_count(page) == answered
    history = page.get_by_test_id("history")
    assert history.locator("tbody tr[data-step]").count() == answered
    assert history.get_by_role("button", name=re.compile("Play your word")).count() == answered
    assert history.locator(".chip").count() == answered
    assert page.evaluate(belief_values) != before
    assert page.get_by_test_id("confidence").get_attribute("data-value") != uniform

    for n, word in enumerate(played):
        got = httpx.get(f"{live_server.url}/api/sessions/{session_id}/steps/{n}/audio",
                        headers=live_server.headers)
        assert got.status_code == 200 and got.content[:4] == b"RIFF"
        rec, rate = read_wav(got.content)
        ref, ref_rate = read_wav(words[word].read_bytes())
        assert rate == ref_rate == 16000
        other = words["no" if word == "yes" else "yes"]
        assert similarity(rec, ref) > 0.7, f"step {n}: the recording is not the word played"
        assert similarity(rec, ref) > similarity(rec, read_wav(other.read_bytes())[0])
    assert all(0 < t < 10 for t in latencies), latencies
    print(f"\nend of speech -> arm moving: {', '.join(f'{t:.2f}' for t in latencies)} s")
    assert log.errors == []


def test_buttons_work_when_the_microphone_is_denied_and_the_page_says_why(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    start_session(page, modality="both", scene=False)
    notice = page.locator("#words-off")
    assert notice.is_hidden()  # the microphone is asked for at the first speak, not before
    page.get_by_test_id("speak").click()
    notice.wait_for(state="visible", timeout=15_000)
    assert "Words are off" in notice.inner_text()
    assert "blocked" in notice.inner_text()
    assert page.get_by_test_id("speak").is_disabled()

    page.get_by_role("button", name="Correct").click()
    wait_step(page, 1)
    page.get_by_role("button", name="Wrong").focus()
    page.keyboard.press("Enter")  # keyboard-only works too
    wait_step(page, 2)
    history = page.get_by_test_id("history")
    history.locator("tbody tr[data-step]").nth(1).wait_for()
    assert history.locator("tbody tr[data-step='0']").inner_text().count("Correct") == 1
    assert "Wrong" in history.locator("tbody tr[data-step='1']").inner_text()
    assert log.errors == []


def test_a_too_short_recording_is_refused_with_a_message_and_the_step_does_not_advance(
    live_server, browser_with_mic, open_page, microphone, words
):
    page, log = open_page(browser_with_mic, scene=False)
    start_session(page, modality="both", scene=False)
    microphone.play(words["yes"])
    # A tap: pressed and released in one task, so the release lands while the microphone is still
    # opening and the take is ~0 s whatever the machine's load (a held 0.05 s could pass the page's
    # 0.3 s under load, when the release event came late).
    page.evaluate("""() => {
        const key = (type) => new KeyboardEvent(type, {code: "Space", key: " ", bubbles: true});
        document.body.dispatchEvent(key("keydown"));
        document.body.dispatchEvent(key("keyup"));
    }""")
    error = page.get_by_role("alert")
    error.wait_for(state="visible")
    assert "too short" in error.inner_text()
    time.sleep(0.3)
    assert step_count(page) == 0
    assert page.get_by_test_id("history").locator("tbody tr[data-step]").count() == 0


def test_a_recording_the_server_refuses_shows_its_message_and_changes_nothing(
    live_server, browser_with_mic, open_page, microphone, tmp_path
):
    import soundfile

    quiet = tmp_path / "hiss.wav"
    rng = np.random.default_rng(0)
    soundfile.write(quiet, (rng.standard_normal(16000) * 1e-4).astype("float32"), 16000,
                    subtype="PCM_16")
    page, log = open_page(browser_with_mic, scene=False)
    session_id = start_session(page, modality="both", scene=False)
    microphone.play(quiet)
    hold_speak(page, 0.8)
    error = page.get_by_role("alert")
    error.wait_for(state="visible", timeout=15_000)
    assert "not used" in error.inner_text()
    assert step_count(page) == 0
    assert session_of(live_server, session_id)["step"] == 0


def test_a_session_with_the_words_of_a_finished_one_shows_the_reused_meanings(
    live_server, browser_with_mic, open_page, words
):
    # A finished session taught over HTTP with the two words.
    api = httpx.Client(base_url=live_server.url, timeout=60, headers=live_server.headers)
    source = api.post("/api/sessions", json={"frame": "feedback", "modality": "words", "seed": 7,
                                             "name": "yes and no"}).json()
    for n in range(8):
        word = feedback_word(source)
        source = api.post(f"/api/sessions/{source['id']}/instructions", data={"step": n},
                          files={"audio": (f"{word}.wav", words[word].read_bytes(), "audio/wav")})
        assert source.status_code == 200, source.text
        source = source.json()

    page, log = open_page(browser_with_mic)
    new_id = start_session(page, modality="words", reuse_from=source["id"])
    assert session_of(live_server, new_id)["reused_from"] == source["id"]
    reused = page.locator("#reused")
    reused.wait_for(state="visible")
    assert "yes and no" in reused.inner_text()
    reused.locator("[data-testid=reused-meanings] li").first.wait_for()
    meanings = reused.locator("[data-testid=reused-meanings] li").evaluate_all(
        "els => els.map(e => e.dataset.meaning)")
    assert set(meanings) <= {"correct", "wrong"} and meanings
    assert reused.get_by_role("button", name=re.compile("Play a word meaning")).count() >= 2
    assert "words of yes and no" in page.locator("#session-mode").inner_text()
    assert log.errors == []


def test_when_the_robot_is_confident_the_page_says_so_and_show_me_performs_the_task(
    live_server, browser_without_mic, open_page
):
    api = httpx.Client(base_url=live_server.url, timeout=60, headers=live_server.headers)
    session = api.post("/api/sessions", json={"frame": "feedback", "modality": "buttons",
                                              "seed": 3, "secret_goal": GOAL}).json()
    optimal = optimal_actions(default_world())
    for n in range(300):
        if session["belief"]["confidence"] > 0.9:
            break
        ok = optimal[GOAL, session["previous_state"]["index"], ACTIONS.index(session["action"])]
        session = api.post(f"/api/sessions/{session['id']}/instructions",
                           data={"step": n, "button": "correct" if ok else "wrong"}).json()
    assert session["belief"]["confidence"] > 0.9

    page, log = open_page(browser_without_mic, f"/#session={session['id']}")
    confident = page.locator("#confident")
    confident.wait_for(state="visible")
    assert "confident" in confident.inner_text()
    assert "your secret goal" in page.get_by_test_id("confidence").inner_text()
    assert page.locator("#words-off").inner_text().startswith("This session is taught with the buttons")
    page.get_by_role("button", name="Show me").click()
    page.wait_for_function("() => document.getElementById('message').textContent.includes('went to the goal')")
    after = session_of(live_server, session["id"])
    assert after["previous_state"]["index"] == session["belief"]["top"][0]["goal"]["index"]
    assert log.errors == []
