"""From bytes or a file to checked mono samples at 16 kHz (the boundary of `speech`).

Every check that can reject a recording lives here, so a caller either gets samples that will
turn into a signal or an `AudioError` it can show to the person. Nothing of a rejected input is
kept: it is decoded in memory and dropped.
"""

from __future__ import annotations

import io
import math
import os

import numpy as np
import soundfile as sf

from parlance.speech import endpoint
from parlance.speech.errors import AudioError
from parlance.speech.params import MAX_SECONDS, MIN_SPEECH_SECONDS, RESAMPLE_TYPE, SAMPLE_RATE, SILENCE_DBFS

__all__ = ["decode", "prepare", "MAX_SECONDS", "MIN_SPEECH_SECONDS", "SAMPLE_RATE"]

Audio = bytes | str | os.PathLike


def decode(audio: Audio) -> tuple[np.ndarray, int]:
    """Read WAV, FLAC or OGG from bytes or a path; return (mono float32 samples, 16000).

    Raises `AudioError` if the input is not audio, is empty, longer than `MAX_SECONDS`, silent,
    not finite, or holds less than `MIN_SPEECH_SECONDS` of speech.
    """
    if isinstance(audio, (bytes, bytearray, memoryview)):
        if len(audio) == 0:
            raise AudioError("The recording is empty; please record the word again.")
        source = io.BytesIO(bytes(audio))
    else:
        source = os.fspath(audio)
        if not os.path.isfile(source):
            raise AudioError(f"There is no audio file at {source}.")
    try:
        with sf.SoundFile(source) as f:
            if f.frames > 0 and f.frames > MAX_SECONDS * f.samplerate:
                raise _too_long(f.frames / f.samplerate)
            samples = f.read(dtype="float32", always_2d=True)
            rate = f.samplerate
    except AudioError:
        raise
    except Exception as exc:  # libsndfile reports unknown formats as several error types
        raise AudioError(
            "This is not a recording we can read; please send a WAV, FLAC or OGG audio file."
        ) from exc
    return prepare(samples, rate), SAMPLE_RATE


def prepare(samples: np.ndarray, sample_rate: int) -> np.ndarray:
    """Check raw samples (frames, or frames x channels), mix to mono by averaging the channels
    and resample to 16 kHz. Returns float32; raises `AudioError` like `decode`."""
    x = np.asarray(samples)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or not np.issubdtype(x.dtype, np.number):
        raise AudioError("This is not a recording: expected audio samples, one column per channel.")
    if x.shape[0] == 0 or x.shape[1] == 0:
        raise AudioError("The recording is empty; please record the word again.")
    if int(sample_rate) <= 0:
        raise AudioError("The recording has no valid sample rate; please record it again.")
    if x.shape[0] > MAX_SECONDS * sample_rate:
        raise _too_long(x.shape[0] / sample_rate)
    x = x.astype(np.float64, copy=False)
    if not np.all(np.isfinite(x)):
        raise AudioError(
            "The recording contains invalid (not finite) sample values; please record it again."
        )
    mono = x.mean(axis=1)
    if int(sample_rate) != SAMPLE_RATE:
        import librosa

        mono = librosa.resample(
            mono, orig_sr=int(sample_rate), target_sr=SAMPLE_RATE, res_type=RESAMPLE_TYPE
        )
    rms = float(np.sqrt(np.mean((mono - mono.mean()) ** 2)))
    if rms <= 10.0 ** (SILENCE_DBFS / 20.0):
        raise AudioError(
            "The recording is silent; check that the microphone is on and say the word again."
        )
    speech = endpoint.speech_seconds(mono)
    if speech < MIN_SPEECH_SECONDS:
        # Round down, so the figure quoted is always below the limit quoted (never "0.10 s ...
        # at least 0.1 s").
        quoted = math.floor(speech * 100 + 1e-9) / 100
        raise AudioError(
            f"The recording is only {quoted:.2f} s of speech; say the word a little longer "
            f"(at least {MIN_SPEECH_SECONDS:.2f} s)."
        )
    return mono.astype(np.float32)


def _too_long(seconds: float) -> AudioError:
    return AudioError(
        f"The recording is {seconds:.1f} s long; a teaching word must be under "
        f"{MAX_SECONDS:g} s. Please record just the word."
    )
