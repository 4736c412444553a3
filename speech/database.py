"""Speech databases for simulated teachers: recordings of words by one speaker, as signals.

Layout: DIR/<word>/<any name>.{wav,flac,ogg}, one speaker per DIR; the folder name is the word
(lower-cased). Signals go through the content-keyed `SignalCache`.
"""

from __future__ import annotations

import os
import pathlib

import numpy as np

from speech.errors import AudioError, DatabaseError
from speech.params import AUDIO_SUFFIXES


def shipped_database_dir() -> pathlib.Path:
    """The database shipped in the package: one simulated speaker (espeak-ng en-us+m3 with
    take-to-take variability; scripts/make_speech_database.py)."""
    return pathlib.Path(__file__).parent / "data" / "database"


class SpeechDatabase:
    """Recordings of words by one speaker, turned into signals on demand (and cached).

    `extractor=None` uses the shipped base words. `cache=False` bypasses the feature cache
    (e.g. to time extraction).
    """

    def __init__(self, path: str | os.PathLike, extractor=None, cache: bool = True):
        self.path = pathlib.Path(path)
        if not self.path.is_dir():
            raise DatabaseError(f"The speech database {self.path} does not exist or is not a folder.")
        recordings = {}
        for folder in sorted(p for p in self.path.iterdir() if p.is_dir()):
            files = sorted(
                p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in AUDIO_SUFFIXES
            )
            if not files:
                raise DatabaseError(
                    f"The word folder {folder} in speech database {self.path} holds no "
                    "recordings (WAV, FLAC or OGG)."
                )
            word = folder.name.lower()
            if word in recordings:
                raise DatabaseError(f"The speech database {self.path} has two folders for '{word}'.")
            recordings[word] = files
        if not recordings:
            raise DatabaseError(
                f"The speech database {self.path} is empty; expected one folder per word, "
                "each holding recordings: DIR/<word>/<name>.wav"
            )
        self._recordings = recordings
        self._extractor = extractor
        self._cache = cache

    @property
    def words(self) -> tuple[str, ...]:
        return tuple(sorted(self._recordings))

    @property
    def extractor(self):
        if self._extractor is None:
            from speech.features import SignalExtractor

            self._extractor = SignalExtractor.default()
        return self._extractor

    def recordings(self, word: str) -> list[pathlib.Path]:
        try:
            return list(self._recordings[word])
        except KeyError:
            raise KeyError(f"'{word}' is not a word of speech database {self.path}") from None

    def signals(self, word: str) -> np.ndarray:
        """(takes, 20) signals of every recording of `word`, in file-name order."""
        from speech.cache import SignalCache

        extractor = self.extractor
        cache = SignalCache(extractor.fingerprint) if self._cache else None
        rows = []
        for path in self.recordings(word):
            content = path.read_bytes()
            key = cache.key(content) if cache else None
            value = cache.get(key) if cache else None
            if value is None:
                try:
                    value = extractor.signal(content)
                except AudioError as exc:
                    raise DatabaseError(f"Recording {path} cannot be used: {exc}") from exc
                if cache:
                    cache.put(key, value)
            rows.append(value)
        return np.stack(rows)

    def all_signals(self) -> dict[str, np.ndarray]:
        return {word: self.signals(word) for word in self.words}
