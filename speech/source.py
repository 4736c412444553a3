"""The learner's signal source backed by a speech database: "draw a recording of word w".

Protocol (what the learner's simulated teacher calls):
    words: tuple[str, ...]
    draw(word, rng) -> (20,) signal of one take of `word`, chosen uniformly with `rng`.
`skipped` lists the database's unusable takes (`speech.database.Skipped`), for the caller to
report. All signals are computed at construction, so `draw` is indexing, and the object holds only a
tuple and numpy arrays: cheap to pickle into joblib workers.
"""

from __future__ import annotations

import os

import numpy as np

from parlance.speech.database import SpeechDatabase, shipped_database_dir


class DatabaseSource:
    """Signals of every take of every word of one speaker, drawn at random."""

    def __init__(self, database: SpeechDatabase):
        loaded = database.load()
        signals = loaded.signals
        self.skipped: tuple = loaded.skipped
        self.words: tuple[str, ...] = tuple(sorted(signals))
        self.signals_: dict[str, np.ndarray] = {w: signals[w] for w in self.words}
        for array in self.signals_.values():
            array.setflags(write=False)

    @classmethod
    def from_dir(cls, path: str | os.PathLike | None = None) -> "DatabaseSource":
        """A source on the database at `path` (DIR/<word>/<name>.wav); None: the shipped one."""
        return cls(SpeechDatabase(shipped_database_dir() if path is None else path))

    def draw(self, word: str, rng: np.random.Generator) -> np.ndarray:
        takes = self.signals_[word]
        return takes[rng.integers(len(takes))].copy()

    def __repr__(self) -> str:
        return f"DatabaseSource({len(self.words)} words)"
