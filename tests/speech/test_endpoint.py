"""speech/endpoint.py: trimming keeps the word and drops the silence, also in noise."""

from __future__ import annotations

import numpy as np
import pytest

from speech import endpoint
from speech.params import SAMPLE_RATE, TARGET_RMS

from .conftest import base_word

TOLERANCE_S = 0.06
"""The trimmed clip may start or end up to 60 ms from the word's true edges (the endpointer
keeps 30 ms of padding; the weakest consonant may sink into the noise)."""


def with_noise(word, snr_db, lead_s=0.6, tail_s=0.5, seed=0, pink=False):
    rng = np.random.default_rng(seed)
    lead, tail = int(lead_s * SAMPLE_RATE), int(tail_s * SAMPLE_RATE)
    x = np.concatenate([np.zeros(lead), word, np.zeros(tail)])
    noise = rng.standard_normal(len(x))
    if pink:
        spectrum = np.fft.rfft(noise) / np.sqrt(np.maximum(np.fft.rfftfreq(len(x), 1 / SAMPLE_RATE), 20))
        noise = np.fft.irfft(spectrum, len(x))
        noise /= noise.std()
    word_rms = np.sqrt(np.mean(word[np.abs(word) > 0.01 * np.abs(word).max()] ** 2))
    return x + noise * word_rms * 10 ** (-snr_db / 20), lead, lead + len(word)


def true_edges(word):
    loud = np.flatnonzero(np.abs(word) > 0.01 * np.abs(word).max())
    return loud[0], loud[-1]


@pytest.mark.parametrize("name", ["computer", "track", "kinds", "alone", "semantic"])
@pytest.mark.parametrize("pink", [False, True])
def test_trimming_keeps_the_word_and_drops_the_silence_at_20_db_snr(name, pink):
    word = base_word(name)
    first, last = true_edges(word)
    clip, offset, _ = with_noise(word, snr_db=20, pink=pink, seed=len(name))
    start, stop = endpoint.speech_bounds(clip)
    tol = TOLERANCE_S * SAMPLE_RATE
    assert abs(start - (offset + first)) < tol, (start - offset - first) / SAMPLE_RATE
    assert abs(stop - (offset + last)) < tol, (stop - offset - last) / SAMPLE_RATE


def test_trimming_a_clean_clip_keeps_the_word():
    word = base_word("distribution")
    first, last = true_edges(word)
    clip = np.concatenate([np.zeros(8000), word, np.zeros(8000)])
    start, stop = endpoint.speech_bounds(clip)
    assert 8000 + first - 0.06 * SAMPLE_RATE < start <= 8000 + first
    assert 8000 + last <= stop < 8000 + last + 0.06 * SAMPLE_RATE


def test_a_clip_that_is_all_speech_is_not_cut_into():
    word = base_word("reinforcement")
    first, last = true_edges(word)
    start, stop = endpoint.speech_bounds(word[first : last + 1])
    assert stop - start > 0.9 * (last - first)


def test_speech_seconds_measures_the_word_without_its_padding():
    t = np.arange(int(0.2 * SAMPLE_RATE)) / SAMPLE_RATE
    clip = np.concatenate([np.zeros(8000), 0.3 * np.sin(2 * np.pi * 300 * t), np.zeros(8000)])
    assert endpoint.speech_seconds(clip) == pytest.approx(0.2, abs=0.015)


def test_normalise_removes_dc_and_sets_a_fixed_rms():
    x = 0.5 + 0.01 * np.sin(np.arange(4000) / 7.0)
    y = endpoint.normalise(x)
    assert abs(y.mean()) < 1e-12
    assert np.sqrt(np.mean(y**2)) == pytest.approx(TARGET_RMS)
