"""How many answers the learner needs with each front-end, per speaker of the development set.

    python docs/speech/speech_learning.py [--frame guidance] [--words-per-meaning 1] [--runs 8]
                                      [--iterations 150] [--speakers A,B] [--out FILE]

For each speaker (and the shipped espeak database) and each front-end setting (default,
paper), `learner.simulation.simulate_runs` with the default learner (Gaussian model, one word
per meaning, a teacher who never errs) on signals made with that setting; the measure is the
paper's: the first iteration after which q(taught task) > 0.9, per run. Guidance by default:
its four meanings need four words told apart, where feedback's two words are easy for any
front-end.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))  # the build tools (make_dev_set, ...)
from make_dev_set import default_out  # noqa: E402


def main() -> int:
    from parlance.learner.simulation import RunConfig, simulate_runs, summarise
    from parlance.speech.database import SpeechDatabase, shipped_database_dir
    from parlance.speech.features import SignalExtractor
    from parlance.speech.frontend import SETTINGS
    from parlance.speech.source import DatabaseSource

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frame", choices=("feedback", "guidance"), default="guidance")
    parser.add_argument("--words-per-meaning", type=int, default=1)
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--iterations", type=int, default=150)
    parser.add_argument("--settings", default="default,paper")
    parser.add_argument("--speakers", help="comma-separated subset (default: all, and espeak)")
    parser.add_argument("--out", type=pathlib.Path)
    args = parser.parse_args()
    speakers = {p.name: p for p in sorted(default_out().iterdir()) if p.is_dir()}
    speakers["espeak"] = shipped_database_dir()
    if args.speakers:
        speakers = {name: speakers[name] for name in args.speakers.split(",")}
    from parlance.learner.agent import LearnerConfig

    config = RunConfig(LearnerConfig(frame=args.frame), iterations=args.iterations,
                       words_per_meaning=args.words_per_meaning)
    results = {"command": " ".join(["python", "docs/speech/speech_learning.py", *sys.argv[1:]]),
               "frame": args.frame, "words_per_meaning": args.words_per_meaning, "runs": args.runs, "iterations": args.iterations, "speakers": {}}
    settings = args.settings.split(",")
    print(f"{'speaker':12s} " + " ".join(f"{s + ': median to q>0.9 (reached)':>36s}" for s in settings))
    for name, path in speakers.items():
        row = {}
        for setting in settings:
            extractor = SignalExtractor.default(SETTINGS[setting])
            source = DatabaseSource(SpeechDatabase(path, extractor), replay=True)
            summary = summarise(simulate_runs(config, source, runs=args.runs, seed=0, jobs=1))
            row[setting] = summary["first_above"]["0.9"]
        results["speakers"][name] = row
        print(f"{name:12s} " + " ".join(
            f"{str(row[s]['median']):>28s} ({row[s]['reached']:2d}/{args.runs})" for s in settings), flush=True)
    for setting in settings:
        medians = [r[setting]["median"] for r in results["speakers"].values()]
        print(f"{setting}: median over speakers {np.median([m if m is not None else np.inf for m in medians])}")
    if args.out:
        args.out.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
