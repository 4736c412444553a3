"""The development set of real people (scripts/make_dev_set.py): its layout, and what the
front-end reaches on it, per speaker. Skipped when the set has not been built (CI builds it:
.ci/run); it is never committed."""

from __future__ import annotations

import importlib.util
import pathlib

import numpy as np
import pytest
import soundfile as sf

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("make_dev_set", ROOT / "scripts" / "make_dev_set.py")
make_dev_set = importlib.util.module_from_spec(spec)
spec.loader.exec_module(make_dev_set)

DEV_SET = make_dev_set.default_out()
pytestmark = pytest.mark.skipif(
    not all((DEV_SET / s).is_dir() for s in make_dev_set.SPEAKERS),
    reason=f"the development set is not built at {DEV_SET}: run python scripts/make_dev_set.py "
           "(or set PARLANCE_DEVSET_DIR)",
)


@pytest.fixture(scope="module")
def reports():
    """{setting: {speaker: speech check report}} for the default and the paper's front-end."""
    from parlance.speech.check import check_database, speaker_dirs
    from parlance.speech.features import SignalExtractor
    from parlance.speech.frontend import SETTINGS

    speakers = speaker_dirs(DEV_SET)
    return {s: {name: check_database(path, SignalExtractor.default(SETTINGS[s]))
                for name, path in speakers.items()} for s in ("default", "paper")}


def test_the_set_has_seven_speakers_of_24_words_with_8_takes_at_16k():
    assert sorted(p.name for p in DEV_SET.iterdir() if p.is_dir()) == sorted(make_dev_set.SPEAKERS)
    for speaker in make_dev_set.SPEAKERS:
        words = sorted(p.name for p in (DEV_SET / speaker).iterdir())
        assert words == sorted(make_dev_set.WORDS)
        assert all(len(list((DEV_SET / speaker / w).glob("*.wav"))) == make_dev_set.TAKES for w in words)
    info = sf.info(DEV_SET / "it-carlo" / "7" / "7-03.wav")
    assert (info.samplerate, info.channels) == (16000, 1)


def test_a_take_is_reproduced_from_its_source_and_seed():
    import zlib

    package, folder = make_dev_set.SPEAKERS["fr-june"]
    extracted = DEV_SET.parent / "extract" / package  # where make_dev_set.fetch left it
    if not extracted.is_dir():
        pytest.skip(f"the extracted sources are not at {extracted} (built with another --cache)")
    source = make_dev_set.source_file(extracted / folder, "7")
    rng = np.random.default_rng([make_dev_set.SEED, zlib.crc32(b"fr-june"), zlib.crc32(b"7"), 3])
    made = make_dev_set.take(source, rng).astype(np.float32)
    shipped = sf.read(DEV_SET / "fr-june" / "7" / "7-03.wav", dtype="float32")[0]
    np.testing.assert_allclose(made, shipped, atol=1 / 32767)


def test_the_default_front_end_separates_every_real_speaker_better_than_the_papers(reports):
    for speaker, default in reports["default"].items():
        paper = reports["paper"][speaker]
        assert default["skipped"] == []
        assert default["accuracy"] >= paper["accuracy"] + 0.05, speaker
        assert default["within_between_ratio"] < paper["within_between_ratio"] - 0.1, speaker
        assert default["accuracy"] >= 0.85, speaker


def test_every_real_speaker_has_a_same_over_different_word_distance_ratio_of_at_most_05(reports):
    for speaker, r in reports["default"].items():
        assert r["within_between_ratio"] <= 0.5, speaker


@pytest.mark.parametrize("speaker", sorted(make_dev_set.SPEAKERS))
def test_every_real_speaker_reaches_a_cross_validated_accuracy_of_093(reports, speaker):
    assert reports["default"][speaker]["accuracy"] >= 0.93
