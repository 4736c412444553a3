"""`parlance bench learner` (learner/bench.py): the rows it prints, and asking for part of it."""

from __future__ import annotations

import pytest

from parlance.learner.bench import bench_learner
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.server.cli.main import main


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE])
def test_a_bench_of_one_variant_without_the_reference_has_its_selection_and_frame_rows(frame):
    rows = bench_learner([20], repeats=1, variants=["gaussian-em"], reference=False, frame=frame)
    names = [r["variant"] for r in rows]
    assert names == ["gaussian-em", "reliability-query", "selection-uncertainty", "selection-separate",
                     "selection-guard", "gaussian-em-auto", "gaussian-em-auto-own-focus", "auto-default"]
    assert all("ratio" not in r and r["fast_ms"] > 0 for r in rows)
    for auto in rows[-3:]:  # against the known frame and the frames alone, timed in the same loop
        assert auto["classes"].keys() == {"feedback", "guidance"}
        assert auto["classes"][frame.name] == rows[0]["classes"]  # the known frame is the teacher's
        assert auto["frames_alone_ms"] > auto["known_frame_ms"] > 0
        assert auto["ratio_to_known"] == pytest.approx(auto["fast_ms"] / auto["known_frame_ms"], abs=0.01)


def test_the_reference_gives_each_update_its_ratio():
    rows = bench_learner([12], repeats=1, variants=["gaussian-onestep"])
    assert [r["variant"] for r in rows] == ["gaussian-onestep"]
    assert rows[0]["reference_ms"] > 0 and rows[0]["ratio"] > 0


def test_an_unknown_variant_is_refused_with_the_names_there_are(capsys):
    assert main(["bench", "learner", "--variants", "gaussian-em,fastest"]) == 2
    err = capsys.readouterr().err
    assert "no variant fastest" in err and "gaussian-onestep" in err
