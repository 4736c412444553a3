"""speech/source.py: the learner's signal source backed by a speech database."""

from __future__ import annotations

import pickle

import numpy as np

from parlance.speech.database import SpeechDatabase, shipped_database_dir
from parlance.speech.source import DatabaseSource


def test_draw_returns_one_take_of_the_word():
    db = SpeechDatabase(shipped_database_dir())
    source = DatabaseSource(db)
    assert source.words == db.words
    takes = db.signals("left")
    signal = source.draw("left", np.random.default_rng(0))
    assert signal.shape == (20,)
    assert any(np.array_equal(signal, t) for t in takes)


def test_draws_are_reproducible_and_cover_the_takes():
    source = DatabaseSource.from_dir(None)
    a = [source.draw("yes", np.random.default_rng(1)) for _ in range(3)]
    b = [source.draw("yes", np.random.default_rng(1)) for _ in range(3)]
    np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(2)
    drawn = {source.draw("yes", rng).tobytes() for _ in range(200)}
    assert len(drawn) == len(source.signals_["yes"])


def test_a_drawn_signal_can_be_modified_without_touching_the_source():
    source = DatabaseSource.from_dir(None)
    s = source.draw("no", np.random.default_rng(0))
    s[:] = 0
    assert not np.any(np.all(source.signals_["no"] == 0, axis=1))


def test_the_source_pickles_cheaply():
    source = DatabaseSource.from_dir(shipped_database_dir())
    data = pickle.dumps(source)
    assert len(data) < 100_000
    copy = pickle.loads(data)
    rng = np.random.default_rng(3)
    np.testing.assert_array_equal(copy.draw("grasp", rng), source.draw("grasp", np.random.default_rng(3)))
