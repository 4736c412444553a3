"""speech/endpoint.py: trimming keeps the word and drops the silence, also in noise."""

from __future__ import annotations

import numpy as np
import pytest

from parlance.speech import endpoint
from parlance.speech.params import SAMPLE_RATE, TARGET_RMS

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


def vowel_and_coda(coda_db, gap_s=0.0, coda_s=0.08, seed=0):
    """0.4 s of room noise (pink, 0.01 RMS), a 0.25 s vowel (150 Hz and its harmonics) 30 dB
    above it, then after gap_s a noise-like coda above 3 kHz (a fricative or a stop's release)
    whose power is coda_db relative to the noise's, then 0.4 s of noise. Returns the clip and
    the sample where the vowel ends and where the coda ends."""
    import scipy.signal

    rng = np.random.default_rng(seed)
    t = np.arange(int(0.25 * SAMPLE_RATE)) / SAMPLE_RATE
    vowel = sum(np.sin(2 * np.pi * 150 * k * t) / k for k in range(1, 20))
    vowel *= 0.3 / np.sqrt(np.mean(vowel**2))
    coda = scipy.signal.sosfilt(scipy.signal.butter(6, 3000, "highpass", fs=SAMPLE_RATE, output="sos"),
                                rng.standard_normal(int(coda_s * SAMPLE_RATE)))
    coda *= 0.01 * 10 ** (coda_db / 20) / np.sqrt(np.mean(coda**2))
    lead, gap, tail = (int(s * SAMPLE_RATE) for s in (0.4, gap_s, 0.4))
    spectrum = np.fft.rfft(rng.standard_normal(lead + len(t) + gap + len(coda) + tail))
    freqs = np.fft.rfftfreq(2 * len(spectrum) - 2, 1 / SAMPLE_RATE)
    noise = np.fft.irfft(spectrum / np.sqrt(np.maximum(freqs, 20)))
    x = np.pad(noise * 0.01 / noise.std(), (0, 1))[: lead + len(t) + gap + len(coda) + tail]
    vowel_end = lead + len(t)
    x[lead:vowel_end] += vowel
    x[vowel_end + gap : vowel_end + gap + len(coda)] += coda
    return x, vowel_end, vowel_end + gap + len(coda)


@pytest.mark.parametrize("gap_s", [0.0, 0.05], ids=["fricative", "release-after-closure"])
def test_a_weak_noise_like_coda_below_the_noise_of_the_whole_band_is_kept(gap_s):
    # The coda's power is 3 dB under the room noise's: in the whole band it is not there at
    # all, above 2 kHz it stands far out of the (pink) noise, as "six" or "jet" does.
    clip, vowel_end, coda_end = vowel_and_coda(coda_db=-3, gap_s=gap_s)
    pad = endpoint.PAD_SECONDS * SAMPLE_RATE
    stop = endpoint.speech_bounds(clip)[1]
    assert coda_end <= stop <= coda_end + pad + 0.02 * SAMPLE_RATE, (stop - coda_end) / SAMPLE_RATE
    # Without the weak edges (the endpointer before issue 12) the coda was cut off.
    assert endpoint.speech_bounds(clip, weak_edges=False)[1] < vowel_end + pad + 0.02 * SAMPLE_RATE


@pytest.mark.parametrize("seed", range(3))
def test_the_stationary_noise_around_a_word_is_not_kept(seed):
    clip, vowel_end, _ = vowel_and_coda(coda_db=-60, seed=seed)  # no coda: only room noise
    start, stop = endpoint.speech_bounds(clip)
    slack = endpoint.PAD_SECONDS * SAMPLE_RATE + 0.03 * SAMPLE_RATE
    assert 0.4 * SAMPLE_RATE - slack < start and stop < vowel_end + slack, (start, stop, vowel_end)
