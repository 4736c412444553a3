"""speech/cli.py: `parlance speech features|check` and `parlance bench speech`."""

from __future__ import annotations

import argparse
import json

import pytest

from parlance.speech import cli
from parlance.speech.database import shipped_database_dir


def run(argv):
    parser = argparse.ArgumentParser(prog="parlance")
    sub = parser.add_subparsers(dest="command", required=True)
    bench = sub.add_parser("bench").add_subparsers(dest="bench", required=True)
    cli.register(sub, bench)
    args = parser.parse_args(argv)
    return args.func(args)


def test_features_prints_a_20_dim_signal_per_file(capsys, tmp_path):
    files = sorted((shipped_database_dir() / "yes").glob("*.flac"))[:2]
    assert run(["speech", "features", *map(str, files)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2
    for line, path in zip(lines, files):
        name, values = line.split(": ")
        assert name == str(path) and len(values.split()) == 20


def test_features_reports_a_bad_file_and_fails(capsys, tmp_path):
    bad = tmp_path / "bad.wav"
    bad.write_text("not audio")
    assert run(["speech", "features", str(bad)]) == 1
    assert "not a recording we can read" in capsys.readouterr().err


def test_check_on_the_shipped_database_separates_the_words(capsys, tmp_path):
    out = tmp_path / "check.json"
    assert run(["speech", "check", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["subsets"]["yes/no"] >= 0.9
    assert report["subsets"]["left/right/grasp/release"] >= 0.9
    assert report["accuracy"] >= 0.93  # issue 12: no loss on the espeak database
    assert set(report["per_word"]) >= {"yes", "no", "left", "right", "grasp", "release"}
    printed = capsys.readouterr().out
    assert "yes/no" in printed and "ms per recording" in printed


def test_check_of_a_missing_database_says_which(capsys, tmp_path):
    assert run(["speech", "check", str(tmp_path / "none")]) == 2
    assert str(tmp_path / "none") in capsys.readouterr().err


@pytest.mark.slow
def test_bench_prints_and_writes_its_figures(capsys, tmp_path):
    out = tmp_path / "bench.json"
    assert run(["bench", "speech", "--runs", "1", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert {"warm_ms", "cold_ms", "import_s"} <= set(figures)
    assert all(figures[k] > 0 for k in ("warm_ms", "cold_ms", "import_s"))
    assert "warm" in capsys.readouterr().out


def copy_speaker(root, words=("yes", "no", "left"), takes=4):
    import shutil

    for word in words:
        (root / word).mkdir(parents=True)
        for src in sorted((shipped_database_dir() / word).glob("*.flac"))[:takes]:
            shutil.copy(src, root / word / src.name)
    return root


def test_check_of_a_folder_of_speakers_reports_each_speaker_with_its_skipped_takes(capsys, tmp_path):
    copy_speaker(tmp_path / "set" / "anna")
    copy_speaker(tmp_path / "set" / "ben")
    (tmp_path / "set" / "ben" / "no" / "broken.wav").write_bytes(b"RIFF....WAVE")
    out = tmp_path / "check.json"
    assert run(["speech", "check", str(tmp_path / "set"), "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["settings"] == ["default"] and set(report["speakers"]) == {"anna", "ben"}
    anna, ben = report["speakers"]["anna"]["default"], report["speakers"]["ben"]["default"]
    assert anna["recordings"] == ben["recordings"] == 12 and anna["words"] == 3
    assert anna["skipped"] == [] and [s["path"] for s in ben["skipped"]] == [
        str(tmp_path / "set" / "ben" / "no" / "broken.wav")]
    assert anna["accuracy"] == ben["accuracy"]  # same takes once the broken one is left out
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("anna ") for line in lines) and any(line.startswith("ben ") for line in lines)
    assert any("broken.wav" in line for line in lines)


def test_check_compares_two_front_end_settings_side_by_side(capsys, tmp_path):
    from parlance.speech.check import check_database
    from parlance.speech.features import SignalExtractor
    from parlance.speech.frontend import SETTINGS

    db = copy_speaker(tmp_path / "one")
    out = tmp_path / "check.json"
    assert run(["speech", "check", str(db), "--compare", "paper", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["settings"] == ["default", "paper"]
    both = report["speakers"]["one"]
    for setting in ("default", "paper"):
        alone = check_database(db, SignalExtractor.default(SETTINGS[setting]))
        assert both[setting]["within_between_ratio"] == pytest.approx(alone["within_between_ratio"])
    assert both["default"]["within_between_ratio"] != both["paper"]["within_between_ratio"]
    assert "default vs paper" in capsys.readouterr().out
