"""Issue 20's targets, run by run: `parlance simulate --runs N --seed S --jobs 1` one run at a time.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 nice -n 10 \\
        python docs/results/calibration/targets_run.py CASE [CASE ...] [--runs 100] [--seed 1218] [--first 0]

Run i of a case is run i of `parlance simulate ARGS --runs N --seed S` (the same
SeedSequence(S).spawn(N)[i], the same simulation set, fresh takes): this script only writes each
run as a JSON line the moment it ends (OUT/CASE.jsonl, with its CPU seconds), so a session that
must stop keeps the runs it finished, and a second call resumes after the last one. targets.py
turns the lines into the committed CSVs and the figures.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent

# case -> the `parlance simulate` options it stands for (besides --runs/--seed/--jobs 1)
CASES = {
    "feedback": "--iterations 300",
    "guidance": "--frame guidance --iterations 300",
    "words3": "--words-per-meaning 3 --iterations 300",
    "words6": "--words-per-meaning 6 --iterations 300",
    "mistakes10": "--mistakes 0.1 --iterations 300",
    "mistakes20": "--mistakes 0.2 --iterations 300",
    "buttons": "--buttons 1.0 --iterations 150",
    # the word-units score (docs/results/calibration/units/README.md), the same runs
    "units-feedback": "--score units --iterations 300",
    "units-guidance": "--frame guidance --score units --iterations 300",
    "units-words3": "--words-per-meaning 3 --score units --iterations 300",
    "units-words6": "--words-per-meaning 6 --score units --iterations 300",
    # identical words (separation 0), the frame inferred: no task and no frame may pass 0.9
    "units-same-feedback": "--frame auto --teacher-frame feedback --score units --synthetic 0 --iterations 200",
    "units-same-guidance": "--frame auto --teacher-frame guidance --score units --synthetic 0 --iterations 200",
    # the score's EM also restarted from the signals' own groups (docs/results/calibration/restart), the same runs
    "restart-mistakes20": "--mistakes 0.2 --em-restart --iterations 300",
    "restart-mistakes10": "--mistakes 0.1 --em-restart --iterations 300",
    "restart-feedback": "--em-restart --iterations 300",
    "restart-guidance": "--frame guidance --em-restart --iterations 300",
    "restart-words3": "--words-per-meaning 3 --em-restart --iterations 300",
    "restart-words6": "--words-per-meaning 6 --em-restart --iterations 300",
    # identical words (separation 0), known frames (full EM: the restart's score)
    "restart-same-feedback": "--em-restart --synthetic 0 --iterations 200",
    "restart-same-guidance": "--frame guidance --em-restart --synthetic 0 --iterations 200",
    # word units once the signals fall in more than 2 units a meaning (--units-gate 2, docs/results/calibration/gate)
    "gate-words6": "--words-per-meaning 6 --units-gate 2 --iterations 300",
    "gate-words3": "--words-per-meaning 3 --units-gate 2 --iterations 300",
    "gate-feedback": "--units-gate 2 --iterations 300",
    "gate-guidance": "--frame guidance --units-gate 2 --iterations 300",
    "gate-mistakes10": "--mistakes 0.1 --units-gate 2 --iterations 300",
    "gate-mistakes20": "--mistakes 0.2 --units-gate 2 --iterations 300",
    "gate-same-feedback": "--units-gate 2 --synthetic 0 --iterations 200",
    "gate-same-guidance": "--frame guidance --units-gate 2 --synthetic 0 --iterations 200",
    # both: the score's EM restarted (one word a meaning) and the units' gate (several)
    "both-mistakes20": "--mistakes 0.2 --em-restart --units-gate 2 --iterations 300",
    "both-mistakes10": "--mistakes 0.1 --em-restart --units-gate 2 --iterations 300",
    "both-words3": "--words-per-meaning 3 --em-restart --units-gate 2 --iterations 300",
    "both-words6": "--words-per-meaning 6 --em-restart --units-gate 2 --iterations 300",
    "both-feedback": "--em-restart --units-gate 2 --iterations 300",
    "both-guidance": "--frame guidance --em-restart --units-gate 2 --iterations 300",
    "both-same-feedback": "--em-restart --units-gate 2 --synthetic 0 --iterations 200",
    "both-same-guidance": "--frame guidance --em-restart --units-gate 2 --synthetic 0 --iterations 200",
}


def _args(options: str):
    from parlance.learner import cli

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    cli.register(sub, sub.add_parser("bench").add_subparsers())
    return parser.parse_args(["simulate", *options.split()])


def source_of(options: str):
    """The signals `parlance simulate OPTIONS` draws from (its own --synthetic / --speech-dir)."""
    from parlance.learner import cli

    args = _args(options)
    return cli._source(args) if (
        args.synthetic is not None or args.speech_dir is not None) else None


def config_of(options: str):
    """The RunConfig `parlance simulate OPTIONS` runs (its own parser and defaults)."""
    from parlance.learner import cli
    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig

    args = _args(options)
    return RunConfig(
        learner=LearnerConfig(frame=args.frame, classifier=args.classifier, em=args.em, score=args.score,
                              alpha=args.alpha, action_selection=args.action_selection,
                              stall_guard=not args.no_stall_guard, learn_reliability=args.learn_reliability,
                              evidence=args.evidence, em_restart=cli.learner_default(args, "em_restart"),
                              units_gate=cli.learner_default(args, "units_gate")),
        iterations=args.iterations, words_per_meaning=args.words_per_meaning, mistakes=args.mistakes,
        buttons=args.buttons, teacher_frame=args.teacher_frame, goal_distance=args.goal_distance)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="+", choices=list(CASES))
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1218)
    parser.add_argument("--first", type=int, default=0,
                        help="skip runs before this one (extending a case whose earlier lines live elsewhere)")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("/tmp/parlance-calibration"))
    args = parser.parse_args()

    from parlance.learner.simulation import _one_run
    from parlance.speech.source import simulation_source

    source = simulation_source(None, progress=False)
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = np.random.SeedSequence(args.seed).spawn(args.runs)
    for case in args.cases:
        config = config_of(CASES[case])
        own = source_of(CASES[case])
        path = args.out / f"{case}.jsonl"
        done = {json.loads(line)["run"] for line in path.read_text().splitlines()} if path.exists() else set()
        for i, seed in enumerate(seeds):
            if i in done or i < args.first:
                continue
            t = time.process_time()
            r = _one_run(config, own or source, seed)
            row = {"case": case, "options": CASES[case], "seed": args.seed, "runs": args.runs, "run": i,
                   "cpu_s": round(time.process_time() - t, 3), "start": r.start, "goal": r.goal,
                   "q_true": r.q_true.tolist(), "q_top": r.q_top.tolist(), "top_goal": r.top_goal.tolist(),
                   "mistakes": r.mistakes.astype(int).tolist()}
            if len(r.q_frames) > 1:  # the frame inferred: the highest q(frame) of each frame
                row["q_frame_max"] = {f: round(float(q.max()), 6) for f, q in r.q_frames.items()}
            with path.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(f"{case} run {i}: {row['cpu_s']:.1f} CPU s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
