"""scripts/make_base_words.py and scripts/make_speech_database.py reproduce the shipped data
byte for byte (skipped where espeak-ng or sox is not installed)."""

from __future__ import annotations

import importlib.util
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "speech" / "data"

pytestmark = pytest.mark.skipif(
    shutil.which("espeak-ng") is None or shutil.which("sox") is None,
    reason="needs espeak-ng and sox",
)


def load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_base_words_of_every_voice_are_reproducible(tmp_path):
    from parlance.speech.params import BASE_VOICES

    script = load("make_base_words")
    assert sorted(p.name for p in (DATA / "base").iterdir()) == sorted(BASE_VOICES)
    for voice in BASE_VOICES:
        for word in ("error", "axons"):
            script.synthesise(word, tmp_path / f"{word}.flac", voice)
            shipped = DATA / "base" / voice / f"{word}.flac"
            assert (tmp_path / f"{word}.flac").read_bytes() == shipped.read_bytes()


def test_speech_database_is_reproducible(tmp_path):
    script = load("make_speech_database")
    script.make(tmp_path, script.VOICE, takes=2, seed=script.SEED, words=("yes", "release"))
    for path in sorted(tmp_path.rglob("*.flac")):
        assert path.read_bytes() == (DATA / "database" / path.relative_to(tmp_path)).read_bytes()
