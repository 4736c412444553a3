"""From a recording to the paper's signal (III-A.3): 12 MFCC per frame, then the DTW distance
to each of 20 base words the teacher never uses; the 20 distances are the signal. The shipped
base words are spoken by several voices (`speech.params.BASE_VOICES`); a recording's distance to
a base word is the mean over its voices, so the signal stays 20-dimensional.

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

from parlance.speech import endpoint
from parlance.speech.decode import Audio, decode, prepare
from parlance.speech.dtw import dtw_distances
from parlance.speech.errors import AudioError, DatabaseError
from parlance.speech.frontend import DEFAULT, FrontEnd
from parlance.speech.params import (
    AUDIO_SUFFIXES, BASE_WORDS, FINGERPRINT, LOG_SIGNAL, MFCC_HOP, N_BASE, N_FFT, N_MELS, N_MFCC,
    SAMPLE_RATE, WIN_LENGTH,
)

BASE_DIR = pathlib.Path(__file__).parent / "data" / "base"
"""The shipped base words: BASE_DIR/<voice>/<word>.flac (scripts/make_base_words.py)."""

__all__ = ["SignalExtractor", "signal_of", "mfcc", "N_BASE", "SAMPLE_RATE", "BASE_WORDS"]


@functools.cache
def _mel_basis(fmin: float, fmax: float) -> np.ndarray:
    return librosa.filters.mel(sr=SAMPLE_RATE, n_fft=N_FFT, n_mels=N_MELS, fmin=fmin, fmax=fmax)


def mfcc(samples: np.ndarray, frontend: FrontEnd = DEFAULT) -> np.ndarray:
    """(frames, 12) MFCC of 16 kHz samples: c1..c12, c0 dropped, minus their mean over the
    utterance if `frontend.cmn`.

    Before the mean subtraction, the same numbers as `librosa.feature.mfcc(y, sr=16000,
    n_mfcc=13, n_fft=400, hop_length=160, win_length=400, n_mels=40, fmin=frontend.fmin,
    fmax=frontend.fmax)[1:]` (a test checks it), with the mel basis built once per process.
    """
    y = np.asarray(samples, dtype=np.float32)
    spec = np.abs(librosa.stft(y, n_fft=N_FFT, hop_length=MFCC_HOP, win_length=WIN_LENGTH)) ** 2
    log_mel = librosa.power_to_db(_mel_basis(frontend.fmin, frontend.fmax) @ spec)
    c = scipy.fft.dct(log_mel, axis=-2, type=2, norm="ortho")[1 : N_MFCC + 1]
    c = c.T.astype(np.float64)
    if frontend.cmn:
        c = c - c.mean(axis=0)
    return c


def word_mfcc(mono16k: np.ndarray, frontend: FrontEnd = DEFAULT) -> np.ndarray:
    """MFCC of the word inside checked 16 kHz samples: trim silence, normalise level, MFCC."""
    return mfcc(endpoint.normalise(endpoint.trim(mono16k, frontend.weak_edges)), frontend)


class SignalExtractor:
    """Turns a recording into its signal: DTW distances to the base words (log, see params).

    Build with `default()` (the shipped base words) or `from_dir(path)` (the teacher's own 20
    recordings); the constructor takes the base words' MFCC sequences directly: `voices` takes
    of each of the 20 words, voice after voice (all 20 words of the first voice, then ...).
    """

    def __init__(self, base_mfcc: list[np.ndarray], names: tuple[str, ...] = BASE_WORDS,
                 frontend: FrontEnd = DEFAULT, voices: int = 1):
        if len(names) != N_BASE or len(base_mfcc) != N_BASE * voices:
            raise ValueError(f"a base set has exactly {N_BASE} words per voice, got "
                             f"{len(base_mfcc)} recordings for {voices} voice(s)")
        self.names = tuple(names)
        self.frontend = frontend
        self.voices = voices
        self._bases = np.ascontiguousarray(np.concatenate(base_mfcc), dtype=np.float64)
        self._offsets = np.cumsum([0] + [len(b) for b in base_mfcc]).astype(np.int64)
        digest = hashlib.sha256(FINGERPRINT.encode())
        digest.update(repr((frontend, voices)).encode())
        digest.update(self._bases.tobytes())
        digest.update(self._offsets.tobytes())
        self.fingerprint = digest.hexdigest()[:24]
        """Identifies base words + parameters: part of the feature-cache key."""

    @classmethod
    @functools.cache
    def default(cls, frontend: FrontEnd = DEFAULT) -> "SignalExtractor":
        """The extractor on the shipped base words (espeak-ng, `frontend.voices`;
        scripts/make_base_words.py), built once per process and front-end."""
        base, names = [], BASE_WORDS
        for voice in frontend.voices:
            files, names = _base_files(BASE_DIR / voice)
            base += _base_mfcc(files, frontend)
        return cls(base, names, frontend, len(frontend.voices))

    @classmethod
    def from_dir(cls, path: str | os.PathLike, frontend: FrontEnd = DEFAULT) -> "SignalExtractor":
        """A base set recorded by the user: a folder of exactly 20 WAV/FLAC/OGG recordings. If
        they are named after the paper's base words (error.wav, ...), the signal keeps the
        paper's order; otherwise any 20 words work, in file-name order."""
        files, names = _base_files(pathlib.Path(path))
        return cls(_base_mfcc(files, frontend), names, frontend, 1)

    def signal(self, audio: Audio) -> np.ndarray:
        """(20,) float64 signal of a recording given as bytes or a path. Raises AudioError."""
        samples, _ = decode(audio)
        return self._signal_checked(samples)

    def signal_from_samples(self, samples: np.ndarray, sample_rate: int) -> np.ndarray:
        """(20,) signal of raw samples (frames, or frames x channels) at any rate."""
        return self._signal_checked(prepare(samples, sample_rate))

    def _signal_checked(self, mono16k: np.ndarray) -> np.ndarray:
        d = dtw_distances(word_mfcc(mono16k, self.frontend), self._bases, self._offsets,
                          self.frontend.dtw_band, self.frontend.dtw_symmetric2)
        d = d.reshape(self.voices, N_BASE).mean(axis=0)
        signal = np.log1p(d) if LOG_SIGNAL else d
        if self.frontend.standardise and signal.std() > 0:
            signal = (signal - signal.mean()) / signal.std()
        return signal

    def warm_up(self) -> None:
        """Pay one-off costs now (numba kernel load or compile, librosa/FFT first calls), not on
        the first word a teacher speaks. The server calls this at start-up."""
        t = np.arange(int(0.5 * SAMPLE_RATE)) / SAMPLE_RATE
        tone = 0.1 * np.sin(2 * np.pi * 220 * t) * np.hanning(len(t))
        self.signal_from_samples(tone, SAMPLE_RATE)
        self.signal_from_samples(np.repeat(tone[::2, None], 2, axis=1), SAMPLE_RATE // 2)


def _base_files(folder: pathlib.Path) -> tuple[list[pathlib.Path], tuple[str, ...]]:
    """The 20 recordings of a base-word folder, in the paper's order if named after its base
    words (else in file-name order), and their names."""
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
    return files, tuple(p.stem.lower() for p in files)


def _base_mfcc(files: list[pathlib.Path], frontend: FrontEnd) -> list[np.ndarray]:
    base = []
    for p in files:
        try:
            base.append(word_mfcc(decode(p)[0], frontend))
        except AudioError as exc:
            raise DatabaseError(f"Base word {p} cannot be used: {exc}") from exc
    return base


def signal_of(audio: Audio) -> np.ndarray:
    """(20,) signal of a recording with the shipped base words."""
    return SignalExtractor.default().signal(audio)
