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


# Each take (samples at `rate`), then a second of silence, through a fresh detector as the page
# builds it (its minimum of speech from audio.js), in 2048-sample chunks: the first event that
# is not a start ("word", "short", or null for nothing).
HEAR = """async ([takes, rate]) => {
  const { VoiceDetector } = await import('/listening.js');
  const { MIN_SECONDS } = await import('/audio.js');
  return takes.map((samples) => {
    const pcm = new Float32Array(samples.length + rate);
    pcm.set(samples);
    const detector = new VoiceDetector(rate, MIN_SECONDS);
    for (let at = 0; at < pcm.length; at += 2048) {
      const e = detector.push(pcm.slice(at, at + 2048));
      if (e && e.type !== 'start') return e.type;
    }
    return null;
  });
}"""


@pytest.mark.xfail(strict=True, reason="hands-free drops most short words of the shipped speaker "
                   "as too short: of the 24 takes of 'good' and 'bad' it hears 4 (the part above "
                   "the noise floor + 15 dB lasts 0.09-0.3 s, under MIN_SECONDS = 0.3 s)")
def test_short_words_of_the_shipped_speaker_are_heard_as_words(page):
    """The scripted teacher's words ("good", "bad"), the shipped takes, at the 48 kHz a
    microphone gives: a person's word should be heard nine times in ten at least."""
    import soundfile
    from scipy.signal import resample_poly

    from parlance.speech.database import shipped_database_dir

    takes = [resample_poly(soundfile.read(f)[0], 3, 1).astype("float32").tolist()
             for word in ("good", "bad")
             for f in sorted((shipped_database_dir() / word).glob("*.flac"))]
    heard = page.evaluate(HEAR, [takes, 48000])
    assert heard.count("word") >= 0.9 * len(takes), heard
