"""`parlance bench learner` (learner/bench.py): the rows it prints, and asking for part of it."""

from __future__ import annotations

from parlance.learner.bench import bench_learner
from parlance.server.cli.main import main


def test_a_bench_of_one_variant_without_the_reference_has_its_selection_and_frame_rows():
    rows = bench_learner([20], repeats=1, variants=["gaussian-em"], reference=False)
    names = [r["variant"] for r in rows]
    assert names == ["gaussian-em", "reliability-query", "selection-uncertainty", "selection-separate",
                     "selection-guard", "gaussian-em-auto"]
    assert all("ratio" not in r and r["fast_ms"] > 0 for r in rows)
    assert rows[-1]["known_frame_ms"] == rows[0]["fast_ms"]


def test_the_reference_gives_each_update_its_ratio():
    rows = bench_learner([12], repeats=1, variants=["gaussian-onestep"])
    assert [r["variant"] for r in rows] == ["gaussian-onestep"]
    assert rows[0]["reference_ms"] > 0 and rows[0]["ratio"] > 0


def test_an_unknown_variant_is_refused_with_the_names_there_are(capsys):
    assert main(["bench", "learner", "--variants", "gaussian-em,fastest"]) == 2
    err = capsys.readouterr().err
    assert "no variant fastest" in err and "gaussian-onestep" in err
