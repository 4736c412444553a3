"""Closed loop: the frame experiment's "frame inferred" curves (seed 0, runs 0..R-1) with the
learner's ``evidence="bayes"``, each run taught with its curve's own start, goal, words and
random stream (curve_run's ``key``), written run by run (a stopped run keeps what finished).

    python docs/results/frame/evidence/closed.py OUT_DIR RUNS [feedback|guidance ...] [--options K=V,K=V]

``--options`` the learner's variant (default evidence=bayes; e.g. score=prequential,em=none).

OUT_DIR/runs.csv has the curves' rows in the experiment's format (the "frame known" curves
copied from BASELINE, the default learner's fresh runs at 183a597), so that
``python docs/results/frame/frame_checks.py check OUT_DIR`` prints the targets.
"""

from __future__ import annotations

import csv
import sys
import time
from dataclasses import replace
from pathlib import Path

from parlance.learner.experiments.runner import MEASURES, curve_run, limit_threads
from parlance.learner.experiments.specs import EXPERIMENTS

SEED = 0
BASELINE = Path("/work/main/docs/results/frame/fresh/runs.csv")


def main(argv):
    limit_threads()
    from parlance.speech.source import simulation_source

    out, runs = Path(argv[0]), int(argv[1])
    options = {"evidence": "bayes"}
    if "--options" in argv:
        i = argv.index("--options")
        options = dict(kv.split("=") for kv in argv[i + 1].split(","))
        argv = argv[:i] + argv[i + 2:]
    frames = argv[2:] or ["guidance", "feedback"]
    out.mkdir(parents=True, exist_ok=True)
    path = out / "runs.csv"
    curves = {c.label: c for c in EXPERIMENTS["frame"].curves}
    if not path.exists():
        with open(BASELINE, newline="") as f, open(path, "w", newline="") as g:
            reader, writer = csv.reader(f), csv.writer(g)
            writer.writerow(next(reader))
            for row in reader:
                if "frame known" in row[0] and int(row[1]) < runs:
                    writer.writerow(row)
    source = simulation_source(None, progress=False)
    for frame in frames:
        base = curves[f"{frame}, frame inferred: q(ξ*)"].config
        config = replace(base, learner=replace(base.learner, **options))
        labels = [c for c in curves if c.startswith(f"{frame}, frame inferred")]
        for r in range(runs):
            t0 = time.process_time()
            result = curve_run(config, source, SEED, r, key=base)
            with open(path, "a", newline="") as g:
                w = csv.writer(g)
                for label in labels:
                    w.writerow([label, r, *(f"{v:.4g}" for v in MEASURES[curves[label].measure](result))])
            print(frame, r, f"cpu {time.process_time() - t0:.1f}s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
