"""One bad take never sinks a speech database: `parlance speech check`, `parlance simulate
--speech-dir` and `parlance experiment --speech-dir` skip a too-short, a silent and a corrupt
take among 200 good ones, report exactly those three, and give the figures of the database
without them."""

from __future__ import annotations

import argparse
import json
import shutil

import numpy as np
import pytest
import soundfile as sf

from parlance.speech.database import SpeechDatabase, shipped_database_dir
from parlance.speech.errors import DatabaseError
from parlance.speech.params import SAMPLE_RATE

from .conftest import tone


def good_database(root):
    """200 good takes copied from the shipped database: 24 words, 9 takes of the first 8 and
    8 of the others."""
    shipped = SpeechDatabase(shipped_database_dir())
    for i, word in enumerate(shipped.words):
        (root / word).mkdir(parents=True)
        for src in shipped.recordings(word)[: 9 if i < 8 else 8]:
            shutil.copy(src, root / word / src.name)
    assert sum(1 for _ in root.rglob("*.flac")) == 200
    return root


def add_bad_takes(root) -> dict[str, str]:
    """A 0.09 s take, a silent take and a corrupt file; {path: what the reason must say}."""
    short = np.concatenate([np.zeros(8000), tone(0.085), np.zeros(8000)])
    sf.write(root / "yes" / "yes-short.wav", short, SAMPLE_RATE)
    sf.write(root / "no" / "no-silent.wav", np.zeros(SAMPLE_RATE), SAMPLE_RATE)
    (root / "left" / "left-corrupt.flac").write_bytes(b"fLaC" + bytes(range(256)) * 4)
    return {
        str(root / "yes" / "yes-short.wav"): "only 0.09 s of speech; say the word a little longer (at least 0.10 s)",
        str(root / "no" / "no-silent.wav"): "silent",
        str(root / "left" / "left-corrupt.flac"): "not a recording we can read",
    }


@pytest.fixture(scope="module")
def databases(tmp_path_factory):
    clean = good_database(tmp_path_factory.mktemp("clean") / "db")
    dirty = good_database(tmp_path_factory.mktemp("dirty") / "db")
    return clean, dirty, add_bad_takes(dirty)


def assert_exactly_the_bad_takes(skipped, expected):
    assert sorted(s["path"] for s in skipped) == sorted(expected)
    for s in skipped:
        assert expected[s["path"]] in s["reason"]


def run(register, argv):
    parser = argparse.ArgumentParser(prog="parlance")
    sub = parser.add_subparsers(dest="command", required=True)
    bench = sub.add_parser("bench").add_subparsers(dest="bench", required=True)
    register(sub, bench)
    args = parser.parse_args(argv)
    return args.func(args)


def test_speech_check_skips_and_reports_the_three_and_its_figures_are_unchanged(databases, tmp_path, capsys):
    from parlance.speech import cli

    clean, dirty, expected = databases
    assert run(cli.register, ["speech", "check", str(clean), "--json", str(tmp_path / "a.json")]) == 0
    assert run(cli.register, ["speech", "check", str(dirty), "--json", str(tmp_path / "b.json")]) == 0
    a, b = (json.loads((tmp_path / f).read_text()) for f in ("a.json", "b.json"))
    assert a["skipped"] == [] and a["recordings"] == b["recordings"] == 200
    assert_exactly_the_bad_takes(b["skipped"], expected)
    for key in ("accuracy", "per_word", "subsets", "within_between_ratio"):
        assert a[key] == b[key], key
    printed = capsys.readouterr().out
    assert "skipped 3 unusable recordings:" in printed
    assert all(path in printed for path in expected)


def test_simulate_skips_and_reports_the_three_and_learns_exactly_as_without_them(databases, tmp_path, capsys):
    from parlance.learner import cli

    clean, dirty, expected = databases
    outputs = []
    for name, db in (("a", clean), ("b", dirty)):
        out = tmp_path / f"{name}.json"
        # 8 answers: a word never needs more than its 8 takes (no take is spoken twice in a run)
        argv = ["simulate", "--speech-dir", str(db), "--runs", "2", "--iterations", "8",
                "--jobs", "1", "--json", str(out)]
        assert run(cli.register, argv) == 0
        outputs.append(json.loads(out.read_text()))
    a, b = outputs
    assert a["config"]["skipped"] == []
    assert_exactly_the_bad_takes(b["config"]["skipped"], expected)
    assert a["q_true"] == b["q_true"] and a["summary"] == b["summary"]
    assert "skipped 3 unusable recordings:" in capsys.readouterr().out


def test_experiment_loading_skips_and_reports_the_three_and_its_curves_are_unchanged(databases, tmp_path, capsys):
    from parlance.learner.experiments import cli

    clean, dirty, expected = databases
    curves = []
    for name, db in (("a", clean), ("b", dirty)):
        parser = argparse.ArgumentParser(prog="parlance")
        cli.register(parser.add_subparsers(dest="command", required=True))
        args = parser.parse_args(["experiment", "fig4", "--runs", "1", "--iterations", "6",
                                  "--jobs", "1", "--speech-dir", str(db), "--out",
                                  str(tmp_path / name), "--no-progress"])
        assert args.func(args) == 0
        curves.append((tmp_path / name / "curves.csv").read_text())
        printed = capsys.readouterr().out
        if name == "b":
            assert "skipped 3 unusable recordings:" in printed
            assert all(path in printed for path in expected)
        else:
            assert "skipped" not in printed
    assert curves[0] == curves[1]
    assert "3 unusable recordings skipped" in (tmp_path / "b" / "summary.md").read_text()


def test_a_word_left_with_one_usable_take_fails_naming_the_word_and_its_bad_takes(tmp_path):
    (tmp_path / "yes").mkdir()
    shutil.copy(SpeechDatabase(shipped_database_dir()).recordings("yes")[0], tmp_path / "yes")
    sf.write(tmp_path / "yes" / "bad.wav", np.zeros(SAMPLE_RATE), SAMPLE_RATE)
    with pytest.raises(DatabaseError, match=r"'yes'.*1 usable take; it needs at least 2.*bad\.wav: .*silent"):
        SpeechDatabase(tmp_path).load()
