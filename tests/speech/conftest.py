"""Shared fixtures: a private feature cache per test session, and synthetic clips."""

from __future__ import annotations

import io
import pathlib

import numpy as np
import pytest
import soundfile as sf

from parlance import speech
from parlance.speech.params import SAMPLE_RATE

BASE_DIR = pathlib.Path(speech.__file__).parent / "data" / "base" / "en-gb"


@pytest.fixture(autouse=True, scope="session")
def private_cache(tmp_path_factory):
    """Never touch the user's real cache from tests."""
    mp = pytest.MonkeyPatch()
    mp.setenv("PARLANCE_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()


def encode(samples: np.ndarray, rate: int = SAMPLE_RATE, fmt: str = "WAV", subtype=None) -> bytes:
    buffer = io.BytesIO()
    sf.write(buffer, samples, rate, format=fmt, subtype=subtype)
    return buffer.getvalue()


def base_word(name: str = "computer") -> np.ndarray:
    """A clean shipped base word (espeak-ng), float64 at 16 kHz."""
    return sf.read(BASE_DIR / f"{name}.flac", dtype="float64")[0]


def tone(seconds: float, freq: float = 220.0, level: float = 0.3) -> np.ndarray:
    t = np.arange(int(seconds * SAMPLE_RATE)) / SAMPLE_RATE
    return level * np.sin(2 * np.pi * freq * t)
