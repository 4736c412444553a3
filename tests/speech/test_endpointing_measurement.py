"""docs/speech/measure_endpointing.py: its exact word edges for the shipped takes are right, and
its reference detector (WebRTC's VAD, webrtcvad-wheels, the test extra) has the bias it
subtracts."""

from __future__ import annotations

import importlib.util
import pathlib

import numpy as np
import pytest

from parlance.speech.database import shipped_database_dir
from parlance.speech.decode import decode

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("measure_endpointing",
                                              ROOT / "docs" / "speech" / "measure_endpointing.py")
measure_endpointing = importlib.util.module_from_spec(spec)
spec.loader.exec_module(measure_endpointing)


@pytest.mark.parametrize("take", ["yes/yes-00", "stop/stop-07", "south/south-11"])
def test_the_shipped_takes_true_word_is_where_their_draws_put_it(take):
    path = shipped_database_dir() / f"{take}.flac"
    samples = decode(path)[0]
    (start, stop), _ = measure_endpointing.database_truth(path, len(samples))
    word, silence = samples[start:stop], np.concatenate([samples[:start], samples[stop:]])
    # The added silence holds only the room noise, 15-35 dB under the word.
    assert 20 * np.log10(np.abs(word).max() / np.abs(silence).max()) > 10
    # The word's first and last 10 ms are already louder than the silence's noise.
    noise = np.sqrt(np.mean(silence**2))
    assert np.abs(word[:160]).max() > 2 * noise and np.abs(word[-160:]).max() > 2 * noise


def test_the_reference_detector_starts_on_time_and_ends_late_by_its_overhang_on_clean_words():
    pytest.importorskip("webrtcvad", reason="webrtcvad-wheels (the test extra) is not installed")
    start, end = measure_endpointing.vad_bias()  # median over the shipped base words, samples
    assert abs(start) <= 160 and 0 < end < 0.1 * 16000
