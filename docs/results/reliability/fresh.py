"""The reliability the robot reports, against each run's actual share of mistakes, on fresh signals.

Issue 20's target: by answer 150, the believed error (1 - ``Learner.reliability().agreement``)
within 0.05 of the share of that run's answers that were mistakes, in >= 90 % of runs, for
teachers at 0, 10 and 20 % mistakes. The runs are ``parlance simulate --mistakes M
--iterations 150 --seed 0``'s runs r = 0, 1, ... (the simulation set, feedback, Gaussian, the
default learner: the score's rates fixed); the reliability is only asked after answer 150, so
the runs' beliefs are those simulate gives. One CSV row per finished run, appended at once (a
run already in the file is skipped, so the script resumes); rates interleaved run by run.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/reliability/fresh.py run fresh.csv --runs 100
    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/reliability/fresh.py run fresh-learnt.csv --learn --rates 0.2
    .venv/bin/python docs/results/reliability/fresh.py summary docs/results/reliability/fresh*.csv
"""

import argparse
import csv
import os
import sys

import numpy as np

FIELDS = ["rate", "run", "goal", "answers", "mistakes", "mistake_share", "believed_error",
          "word_error", "abs_error", "within_0.05", "q_goal_final", "q_unknown_final",
          "first_above_0.9", "flagged", "flags_right", "flagged_true_mistakes"]
TOLERANCE = 0.05


def _rows(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def run_all(args) -> None:
    from threadpoolctl import threadpool_limits

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, first_above, run
    from parlance.speech.source import simulation_source

    source = simulation_source(None, progress=False)
    done = {(float(r["rate"]), int(r["run"])) for r in _rows(args.out)}
    seeds = np.random.SeedSequence(args.seed).spawn(args.first + args.runs)
    new = not os.path.exists(args.out)
    for r in range(args.first, args.first + args.runs):
        for rate in args.rates:
            if (rate, r) in done:
                continue
            config = RunConfig(learner=LearnerConfig(frame=args.frame, learn_reliability=args.learn),
                               iterations=args.iterations, mistakes=rate)
            seen = {}

            def at_the_end(learner, step):
                if learner.n_steps == args.iterations:   # one query, after the last answer
                    seen["reliability"] = learner.reliability()
                    seen["flags"] = learner.mistake_probabilities()

            with threadpool_limits(1):
                res = run(config, source, np.random.default_rng(seeds[r]), each_step=at_the_end)
            believed, flags = seen["reliability"], seen["flags"] > 0.5
            share = float(res.mistakes.mean())
            error = 1.0 - believed.agreement
            row = {"rate": rate, "run": r, "goal": res.goal, "answers": args.iterations,
                   "mistakes": int(res.mistakes.sum()), "mistake_share": round(share, 4),
                   "believed_error": round(error, 4), "word_error": round(believed.word_error, 4),
                   "abs_error": round(abs(error - share), 4),
                   "within_0.05": int(abs(error - share) <= TOLERANCE),
                   "q_goal_final": round(float(res.q_true[-1]), 4),
                   "q_unknown_final": round(float(res.q_unknown[-1]), 4),
                   "first_above_0.9": first_above(res.q_true, 0.9),
                   "flagged": int(flags.sum()), "flags_right": round(float((flags == res.mistakes).mean()), 4),
                   "flagged_true_mistakes": int((flags & res.mistakes).sum())}
            with open(args.out, "a", newline="") as f:
                writer = csv.DictWriter(f, FIELDS)
                if new:
                    writer.writeheader()
                    new = False
                writer.writerow(row)
            print(f"rate {rate} run {r}: share {share:.3f} believed {error:.3f}", flush=True)


def bootstrap_mean(values: np.ndarray, rng: np.random.Generator, n: int = 2000) -> tuple[float, float]:
    """5-95 % percentile interval of the mean over runs resampled with replacement."""
    means = values[rng.integers(len(values), size=(n, len(values)))].mean(axis=1)
    return float(np.percentile(means, 5)), float(np.percentile(means, 95))


def summary(args) -> None:
    rng = np.random.default_rng(0)
    for path in args.paths:
        rows = _rows(path)
        for rate in sorted({float(r["rate"]) for r in rows}):
            mine = [r for r in rows if float(r["rate"]) == rate]
            within = np.array([int(r["within_0.05"]) for r in mine], float)
            err = np.array([float(r["believed_error"]) - float(r["mistake_share"]) for r in mine])
            low, high = bootstrap_mean(within, rng)
            flags = np.array([float(r["flags_right"]) for r in mine])
            shown = np.array([float(r["q_unknown_final"]) <= 0.5 for r in mine])
            print(f"{path}, mistakes {rate:.0%}: {len(mine)} runs; believed error within {TOLERANCE} of "
                  f"the run's mistake share in {within.mean():.3f} of runs (5-95 % [{low:.3f}, {high:.3f}]); "
                  f"error (believed - actual) median {np.median(err):+.4f}, mean {err.mean():+.4f}, "
                  f"|max| {np.abs(err).max():.4f}; where the page shows it (I can't tell yet <= 0.5 at "
                  f"the end, {int(shown.sum())} runs): {within[shown].mean() if shown.any() else float('nan'):.3f}; "
                  f"flags (p > 0.5) agreeing with the true mistakes {flags.mean():.3f} of answers; "
                  f"q(goal) at the end {np.mean([float(r['q_goal_final']) for r in mine]):.3f}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("out")
    r.add_argument("--rates", type=lambda s: [float(x) for x in s.split(",")], default=[0.0, 0.1, 0.2])
    r.add_argument("--runs", type=int, default=100)
    r.add_argument("--first", type=int, default=0)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--iterations", type=int, default=150)
    r.add_argument("--frame", default="feedback")
    r.add_argument("--learn", action="store_true",
                   help="the score learns the rates too (learn_reliability; write to another file)")
    s = sub.add_parser("summary")
    s.add_argument("paths", nargs="+")
    args = p.parse_args(argv)
    run_all(args) if args.command == "run" else summary(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
