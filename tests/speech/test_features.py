"""speech/features.py: MFCC as librosa computes them, and the 20-dim signal."""

from __future__ import annotations

import shutil

import librosa
import numpy as np
import pytest
import soundfile as sf

from parlance.speech.database import shipped_database_dir
from parlance.speech.errors import AudioError, DatabaseError
from parlance.speech.features import N_BASE, SAMPLE_RATE, SignalExtractor, mfcc, signal_of
from parlance.speech.frontend import SETTINGS
from parlance.speech.params import BASE_VOICES, BASE_WORDS

from .conftest import base_word, encode

STEREO_48K_TOLERANCE = 0.02
"""A stereo 48 kHz file and its mono 16 kHz version give signals within 0.02 of each other in
every dimension, i.e. DTW distances within 2 % (signals are log(1 + distance); two takes of one
word typically differ by ~0.05 and two words by ~0.2): the resampler's filter and 16-bit
rounding change the samples slightly, and may move the word's weak edge by a frame (0.0104 on
grasp-03), nothing more."""


@pytest.mark.parametrize("frontend", [SETTINGS["default"], SETTINGS["paper"]], ids=["default", "paper"])
def test_mfcc_is_librosa_mfcc_without_c0_minus_its_mean_if_normalised(frontend):
    y = np.random.default_rng(0).standard_normal(SAMPLE_RATE).astype(np.float32) * 0.1
    expected = librosa.feature.mfcc(
        y=y, sr=SAMPLE_RATE, n_mfcc=13, n_fft=400, hop_length=160, win_length=400, n_mels=40,
        fmin=frontend.fmin, fmax=frontend.fmax,
    )[1:].T
    if frontend.cmn:
        expected = expected - expected.mean(axis=0)
    got = mfcc(y, frontend)
    assert got.shape == (101, 12)
    np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-3)


def test_the_default_base_set_has_every_voice_and_a_20_dim_signal():
    extractor = SignalExtractor.default()
    assert extractor.voices == len(BASE_VOICES) == 3
    assert extractor.signal(encode(base_word("vision"))).shape == (N_BASE,)
    paper = SignalExtractor.default(SETTINGS["paper"])
    assert paper.voices == 1 and paper.fingerprint != extractor.fingerprint


def test_signal_is_20_finite_log_distances():
    signal = signal_of(encode(base_word("vision")))
    assert N_BASE == 20 and signal.shape == (20,) and signal.dtype == np.float64
    assert np.all(np.isfinite(signal))


def test_a_base_word_is_nearest_to_itself_and_at_distance_zero_with_its_own_voice_alone():
    extractor, one_voice = SignalExtractor.default(), SignalExtractor.default(SETTINGS["one-voice"])
    for i, name in enumerate(["error", "track", "nature"]):
        clip = encode(base_word(name))
        assert np.argmin(extractor.signal(clip)) == BASE_WORDS.index(name)
        assert one_voice.signal(clip)[BASE_WORDS.index(name)] == pytest.approx(0.0, abs=1e-9)


def test_the_standardised_setting_standardises_the_log_distances_across_the_base_words():
    clip = encode(sf.read(shipped_database_dir() / "left" / "left-02.flac", dtype="float64")[0])
    raw = SignalExtractor.default().signal(clip)
    signal = SignalExtractor.default(SETTINGS["standardised"]).signal(clip)
    assert signal.mean() == pytest.approx(0.0, abs=1e-12) and signal.std() == pytest.approx(1.0)
    np.testing.assert_allclose(signal, (raw - raw.mean()) / raw.std(), atol=1e-12)
    assert np.argmin(signal) == np.argmin(raw) and not np.allclose(raw, signal)


def test_signal_from_bytes_path_and_samples_agree(tmp_path):
    clip = base_word("century")
    data = encode(clip, subtype="FLOAT")
    path = tmp_path / "c.wav"
    path.write_bytes(data)
    extractor = SignalExtractor.default()
    np.testing.assert_array_equal(extractor.signal(data), extractor.signal(path))
    np.testing.assert_allclose(
        extractor.signal(data), extractor.signal_from_samples(clip, SAMPLE_RATE), atol=1e-6
    )


def test_stereo_48k_gives_the_signal_of_its_mono_16k_version():
    mono = sf.read(shipped_database_dir() / "grasp" / "grasp-03.flac", dtype="float64")[0]
    up = librosa.resample(mono, orig_sr=SAMPLE_RATE, target_sr=48000, res_type="soxr_hq")
    stereo = np.stack([up, up], axis=1)
    extractor = SignalExtractor.default()
    a = extractor.signal(encode(mono, SAMPLE_RATE, "FLAC", "PCM_16"))
    b = extractor.signal(encode(stereo, 48000, "FLAC", "PCM_16"))
    np.testing.assert_allclose(b, a, atol=STEREO_48K_TOLERANCE)


def test_bad_input_raises_audio_error():
    with pytest.raises(AudioError):
        signal_of(b"RIFF....WAVEnot really")
    with pytest.raises(AudioError, match="silent"):
        SignalExtractor.default().signal_from_samples(np.zeros(8000), SAMPLE_RATE)


def test_default_extractor_is_built_once_per_process():
    assert SignalExtractor.default() is SignalExtractor.default()


def test_a_user_base_set_is_a_folder_of_20_recordings(tmp_path):
    shipped = SignalExtractor.default(SETTINGS["one-voice"])  # the shipped en-gb voice alone
    folder = tmp_path / "mine"
    folder.mkdir()
    # Named after the paper's base words, in another format: same signal, paper order.
    for name in BASE_WORDS:
        (folder / f"{name.capitalize()}.wav").write_bytes(encode(base_word(name), subtype="FLOAT"))
    mine = SignalExtractor.from_dir(folder)
    assert mine.names == BASE_WORDS
    clip = encode(base_word("kinds"))
    np.testing.assert_allclose(mine.signal(clip), shipped.signal(clip), atol=1e-4)
    # Any 20 recordings work, in file-name order (here the paper's order reversed).
    other = tmp_path / "other"
    other.mkdir()
    for i, name in enumerate(reversed(BASE_WORDS)):
        shutil.copy(folder / f"{name.capitalize()}.wav", other / f"w{i:02d}.wav")
    reordered = SignalExtractor.from_dir(other)
    assert reordered.names[0] == "w00"
    np.testing.assert_allclose(reordered.signal(clip), mine.signal(clip)[::-1], atol=1e-12)
    assert reordered.fingerprint != mine.fingerprint  # so their cached signals never mix


def test_a_user_base_set_must_hold_exactly_20_recordings(tmp_path):
    with pytest.raises(DatabaseError, match="does not exist"):
        SignalExtractor.from_dir(tmp_path / "nope")
    (tmp_path / "a.wav").write_bytes(encode(base_word("error")))
    with pytest.raises(DatabaseError, match=f"{tmp_path}.*exactly 20.*holds 1"):
        SignalExtractor.from_dir(tmp_path)


def test_warm_up_runs_and_changes_nothing():
    extractor = SignalExtractor.default()
    clip = encode(base_word("axons"))
    before = extractor.signal(clip)
    extractor.warm_up()
    np.testing.assert_array_equal(extractor.signal(clip), before)
