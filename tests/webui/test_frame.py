"""The page when the robot works out how you teach (issue 24): the new-session dialog's first
choice, a prompt that asks for either way while the frame is open, and a belief panel that says
which way the robot thinks you teach. A teacher who gives guidance in words (the shipped speech
database's recorded takes, through Chromium's fake microphone) is understood."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from parlance.server.cli.scripted import WORDS, ScriptedTeacher
from parlance.speech.database import SpeechDatabase, shipped_database_dir
from tests.webui.pages import hold_speak, session_of, start_session, wait_step, wav_seconds

pytestmark = pytest.mark.browser

GOAL = 100
SEED = 8  # of the seeds 1-9 for goal 100, the fastest by direct upload (25 answers)
MAX_ANSWERS = 80


@pytest.fixture(scope="module")
def takes(tmp_path_factory) -> dict[str, list]:
    """Each guidance meaning's recorded takes (the teacher's own words: "west", "east", "take",
    "drop"), as the WAV files the fake microphone plays, with silence around each word."""
    if shutil.which("sox") is None:
        pytest.skip("sox is needed to make the microphone's files")
    database, d = SpeechDatabase(shipped_database_dir()), tmp_path_factory.mktemp("takes")
    out = {}
    for meaning, word in WORDS["guidance"].items():
        out[meaning] = []
        for flac in database.recordings(word):
            wav = d / f"{flac.stem}.wav"
            subprocess.run(["sox", str(flac), "-r", "16000", "-c", "1", "-b", "16", str(wav),
                            "pad", "0.15", "0.4"], check=True)
            out[meaning].append(wav)
    return out


def pin_seed(page) -> None:
    """The session the dialog starts gets a fixed seed (its start state and the robot's moves),
    so the test teaches the same lesson every run."""
    def seeded(route):
        if route.request.method != "POST":  # the list of sessions
            route.continue_()
            return
        body = json.loads(route.request.post_data or "{}")
        route.continue_(post_data=json.dumps({**body, "seed": SEED}))

    page.route(re.compile(r"/api/sessions$"), seeded)


@pytest.mark.slow
def test_a_guidance_teacher_in_a_work_it_out_session_is_understood_and_told_so(
    live_server, browser_with_mic, open_page, microphone, takes
):
    page, log = open_page(browser_with_mic, scene=False)
    first = page.locator("input[name=frame]").first
    assert first.get_attribute("value") == "auto" and first.is_checked()  # the first choice
    assert "work out how I teach" in page.locator("label:has(input[name=frame])").first.inner_text()
    pin_seed(page)
    session_id = start_session(page, frame="auto", modality="words", scene=False)
    prompt = page.locator("#prompt-text")
    assert "whether that was right, or what it should do next" in prompt.inner_text()
    panel = page.get_by_test_id("frame-belief")
    assert panel.is_visible() and panel.get_attribute("data-settled") == ""
    assert "cannot tell yet" in panel.inner_text()

    teacher = ScriptedTeacher(None, "guidance", GOAL, speak=False, seed=SEED)
    rng = np.random.default_rng(SEED)
    understood = lambda s: (s["belief"]["top"][0]["goal"]["index"] == GOAL  # noqa: E731
                            and s["belief"]["top"][0]["p"] > 0.9)
    session = session_of(live_server, session_id)
    while not understood(session) and session["step"] < MAX_ANSWERS:
        options = takes[teacher.meaning(session)]
        wav = options[int(rng.integers(len(options)))]
        microphone.play(wav)
        hold_speak(page, wav_seconds(wav) + 0.3)
        wait_step(page, session["step"] + 1)
        session = session_of(live_server, session_id)
    print(f"\nanswers to q(goal) > 0.9 with the frame worked out: {session['step']}")
    assert understood(session), (session["belief"]["top"][0], session["belief"]["frames"])
    assert session["belief"]["settled_frame"] == "guidance"

    page.wait_for_function("() => document.getElementById('frame-belief').dataset.settled === 'guidance'")
    assert panel.get_attribute("data-frame") == "guidance"
    assert float(panel.get_attribute("data-p")) >= 0.99
    assert "sure you give guidance" in panel.inner_text()
    assert prompt.inner_text().startswith("What should it do next")  # the settled frame's prompt
    assert "guidance (worked out)" in page.locator("#session-mode").inner_text()
    meanings = page.locator("[data-testid=history] .chip").evaluate_all("els => els.map(e => e.dataset.meaning)")
    assert len(meanings) == session["step"] and set(meanings) <= set(WORDS["guidance"])
    page.locator("#confident").wait_for(state="visible")
    assert log.errors == []


def test_in_a_work_it_out_session_every_frames_buttons_show_until_presses_tell_the_frame(
    live_server, browser_without_mic, open_page
):
    page, log = open_page(browser_without_mic, scene=False)
    pin_seed(page)
    session_id = start_session(page, frame="auto", modality="buttons", scene=False)
    buttons = page.locator("#buttons button")
    assert buttons.evaluate_all("els => els.map(e => e.dataset.button)") == [
        "correct", "wrong", "left", "right", "grasp", "release"]
    panel = page.get_by_test_id("frame-belief")
    teacher = ScriptedTeacher(None, "guidance", GOAL, speak=False, seed=SEED)
    for n in range(3):  # a guidance teacher's presses of GOAL: each tells the frame (Eq. 6)
        meaning = teacher.meaning(session_of(live_server, session_id))
        page.locator(f"#buttons button[data-button={meaning}]").click()
        wait_step(page, n + 1)
        if panel.get_attribute("data-settled"):
            break
    assert panel.get_attribute("data-settled") == "guidance", panel.get_attribute("data-p")
    print(f"\npresses to q(guidance) >= 0.99: {n + 1}")
    assert buttons.evaluate_all("els => els.map(e => e.dataset.button)") == list(WORDS["guidance"])
    assert page.locator("#prompt-text").inner_text().startswith("What should it do next")
    assert log.errors == []
