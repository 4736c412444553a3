"""webui/listening.js: the hands-free voice detector, run in the browser on synthetic PCM."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.browser

# Feeds `parts` ([seconds, amplitude] pieces: amplitude 0 is digital silence, otherwise a 220 Hz
# tone on a -60 dBFS noise floor) in 2048-sample chunks at 48 kHz; returns the events.
RUN = """async (parts) => {
  const { VoiceDetector } = await import('/listening.js');
  const rate = 48000;
  let seed = 1;
  const noise = () => { seed = (seed * 16807) % 2147483647; return (seed / 2147483647 - 0.5) * 0.0035; };
  const total = parts.reduce((n, [s]) => n + Math.round(s * rate), 0);
  const pcm = new Float32Array(total);
  let i = 0;
  for (const [seconds, amp] of parts) {
    for (let k = 0; k < Math.round(seconds * rate); k++, i++) {
      pcm[i] = amp === 0 ? 0 : noise() + amp * Math.sin(2 * Math.PI * 220 * i / rate);
    }
  }
  const detector = new VoiceDetector(rate, 0.3);
  const events = [];
  for (let at = 0; at < total; at += 2048) {
    const e = detector.push(pcm.slice(at, at + 2048));
    if (e) events.push({ type: e.type, at: (at + 2048) / rate, seconds: e.seconds ?? null,
                         samples: e.pcm ? e.pcm.length : null });
  }
  return events;
}"""


@pytest.fixture
def page(browser_without_mic, open_page):
    return open_page(browser_without_mic)[0]


def test_silence_a_word_and_silence_give_one_word_with_a_margin_on_each_side(page):
    events = page.evaluate(RUN, [[0.8, 1e-9], [0.6, 0.1], [1.2, 1e-9]])
    assert [e["type"] for e in events] == ["start", "word"]
    word = events[1]
    # 0.6 s of speech plus up to 0.25 s before and 0.2 s after (chunks of 43 ms).
    assert 0.6 <= word["seconds"] <= 0.6 + 0.25 + 0.2 + 0.05
    assert 1.4 + 0.45 <= word["at"] <= 1.4 + 0.5 + 0.1  # posted once 0.5 s of quiet followed


def test_a_pause_inside_a_word_does_not_cut_it_in_two(page):
    events = page.evaluate(RUN, [[0.5, 1e-9], [0.3, 0.1], [0.25, 1e-9], [0.3, 0.1], [1.0, 1e-9]])
    assert [e["type"] for e in events] == ["start", "word"]
    assert events[1]["seconds"] >= 0.85


def test_a_cough_shorter_than_the_speech_minimum_is_dropped_and_a_word_after_it_is_heard(page):
    events = page.evaluate(RUN, [[0.5, 1e-9], [0.15, 0.2], [1.0, 1e-9], [0.5, 0.1], [1.0, 1e-9]])
    assert [e["type"] for e in events] == ["start", "short", "start", "word"]
    assert events[1]["seconds"] < 0.3


def test_silence_and_a_dead_microphone_are_never_a_word(page):
    assert page.evaluate(RUN, [[2.0, 1e-9]]) == []
    assert page.evaluate(RUN, [[2.0, 0]]) == []
