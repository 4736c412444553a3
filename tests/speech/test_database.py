"""speech/database.py: layout, errors, the content-keyed cache, and the shipped database."""

from __future__ import annotations

import itertools
import shutil

import numpy as np
import pytest
import soundfile as sf

from parlance.speech.check import within_between
from parlance.speech.database import SpeechDatabase, shipped_database_dir
from parlance.speech.errors import DatabaseError
from parlance.speech.params import BASE_WORDS

REQUIRED = ("yes", "no", "good", "bad", "left", "right", "grasp", "release")


@pytest.fixture(scope="module")
def shipped_signals():
    return SpeechDatabase(shipped_database_dir()).all_signals()


def small_db(tmp_path, words=("yes", "no"), takes=3):
    for word in words:
        (tmp_path / word).mkdir()
        for k, src in enumerate(SpeechDatabase(shipped_database_dir()).recordings(word)[:takes]):
            shutil.copy(src, tmp_path / word / f"take{k}{src.suffix}")
    return tmp_path


def test_shipped_database_has_24_teaching_words_none_a_base_word():
    db = SpeechDatabase(shipped_database_dir())
    assert db.words == tuple(sorted(db.words))
    assert set(REQUIRED) <= set(db.words) and len(db.words) >= 24
    assert not set(db.words) & set(BASE_WORDS)
    assert all(len(db.recordings(w)) >= 10 for w in db.words)


def test_shipped_data_is_small_16k_mono_flac():
    data = shipped_database_dir().parent
    files = list(data.rglob("*"))
    sizes = [f.stat().st_size for f in files if f.is_file()]
    assert sum(sizes) < 6_000_000 and max(sizes) < 100_000
    info = sf.info(next(shipped_database_dir().glob("yes/*.flac")))
    assert (info.samplerate, info.channels, info.format) == (16000, 1, "FLAC")


def test_signals_have_one_row_per_take(shipped_signals):
    for word, signals in shipped_signals.items():
        assert signals.shape == (12, 20) and np.all(np.isfinite(signals))


def test_two_takes_of_a_word_are_closer_than_two_different_words(shipped_signals):
    within, between = within_between(shipped_signals)
    assert within < 0.75 * between
    # And word by word: a word's takes are closer to each other than to any other word's.
    centre = {w: s.mean(axis=0) for w, s in shipped_signals.items()}
    for a, b in itertools.permutations(shipped_signals, 2):
        own = np.linalg.norm(shipped_signals[a] - centre[a], axis=1).mean()
        other = np.linalg.norm(shipped_signals[a] - centre[b], axis=1).mean()
        assert own < other, (a, b)


def test_signals_are_cached_by_file_content(tmp_path, monkeypatch):
    db = SpeechDatabase(small_db(tmp_path))
    first = db.signals("yes")
    monkeypatch.setattr(type(db.extractor), "signal", lambda self, audio: 1 / 0)
    np.testing.assert_array_equal(SpeechDatabase(tmp_path).signals("yes"), first)  # no recompute
    # A file under another name with the same content is a cache hit too.
    shutil.copy(tmp_path / "yes" / "take0.flac", tmp_path / "yes" / "zz-copy.flac")
    assert SpeechDatabase(tmp_path).signals("yes").shape == (4, 20)
    # Changed content is recomputed.
    shutil.copy(tmp_path / "no" / "take2.flac", tmp_path / "yes" / "take1.flac")
    monkeypatch.undo()
    changed = SpeechDatabase(tmp_path).signals("yes")
    np.testing.assert_allclose(changed[1], SpeechDatabase(tmp_path).signals("no")[2])


def test_a_rejected_recording_is_skipped_with_its_reason_and_is_not_cached(tmp_path):
    from parlance.speech.cache import SignalCache

    small_db(tmp_path, words=("yes",), takes=2)
    sf.write(tmp_path / "yes" / "bad.wav", np.zeros(16000), 16000)
    db = SpeechDatabase(tmp_path, cache=True)
    signals, skipped = db.load_word("yes")
    assert signals.shape == (2, 20)
    assert [s.path for s in skipped] == [str(tmp_path / "yes" / "bad.wav")]
    assert "silent" in skipped[0].reason
    cache = SignalCache(db.extractor.fingerprint)
    assert cache.get(cache.key((tmp_path / "yes" / "bad.wav").read_bytes())) is None


def test_a_missing_or_empty_database_is_a_clear_error(tmp_path):
    with pytest.raises(DatabaseError, match=f"{tmp_path / 'missing'}.*does not exist"):
        SpeechDatabase(tmp_path / "missing")
    with pytest.raises(DatabaseError, match=f"{tmp_path}.*empty"):
        SpeechDatabase(tmp_path)
    (tmp_path / "yes").mkdir()
    (tmp_path / "yes" / "notes.txt").write_text("no audio here")
    with pytest.raises(DatabaseError, match=r"yes.*holds no recordings"):
        SpeechDatabase(tmp_path)


def test_unknown_word_is_a_key_error(tmp_path):
    db = SpeechDatabase(small_db(tmp_path, words=("yes",), takes=1))
    with pytest.raises(KeyError, match="maybe"):
        db.recordings("maybe")
