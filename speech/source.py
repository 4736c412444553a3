"""The learner's signal source backed by recordings of one speaker: "a take of word w".

Protocol (what the learner's simulated teacher, `learner.teacher`, calls):
    words: tuple[str, ...]
    takes_of(word) -> (n, 20) the signals of every take of `word` (read-only)
    replay: bool, whether a teacher may speak a take again within a run
    draw(word, rng) -> (20,) one take chosen uniformly with `rng`, with replacement (for studies
        of replayed takes; the simulated teacher draws without replacement from `takes_of`)
`skipped` lists the database's unusable takes (`speech.database.Skipped`), for the caller to
report. All signals are computed at construction, so a draw is indexing, and the object holds
only a tuple and numpy arrays: cheap to pickle into joblib workers.

`simulation_source()` is what `parlance simulate` and `parlance experiment` use: the simulation
set (`speech.simulation_set`, 300 distinct takes a word, built at first use) by default, a
database folder with --speech-dir (``shipped``: the 12 takes in the package).
"""

from __future__ import annotations

import os

import numpy as np

from parlance.speech.database import SpeechDatabase, shipped_database_dir

SHIPPED = "shipped"
"""--speech-dir's name for the database in the package."""


class DatabaseSource:
    """Signals of every take of every word of one speaker."""

    def __init__(self, database: SpeechDatabase, replay: bool = False):
        loaded = database.load()
        self._hold(loaded.signals, loaded.skipped, replay, f"{database.path}")

    def _hold(self, signals: dict, skipped: tuple, replay: bool, name: str) -> None:
        self.skipped: tuple = tuple(skipped)
        self.words: tuple[str, ...] = tuple(sorted(signals))
        self.signals_: dict[str, np.ndarray] = {w: np.array(signals[w]) for w in self.words}
        for array in self.signals_.values():
            array.setflags(write=False)
        self.replay, self.name = replay, name

    @classmethod
    def from_signals(cls, signals: dict[str, np.ndarray], name: str, replay: bool = False) -> "DatabaseSource":
        source = cls.__new__(cls)
        source._hold(signals, (), replay, name)
        return source

    @classmethod
    def from_dir(cls, path: str | os.PathLike | None = None, replay: bool = False) -> "DatabaseSource":
        """A source on the database at `path` (DIR/<word>/<name>.wav); None: the shipped one."""
        return cls(SpeechDatabase(shipped_database_dir() if path is None else path), replay)

    @classmethod
    def simulation_set(cls, recipe=None, progress: bool = True, replay: bool = False) -> "DatabaseSource":
        """The simulation set's signals (built into the cache at first use: espeak-ng, sox)."""
        from parlance.speech import simulation_set

        loaded = simulation_set.load(recipe or simulation_set.DEFAULT, progress=progress)
        return cls.from_signals(loaded.signals, f"the simulation set ({loaded.about})", replay)

    def takes_of(self, word: str) -> np.ndarray:
        return self.signals_[word]

    def draw(self, word: str, rng: np.random.Generator) -> np.ndarray:
        takes = self.signals_[word]
        return takes[rng.integers(len(takes))].copy()

    def __repr__(self) -> str:
        return f"DatabaseSource({len(self.words)} words)"


def simulation_source(speech_dir: str | os.PathLike | None = None, replay: bool = False,
                      progress: bool = True) -> DatabaseSource:
    """The simulation set (None), the shipped database ('shipped') or the database at a path."""
    if speech_dir is None:
        return DatabaseSource.simulation_set(progress=progress, replay=replay)
    return DatabaseSource.from_dir(None if str(speech_dir) == SHIPPED else speech_dir, replay)
