"""`parlance experiment NAME`: reproduce one result of the paper's section III-B (or `all`)."""

from __future__ import annotations

import argparse
import csv
import shlex
import sys
from pathlib import Path


def register(sub) -> None:
    """Add the ``experiment`` subcommand to the top-level subparsers ``sub``."""
    from parlance.learner.experiments.specs import NAMES  # light: no numpy-heavy work at import

    p = sub.add_parser(
        "experiment", help="reproduce Table I or a figure (4-9) of the paper's section III-B",
        description="Simulated teachers speak words from a speech database; the measure is q(ξ*), "
                    "the normalised likelihood of the taught task, mean and standard error over runs. "
                    "Writes a PNG plot, curves.csv, summary.md (and table.csv for table1).")
    p.add_argument("name", choices=(*NAMES, "all"), metavar="NAME",
                   help=f"one of {', '.join(NAMES)}, or all")
    p.add_argument("--runs", type=int, default=20, help="runs per curve, each with its own start and goal (20)")
    p.add_argument("--speech-dir", type=Path, default=None,
                   help="speech database DIR/<word>/<take>.wav, or 'shipped' (its 12 takes a word); "
                        "default: the simulation set, 300 distinct takes a word, built once at first use")
    p.add_argument("--replay", action="store_true",
                   help="let the teacher say a take again within a run (the simulation before issue 20)")
    p.add_argument("--jobs", type=int, default=-1, help="worker processes (default: all cores)")
    p.add_argument("--seed", type=int, default=0, help="base seed (0)")
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default results/NAME/; with all, OUT/NAME/ for each)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the runs on a dask.distributed cluster: the scheduler's address, "
                        "e.g. tcp://10.0.0.1:8786 (needs pip install \"parlance[cluster]\")")
    p.add_argument("--backend", default=None, help=argparse.SUPPRESS)     # a joblib backend, e.g. ray
    p.add_argument("--iterations", type=int, default=None, help=argparse.SUPPRESS)  # smoke runs
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:

    from parlance.learner.experiments.report import (
        curve_rows, format_iterations, table_rows, write_all)
    from parlance.learner.experiments.calibration_report import calibration_markdown, calibration_rows
    from parlance.learner.experiments.runner import limit_threads, run_experiments
    from parlance.learner.experiments.specs import EXPERIMENTS, NAMES

    limit_threads()
    if args.runs < 1 or (args.iterations is not None and args.iterations < 1):
        print("parlance experiment: --runs and --iterations must be at least 1", file=sys.stderr)
        return 2
    from parlance.learner.teacher import OutOfTakes
    from parlance.speech.source import simulation_source

    try:
        source = simulation_source(args.speech_dir, replay=args.replay, progress=not args.no_progress)
    except Exception as exc:  # a missing or malformed database: say so, do not trace back
        print(f"parlance experiment: cannot read the speech database: {exc}", file=sys.stderr)
        return 2
    source_name = f"{source.name} ({len(source.words)} words"
    source_name += ", takes replayed within a run)" if source.replay else ", no take spoken twice in a run)"
    if source.skipped:  # unusable takes of the speech database, left out
        from parlance.speech.database import format_skipped

        source_name += f" ({len(source.skipped)} unusable recordings skipped)"
        print(format_skipped(source.skipped))
    command = _command(args)

    # fig4 before table1: Table I's one-word runs are the first 100 iterations of Fig. 4's.
    names = ("fig4", "table1", *NAMES[2:]) if args.name == "all" else (args.name,)
    exps = [EXPERIMENTS[name] if args.iterations is None else EXPERIMENTS[name].with_iterations(args.iterations)
            for name in names]
    context = _backend(args.backend)
    timings, calibrated, per_run = [], [], []
    with context:  # all: one pool of runs, longest first across the experiments
        results = run_experiments(exps, source, runs=args.runs, seed=args.seed, jobs=args.jobs,
                                  progress=not args.no_progress, scheduler=args.scheduler)
        while True:
            try:
                result = next(results, None)
            except OutOfTakes as exc:
                print(f"parlance experiment: {exc}", file=sys.stderr)
                return 2
            except (OSError, RuntimeError) as exc:  # no scheduler there, or no dask installed
                if args.scheduler is None:
                    raise
                print(f"parlance experiment: cannot run on the cluster at {args.scheduler}: "
                      f"{exc}", file=sys.stderr)
                return 1
            if result is None:
                break
            exp = result.experiment
            name = exp.name
            if args.name == "all":
                out = (args.out or Path("results")) / name
            else:
                out = args.out or Path("results") / name
            reliability = (args.out or Path("results")) / "calibration" / f"{name}.png" if args.name == "all" else None
            write_all(result, out, command, source_name, reliability)
            calibrated += [{"experiment": f"[{name}](../{name}/summary.md)", **row} for row in calibration_rows(result)]
            timings.append((name, result.wall, sum(result.cpu.values())))
            per_run += [(name, label, r, seconds) for label, runs in result.cpu_runs.items()
                        for r, seconds in enumerate(runs) if seconds == seconds]  # not the reused (NaN)
            print(f"{name}: {result.wall:.0f} s -> {out}/")
            if exp.table:
                for c, w, m, s in table_rows(result):
                    paper = exp.table[c, w]
                    print(f"  {c:8s} {w} word(s): {m:.2f} ({s:.2f})   paper {paper[0]:.1f} ({paper[1]:.1f})")
            else:
                for r in curve_rows(result):
                    print(f"  {r['curve']:32s} q_end {r['mean_end']:.2f} ± {r['sem_end']:.2f}   "
                          f">0.5 at {format_iterations(r['first_0.5'], r['iterations'])}, "
                          f">0.9 at {format_iterations(r['first_0.9'], r['iterations'])}")
    if args.name == "all":
        parent = args.out or Path("results")
        lines = [f"# Timing of `{command}`", "",
                 "The runs of all experiments go to one pool, the longest first (see "
                 "learner/experiments/runner.py, run_experiments); a run an earlier experiment "
                 "also needs is computed once, so an experiment's CPU time is that of the runs it "
                 "added. \"Done at\": when its last run came in, seconds from the start.", "",
                 "| experiment | done at s | CPU s |", "|---|---|---|"]
        lines += [f"| [{n}]({n}/summary.md) | {w:.0f} | {c:.0f} |" for n, w, c in sorted(timings, key=lambda t: NAMES.index(t[0]))]
        lines += [f"| total | {max(t[1] for t in timings):.0f} | {sum(t[2] for t in timings):.0f} |", ""]
        (parent / "timing.md").write_text("\n".join(lines))
        with open(parent / "timing-runs.csv", "w", newline="") as fh:  # the CPU seconds of every run
            writer = csv.writer(fh)
            writer.writerow(["experiment", "curve", "run", "cpu_s"])
            writer.writerows((n, c, r, f"{s:.2f}") for n, c, r, s in per_run)
        text = [f"# Calibration of `{command}`", "", f"Speech: {source_name}. Reliability diagrams: "
                + ", ".join(f"[{n}]({n}.png)" for n in names) + ".", ""]
        text += calibration_markdown(calibrated, args.runs, None, per_run=None)
        (parent / "calibration" / "summary.md").write_text("\n".join(text))
        print(f"all: {max(t[1] for t in timings):.0f} s")
    return 0


def _command(args: argparse.Namespace) -> str:
    parts = ["parlance", "experiment", args.name, "--runs", str(args.runs), "--seed", str(args.seed)]
    if args.speech_dir:
        parts += ["--speech-dir", str(args.speech_dir)]
    if args.replay:
        parts.append("--replay")
    if args.out:
        parts += ["--out", str(args.out)]
    if args.iterations:
        parts += ["--iterations", str(args.iterations)]
    return " ".join(shlex.quote(p) for p in parts)


def _backend(name: str | None):
    """A joblib backend for the runs (ray, threading, ...) or the default (loky); for Dask use
    --scheduler."""
    import contextlib

    if name is None:
        return contextlib.nullcontext()
    import joblib

    if name == "ray":
        from ray.util.joblib import register_ray

        register_ray()
    return joblib.parallel_config(backend=name)
