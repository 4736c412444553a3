"""From a recording to the paper's signal (III-A.3): 12 MFCC per frame, then the DTW distance
to each of 20 base words the teacher never uses; the 20 distances are the signal.

`SignalExtractor` holds the base words' MFCC (computed once) and turns one recording into one
(20,) signal. It is pure computation after construction: numpy in, numpy out.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pathlib

import librosa
import numpy as np
import scipy.fft

# librosa loads its submodules lazily; the ones used here (with the scipy.signal and numba
# ufuncs they pull in, ~1.5 s) are loaded now, so that importing this module is the import
# cost and the first word only pays what warm_up() pays.
from librosa import filters as _filters, power_to_db as _power_to_db, stft as _stft  # noqa: F401
from librosa.core import audio as _audio  # noqa: F401  (resample)
from librosa.util import utils as _utils  # noqa: F401

from speech import endpoint
from speech.decode import Audio, decode, prepare
from speech.dtw import dtw_distances
from speech.errors import AudioError, DatabaseError
from speech.params import (
    AUDIO_SUFFIXES, BASE_WORDS, CEPSTRAL_MEAN_NORMALISATION, FINGERPRINT, FMAX, FMIN, LOG_SIGNAL,
    MFCC_HOP, N_BASE, N_FFT, N_MELS, N_MFCC, SAMPLE_RATE, WIN_LENGTH,
)

__all__ = ["SignalExtractor", "signal_of", "mfcc", "N_BASE", "SAMPLE_RATE", "BASE_WORDS"]


@functools.cache
def _mel_basis() -> np.ndarray:
    return librosa.filters.mel(sr=SAMPLE_RATE, n_fft=N_FFT, n_mels=N_MELS, fmin=FMIN, fmax=FMAX)


def mfcc(samples: np.ndarray) -> np.ndarray:
    """(frames, 12) MFCC of 16 kHz samples: c1..c12, c0 dropped.

    The same numbers as `librosa.feature.mfcc(y, sr=16000, n_mfcc=13, n_fft=400, hop_length=160,
    win_length=400, n_mels=40, fmin=20, fmax=8000)[1:]` (a test checks it), with the mel basis
    built once per process instead of on every call.
    """
    y = np.asarray(samples, dtype=np.float32)
    spec = np.abs(librosa.stft(y, n_fft=N_FFT, hop_length=MFCC_HOP, win_length=WIN_LENGTH)) ** 2
    log_mel = librosa.power_to_db(_mel_basis() @ spec)
    c = scipy.fft.dct(log_mel, axis=-2, type=2, norm="ortho")[1 : N_MFCC + 1]
    c = c.T.astype(np.float64)
    if CEPSTRAL_MEAN_NORMALISATION:
        c = c - c.mean(axis=0)
    return c


def word_mfcc(mono16k: np.ndarray) -> np.ndarray:
    """MFCC of the word inside checked 16 kHz samples: trim silence, normalise level, MFCC."""
    return mfcc(endpoint.normalise(endpoint.trim(mono16k)))


class SignalExtractor:
    """Turns a recording into its signal: DTW distances to the base words (log, see params).

    Build with `default()` (the shipped base words) or `from_dir(path)` (the teacher's own 20
    recordings); the constructor takes the base words' MFCC sequences directly.
    """

    def __init__(self, base_mfcc: list[np.ndarray], names: tuple[str, ...] = BASE_WORDS):
        if len(base_mfcc) != N_BASE or len(names) != N_BASE:
            raise ValueError(f"a base set has exactly {N_BASE} words, got {len(base_mfcc)}")
        self.names = tuple(names)
        self._bases = np.ascontiguousarray(np.concatenate(base_mfcc), dtype=np.float64)
        self._offsets = np.cumsum([0] + [len(b) for b in base_mfcc]).astype(np.int64)
        digest = hashlib.sha256(FINGERPRINT.encode())
        digest.update(self._bases.tobytes())
        digest.update(self._offsets.tobytes())
        self.fingerprint = digest.hexdigest()[:24]
        """Identifies base words + parameters: part of the feature-cache key."""

    @classmethod
    @functools.cache
    def default(cls) -> "SignalExtractor":
        """The extractor on the shipped base words (espeak-ng; scripts/make_base_words.py),
        built once per process."""
        return cls.from_dir(pathlib.Path(__file__).parent / "data" / "base")

    @classmethod
    def from_dir(cls, path: str | os.PathLike) -> "SignalExtractor":
        """A base set recorded by the user: a folder of exactly 20 WAV/FLAC/OGG recordings. If
        they are named after the paper's base words (error.wav, ...), the signal keeps the
        paper's order; otherwise any 20 words work, in file-name order."""
        folder = pathlib.Path(path)
        if not folder.is_dir():
            raise DatabaseError(f"The base-word folder {folder} does not exist.")
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in AUDIO_SUFFIXES)
        if len(files) != N_BASE:
            raise DatabaseError(
                f"The base-word folder {folder} must hold exactly {N_BASE} recordings "
                f"(WAV, FLAC or OGG); it holds {len(files)}."
            )
        by_name = {p.stem.lower(): p for p in files}
        if set(by_name) == set(BASE_WORDS):
            files = [by_name[w] for w in BASE_WORDS]
        base = []
        for p in files:
            try:
                base.append(word_mfcc(decode(p)[0]))
            except AudioError as exc:
                raise DatabaseError(f"Base word {p} cannot be used: {exc}") from exc
        return cls(base, tuple(p.stem.lower() for p in files))

    def signal(self, audio: Audio) -> np.ndarray:
        """(20,) float64 signal of a recording given as bytes or a path. Raises AudioError."""
        samples, _ = decode(audio)
        return self._signal_checked(samples)

    def signal_from_samples(self, samples: np.ndarray, sample_rate: int) -> np.ndarray:
        """(20,) signal of raw samples (frames, or frames x channels) at any rate."""
        return self._signal_checked(prepare(samples, sample_rate))

    def _signal_checked(self, mono16k: np.ndarray) -> np.ndarray:
        d = dtw_distances(word_mfcc(mono16k), self._bases, self._offsets)
        return np.log1p(d) if LOG_SIGNAL else d

    def warm_up(self) -> None:
        """Pay one-off costs now (numba kernel load or compile, librosa/FFT first calls), not on
        the first word a teacher speaks. The server calls this at start-up."""
        t = np.arange(int(0.5 * SAMPLE_RATE)) / SAMPLE_RATE
        tone = 0.1 * np.sin(2 * np.pi * 220 * t) * np.hanning(len(t))
        self.signal_from_samples(tone, SAMPLE_RATE)
        self.signal_from_samples(np.repeat(tone[::2, None], 2, axis=1), SAMPLE_RATE // 2)


def signal_of(audio: Audio) -> np.ndarray:
    """(20,) signal of a recording with the shipped base words."""
    return SignalExtractor.default().signal(audio)
