"""Issue 21 in the page: a hands-free session taught with recorded words by a truthful teacher
whose goal is the session's own start state (a teacher who wants the cubes left as they are)
reaches q(goal) > 0.9. Before the stall guard such sessions sat short of 0.9 for 100 answers
and more (the issue's first report was this, in a real Chromium, hands-free).

The session is seeded (tests/server/test_goal_at_start.py's SEED); the teacher says the word
for each move into Chromium's fake microphone (`tests.spoken_teacher`: never a take twice, the
words "okay" and "wrong"), and the page, hands-free, hears it, cuts it and posts it: no key or
mouse input. When the page says a sound was too short for a word, the teacher says the word
again as its next take, as a person would. The bound: tests/server/test_goal_at_start.py
teaches the same session with the same takes through the service and passes 0.9 there at
answer 45, and without the guard it does not in 150; the margin is for the takes as the page
records them (through the fake microphone, resampled and cut by the page's voice detector, some
said again), which are not the files' bytes, so the belief can take a slightly different path."""

from __future__ import annotations

import io

import httpx
import numpy as np
import pytest

from tests.server.test_goal_at_start import BOUND, SEED, WORDS
from tests.spoken_teacher import TruthfulSpeaker, q_of
from tests.webui.pages import SpokenTeacher, session_of, wait_step

pytestmark = pytest.mark.browser

TOO_SHORT = "too short for a word"  # what the page says of a sound it drops


class MicrophoneTeacher(SpokenTeacher):
    """Speaks ``speaker``'s take for each move into the fake microphone while the server's
    answer to the previous word is held back (`SpokenTeacher`'s way), until q(goal) passes 0.9
    or ``answers`` words are said; then the room is quiet."""

    def __init__(self, page, microphone, speaker: TruthfulSpeaker, folder, quiet, answers: int):
        self.speaker, self.folder = speaker, folder
        self.again = 0  # takes said again
        super().__init__(page, microphone, {}, answers=answers, quiet=quiet)

    @property
    def done(self) -> bool:
        return bool(self.sessions) and (q_of(self.sessions[-1], self.speaker.goal) > 0.9
                                        or len(self.sessions) >= self.answers)

    def speak_for(self, session: dict) -> None:
        if self.done:
            self.microphone.play(self.quiet)
            return
        self._play(self.speaker.take_for(session))

    def say_again(self) -> None:
        """The page said the word was too short: the same word, as a new take."""
        self.again += 1
        self._play(self.speaker.again())

    def _play(self, flac: bytes) -> None:
        import soundfile

        x, rate = soundfile.read(io.BytesIO(flac), dtype="int16")
        wav = self.folder / f"{len(self.speaker.said):03d}-{self.again}.wav"  # the fake microphone reads WAV
        soundfile.write(wav, x, rate, subtype="PCM_16")
        self.microphone.play(wav)


@pytest.mark.slow
def test_a_hands_free_session_whose_goal_is_its_start_state_reaches_0_9(
    live_server, browser_with_mic, open_page, microphone, tmp_path
):
    import soundfile

    quiet = tmp_path / "room.wav"  # a quiet room (-80 dBFS): never a word
    soundfile.write(quiet, (np.random.default_rng(0).standard_normal(32000) * 1e-4).astype("float32"),
                    16000, subtype="PCM_16")
    session = httpx.post(f"{live_server.url}/api/sessions", headers=live_server.headers, json={
        "frame": "feedback", "modality": "words", "seed": SEED}).raise_for_status().json()
    goal = session["previous_state"]["index"]  # where it starts: the cubes as they are
    page, log = open_page(browser_with_mic, f"/#session={session['id']}", scene=False)
    page.wait_for_selector("#teach:not([hidden])")
    teacher = MicrophoneTeacher(page, microphone, TruthfulSpeaker(goal, words=WORDS), tmp_path,
                                quiet, BOUND)
    teacher.speak_for(session)
    page.get_by_label("Hands-free").check()  # from here on the page listens, and nothing else
    torn = []  # the answers after which the page said it could not tell goals apart
    while not teacher.done:
        n = len(teacher.sessions) + 1
        page.wait_for_function(
            f"() => document.querySelector('[data-testid=step-count]').textContent === '{n}'"
            f" || document.getElementById('mic-state').textContent.includes('{TOO_SHORT}')"
            " || !document.getElementById('error').hidden")
        if len(teacher.sessions) < n and TOO_SHORT in page.locator("#mic-state").text_content():
            # As a person would: say it again; the page hears the new take once it opens the
            # microphone afresh (after 12 s without a word).
            teacher.say_again()
            page.wait_for_function(
                f"() => !document.getElementById('mic-state').textContent.includes('{TOO_SHORT}')")
            continue
        wait_step(page, n)
        said = page.locator("#torn").text_content()
        assert bool(said) == bool(teacher.sessions[-1]["belief"]["torn"])  # says it when it is
        if said:
            torn.append(len(teacher.sessions))
    page.get_by_label("Hands-free").uncheck()
    answers = len(teacher.sessions)
    q = [q_of(s, goal) for s in teacher.sessions]
    print(f"seed {SEED}, goal {goal}: q(goal) > 0.9 after {answers} answers ({teacher.again} said "
          f"again); torn after {torn}; "
          f"moves {[s['action'] for s in teacher.sessions]}; q {np.round(q, 3).tolist()}")
    assert q[-1] > 0.9, f"q(goal) {q[-1]:.3f} after {answers} answers"
    assert len(teacher.speaker.said) == answers  # every word said was heard once, and posted
    now = session_of(live_server, session["id"])
    assert now["step"] == answers and now["belief"]["top"][0]["goal"]["index"] == goal
    assert page.locator("#confident").is_visible()  # "The robot is confident it knows your task."
    assert int(page.locator("[data-testid=belief] li").first.get_attribute("data-goal")) == goal
    assert log.errors == []
