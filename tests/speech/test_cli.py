"""speech/cli.py: `parlance speech features|check` and `parlance bench speech`."""

from __future__ import annotations

import argparse
import json

import pytest

from speech import cli
from speech.database import shipped_database_dir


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
    assert report["accuracy"] >= 0.85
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
