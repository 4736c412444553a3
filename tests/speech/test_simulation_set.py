"""speech/simulation_set.py on a tiny recipe (2 words x 3 takes): built once into the cache,
the shipped speaker's takes, distinct, and read back instead of rebuilt (needs espeak-ng and
sox; the full set is never built by the tests)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from parlance.speech import simulation_set
from parlance.speech.database import SpeechDatabase, shipped_database_dir
from parlance.speech.errors import DatabaseError
from parlance.speech.source import DatabaseSource

TINY = simulation_set.Recipe(takes=3, words=("yes", "release"))

needs_tools = pytest.mark.skipif(shutil.which("espeak-ng") is None or shutil.which("sox") is None,
                                 reason="needs espeak-ng and sox")


def test_the_default_set_has_a_take_for_every_answer_of_the_longest_experiment():
    from parlance.learner.experiments.specs import EXPERIMENTS

    longest = max(e.iterations for e in EXPERIMENTS.values())
    assert simulation_set.TAKES >= longest and len(simulation_set.DEFAULT.words) == 24


def test_an_unbuilt_set_is_not_built_when_asked_not_to(tmp_path):
    with pytest.raises(DatabaseError, match="not built yet.*--simulation-set"):
        simulation_set.load(TINY, build_if_missing=False, root=tmp_path)


@needs_tools
def test_a_tiny_set_is_the_shipped_speakers_takes_built_once_and_read_back(tmp_path, monkeypatch):
    built = simulation_set.load(TINY, jobs=1, progress=False, root=tmp_path)
    assert built.path.parent == tmp_path / "simulation-set" and built.path.stat().st_size < 10_000
    shipped = SpeechDatabase(shipped_database_dir())
    for word in TINY.words:  # the same speaker and seed: its first takes are the shipped ones
        np.testing.assert_array_equal(built.signals[word], shipped.signals(word)[:3])
        assert len({row.tobytes() for row in built.signals[word]}) == 3
    assert "2 words x 3 takes" in built.about and "espeak ng" in built.about.lower()

    def no_build(*args, **kwargs):
        raise AssertionError("rebuilt although the cache holds it")

    monkeypatch.setattr(simulation_set, "build", no_build)
    again = simulation_set.load(TINY, root=tmp_path)
    assert all(np.array_equal(again.signals[w], built.signals[w]) for w in TINY.words)
    other = simulation_set.Recipe(takes=3, words=("yes", "release"), seed=7)
    assert simulation_set.cache_path(other, root=tmp_path) != built.path  # another recipe, another file


@needs_tools
def test_a_damaged_set_is_rebuilt(tmp_path):
    good = simulation_set.load(TINY, jobs=1, progress=False, root=tmp_path)
    whole = good.path.read_bytes()
    good.path.write_bytes(whole[: len(whole) // 2])
    rebuilt = simulation_set.load(TINY, jobs=1, progress=False, root=tmp_path)
    assert all(np.array_equal(rebuilt.signals[w], good.signals[w]) for w in TINY.words)


def test_a_source_on_signals_names_itself_and_hands_out_its_takes():
    signals = {"yes": np.arange(6.0).reshape(3, 2), "no": -np.arange(6.0).reshape(3, 2)}
    source = DatabaseSource.from_signals(signals, "three takes")
    assert source.words == ("no", "yes") and source.name == "three takes" and not source.replay
    np.testing.assert_array_equal(source.takes_of("yes"), signals["yes"])
    with pytest.raises(ValueError):
        source.takes_of("yes")[0, 0] = 1.0  # read-only: a draw can never change the set
