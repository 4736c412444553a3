"""Speech databases for simulated teachers: recordings of words by one speaker, as signals.

Layout: DIR/<word>/<any name>.{wav,flac,ogg}, one speaker per DIR; the folder name is the word
(lower-cased). Signals go through the content-keyed `SignalCache`.

One unusable take (too short, silent, not audio) never sinks a database of hundreds: it is
skipped and reported (`Skipped`: path and reason). Loading fails only when a word is left with
fewer than `MIN_TAKES` usable takes, because a word's takes are what a classifier learns from.
"""

from __future__ import annotations

import dataclasses
import os
import pathlib

import numpy as np

from parlance.speech.errors import AudioError, DatabaseError
from parlance.speech.params import AUDIO_SUFFIXES

MIN_TAKES = 2
"""Fewest usable takes of a word: cross-validation (and a word's spread) needs two."""


def shipped_database_dir() -> pathlib.Path:
    """The database shipped in the package: one simulated speaker (espeak-ng en-us+m3 with
    take-to-take variability; scripts/make_speech_database.py)."""
    return pathlib.Path(__file__).parent / "data" / "database"


@dataclasses.dataclass(frozen=True)
class Skipped:
    """A recording left out of a database, and why (the `AudioError`'s sentence)."""

    path: str
    reason: str

    def as_json(self) -> dict:
        return {"path": self.path, "reason": self.reason}


def format_skipped(skipped) -> str:
    """'skipped N recordings:' and one indented 'path: reason' line each ('' if none)."""
    if not skipped:
        return ""
    lines = [f"skipped {len(skipped)} unusable recording{'s' if len(skipped) != 1 else ''}:"]
    lines += [f"  {s.path}: {s.reason}" for s in skipped]
    return "\n".join(lines)


@dataclasses.dataclass(frozen=True)
class LoadedDatabase:
    """Every usable take of every word, as signals, and the takes that were skipped."""

    signals: dict[str, np.ndarray]
    """word -> (usable takes, 20), in file-name order."""
    skipped: tuple[Skipped, ...]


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
            from parlance.speech.features import SignalExtractor

            self._extractor = SignalExtractor.default()
        return self._extractor

    def recordings(self, word: str) -> list[pathlib.Path]:
        try:
            return list(self._recordings[word])
        except KeyError:
            raise KeyError(f"'{word}' is not a word of speech database {self.path}") from None

    def load_word(self, word: str) -> tuple[np.ndarray, tuple[Skipped, ...]]:
        """((usable takes, 20) signals of `word` in file-name order, the skipped takes).
        Raises `DatabaseError` naming the word if fewer than `MIN_TAKES` takes are usable."""
        from parlance.speech.cache import SignalCache

        extractor = self.extractor
        cache = SignalCache(extractor.fingerprint) if self._cache else None
        rows, skipped = [], []
        for path in self.recordings(word):
            content = path.read_bytes()
            key = cache.key(content) if cache else None
            value = cache.get(key) if cache else None
            if value is None:
                try:
                    value = extractor.signal(content)
                except AudioError as exc:
                    skipped.append(Skipped(str(path), str(exc)))
                    continue
                if cache:
                    cache.put(key, value)
            rows.append(value)
        if len(rows) < MIN_TAKES:
            detail = "".join(f"; {s.path}: {s.reason}" for s in skipped)
            raise DatabaseError(
                f"The word '{word}' of speech database {self.path} has {len(rows)} usable "
                f"take{'s' if len(rows) != 1 else ''}; it needs at least {MIN_TAKES}{detail}"
            )
        return np.stack(rows), tuple(skipped)

    def signals(self, word: str) -> np.ndarray:
        """(usable takes, 20) signals of `word`, in file-name order (unusable takes left out)."""
        return self.load_word(word)[0]

    def load(self) -> LoadedDatabase:
        """Every word's usable signals, and every skipped take (word order, then file order)."""
        signals, skipped = {}, []
        for word in self.words:
            signals[word], left_out = self.load_word(word)
            skipped.extend(left_out)
        return LoadedDatabase(signals, tuple(skipped))

    def all_signals(self) -> dict[str, np.ndarray]:
        return self.load().signals
