"""speech/decode.py: what is accepted, and each rejection with a message a person understands."""

from __future__ import annotations

import numpy as np
import pytest

from parlance.speech.decode import MAX_SECONDS, MIN_SPEECH_SECONDS, decode, prepare
from parlance.speech.errors import AudioError
from parlance.speech.params import SAMPLE_RATE

from .conftest import base_word, encode, tone


def padded(word: np.ndarray, pad_s: float = 0.3, noise: float = 1e-3, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pad = np.zeros(int(pad_s * SAMPLE_RATE))
    x = np.concatenate([pad, word, pad])
    return x + noise * rng.standard_normal(len(x))


@pytest.mark.parametrize("fmt", ["WAV", "FLAC", "OGG"])
def test_reads_wav_flac_ogg_from_bytes_and_path(fmt, tmp_path):
    clip = padded(base_word())
    data = encode(clip, fmt=fmt)
    samples, rate = decode(data)
    assert rate == SAMPLE_RATE and samples.dtype == np.float32 and samples.ndim == 1
    assert abs(len(samples) - len(clip)) < 0.01 * SAMPLE_RATE
    path = tmp_path / f"clip.{fmt.lower()}"
    path.write_bytes(data)
    np.testing.assert_array_equal(decode(path)[0], samples)
    np.testing.assert_array_equal(decode(str(path))[0], samples)


def test_mixes_channels_by_averaging_and_resamples_to_16k():
    clip = padded(base_word())
    stereo = np.stack([clip, 0.5 * clip], axis=1)
    samples, rate = decode(encode(stereo, rate=SAMPLE_RATE, subtype="FLOAT"))
    np.testing.assert_allclose(samples, 0.75 * clip, atol=1e-6)
    samples48, _ = decode(encode(np.repeat(clip, 3), rate=48000, subtype="FLOAT"))
    assert abs(len(samples48) - len(clip)) <= 1


def test_rejects_what_is_not_audio(tmp_path):
    with pytest.raises(AudioError, match="not a recording we can read.*WAV, FLAC or OGG"):
        decode(b"this is plain text, not a sound file at all")
    text = tmp_path / "notes.wav"
    text.write_text("hello")
    with pytest.raises(AudioError, match="not a recording we can read"):
        decode(text)
    with pytest.raises(AudioError, match="no audio file at"):
        decode(tmp_path / "missing.wav")


def test_rejects_empty_input():
    with pytest.raises(AudioError, match="empty"):
        decode(b"")
    with pytest.raises(AudioError, match="empty"):
        decode(encode(np.zeros(0)))
    with pytest.raises(AudioError, match="empty"):
        prepare(np.zeros((0, 2)), SAMPLE_RATE)


def test_rejects_under_a_tenth_of_a_second_of_speech():
    blip = tone(0.05)
    with pytest.raises(AudioError, match=r"only 0\.0\d s of speech.*at least 0\.10 s") as info:
        decode(encode(padded(blip, pad_s=0.5)))
    assert str(info.value)[0].isupper() and str(info.value).endswith(".")
    assert MIN_SPEECH_SECONDS == 0.1


@pytest.mark.parametrize("measured, quoted", [(0.0996, "0.09"), (0.0999999, "0.09"), (0.05, "0.05")])
def test_a_take_just_under_the_limit_is_quoted_rounded_down_so_the_message_agrees_with_itself(
    monkeypatch, measured, quoted
):
    from parlance.speech import decode

    monkeypatch.setattr(decode.endpoint, "speech_seconds", lambda samples: measured)
    with pytest.raises(AudioError) as info:
        prepare(tone(0.5), SAMPLE_RATE)
    assert f"only {quoted} s of speech" in str(info.value)
    assert "at least 0.10 s" in str(info.value)


def test_rejects_over_ten_seconds():
    with pytest.raises(AudioError, match=r"11\.0 s long.*under 10 s"):
        decode(encode(padded(tone(10.4), pad_s=0.3)))
    with pytest.raises(AudioError, match="under 10 s"):
        prepare(tone(10.5), SAMPLE_RATE)
    assert MAX_SECONDS == 10.0


def test_rejects_silence():
    with pytest.raises(AudioError, match="silent.*microphone"):
        decode(encode(np.zeros(SAMPLE_RATE)))
    with pytest.raises(AudioError, match="silent"):
        decode(encode(np.full(SAMPLE_RATE, 0.2)))  # DC only is silence too


def test_rejects_values_that_are_not_finite():
    clip = padded(base_word())
    clip[1000] = np.nan
    with pytest.raises(AudioError, match="not finite"):
        decode(encode(clip, subtype="FLOAT"))
    clip[1000] = np.inf
    with pytest.raises(AudioError, match="not finite"):
        prepare(clip, SAMPLE_RATE)


def test_rejects_samples_that_are_not_numbers():
    with pytest.raises(AudioError, match="not a recording"):
        prepare(np.array(["a", "b"]), SAMPLE_RATE)
