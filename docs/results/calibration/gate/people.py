"""Does the units' gate open for one word a meaning said by real people (the development set)?

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 nice -n 10 \\
        python docs/results/calibration/gate/people.py [--runs 20] [--speakers es-co,fr-june,it-carlo] [--root DIR] [--replay]

The shipped development set has 8 takes a word (``--replay``: they come back in a run, and a
take said again is a unit of its own). Fresh takes: ``python scripts/make_dev_set.py --out DIR
--takes 150 --speakers es-co`` and ``--root DIR``.

Per speaker of `python scripts/make_dev_set.py`'s set and frame: `parlance simulate --speech-dir
SPEAKER [--frame F] --iterations 120 --seed 1218` (the score's EM capped: `--no-em-restart`, as when it was measured) with and without
`--units-gate 2`, run i with
the same start, goal and words in both; the answers to q(ξ*) > 0.9 (121: never), and in how many
runs and steps the gate was open.
"""

from __future__ import annotations

import argparse
import os
import pathlib

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--iterations", type=int, default=120)
    parser.add_argument("--speakers", default="es-co,fr-june,it-carlo")
    parser.add_argument("--frames", default="feedback,guidance")
    parser.add_argument("--root", type=pathlib.Path, default=None,
                        help="the speakers' folder (default: the development set's)")
    parser.add_argument("--replay", action="store_true", help="the set's takes may come back in a run")
    args = parser.parse_args()

    from threadpoolctl import threadpool_limits

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, first_above, run
    from parlance.speech.source import DatabaseSource

    root = args.root or pathlib.Path(os.environ.get("PARLANCE_DEVSET_DIR", pathlib.Path.home() / ".cache/parlance/devset")) / "speakers"
    print(f"{'speaker':10s} {'frame':9s} runs  median to 0.9: default  gate   runs (steps) open   q(120) default / gate")
    for speaker in args.speakers.split(","):
        source = DatabaseSource.from_dir(root / speaker, replay=args.replay)
        for frame in args.frames.split(","):
            to, open_runs, open_steps, last = {}, 0, 0, {}
            for gate in (None, 2.0):
                config = RunConfig(LearnerConfig(frame=frame, units_gate=gate, em_restart=False),   # as measured
                                   iterations=args.iterations)
                seeds = np.random.SeedSequence(1218).spawn(args.runs)
                q, opened = [], []
                for seed in seeds:
                    steps_open = []
                    with threadpool_limits(1):
                        r = run(config, source, np.random.default_rng(seed),
                                each_step=lambda learner, step: steps_open.append(
                                    learner.posterior_._units is not None and learner.posterior_._units.open))
                    q.append(r.q_true)
                    opened.append(sum(steps_open))
                q = np.array(q)
                to[gate], last[gate] = np.median(first_above(q, 0.9)), q[:, -1].mean()
                if gate is not None:
                    open_runs, open_steps = sum(o > 0 for o in opened), sum(opened)
            print(f"{speaker:10s} {frame:9s} {args.runs:4d}  {to[None]:20g}  {to[2.0]:5g}   {open_runs:4d} ({open_steps})"
                  f"        {last[None]:.4f} / {last[2.0]:.4f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
