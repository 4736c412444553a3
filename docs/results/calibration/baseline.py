"""Issue 20's calibration baseline: is the robot right when it says so, with the learner as it is?

    python docs/results/calibration/baseline.py [--runs 100] [--iterations 200] [--jobs 2]

Four teachers on the simulation set (fresh takes, none spoken twice in a run), the runner's
runs 0..RUNS-1 of seed 0 (so the first 20 are the committed experiments' runs of the same
configuration: Fig. 4 Gaussian, Fig. 7 full EM 10 % and 20 %, Fig. 6 ε-greedy's first 200
answers): feedback truthful, feedback with 10 % and 20 % mistakes, guidance truthful. After
answer 10: precision at 0.9, runs confidently wrong, flips (learner/calibration.py) and the
median answers to q(ξ*) > 0.9, each with a bootstrap 5-95 % interval over runs. Writes the
runner's outputs (summary.md, runs.csv, top.csv, curves.csv, the plot) and baseline.md /
baseline.json beside this script, and the reliability diagram as baseline.png.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT))

from parlance.learner import calibration  # noqa: E402
from parlance.learner.experiments.specs import Curve, Experiment, _cfg  # noqa: E402
from parlance.learner.simulation import first_above  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
RESAMPLES = 2000


def experiment(iterations: int) -> Experiment:
    curves = (Curve("feedback, truthful", _cfg(iterations)),
              Curve("feedback, 10% mistakes", _cfg(iterations, mistakes=0.1)),
              Curve("feedback, 20% mistakes", _cfg(iterations, mistakes=0.2)),
              Curve("guidance, truthful", _cfg(iterations, frame="guidance")))
    return Experiment("calibration-baseline", "Calibration baseline: the learner as it is, fresh takes",
                      curves, "(not in the paper) issue 20's targets: precision at 0.9 ≥ 0.99 truthful, "
                      "≥ 0.97 with mistakes; flips 0 truthful, ≤ 2 in 100 with mistakes.")


def interval(statistic, q_top, right, rng) -> list[float]:
    return [round(v, 4) for v in calibration.bootstrap(statistic, q_top, right, rng, RESAMPLES)]


def _finite(value) -> float | None:
    return float(value) if np.isfinite(value) else None


def figures(q_true, q_top, right, rng) -> dict:
    """The curve's figures, each with its bootstrap 5-95 % interval over runs."""
    runs = len(q_true)
    s = calibration.summary(q_top, right)
    hits = first_above(q_true, 0.9)
    picks = rng.integers(runs, size=(RESAMPLES, runs))
    medians = np.median(hits[picks], axis=1)
    return {
        "runs": runs, "confident_steps": s["confident_steps"],
        "precision": s["precision"],
        "precision_5_95": interval(lambda a, b: calibration.precision(a, b)[0], q_top, right, rng),
        "confidently_wrong_runs": s["confidently_wrong_runs"],
        "confidently_wrong_5_95": interval(lambda a, b: calibration.confidently_wrong(a, b).sum(), q_top, right, rng),
        "flips": s["flips"],
        "flips_5_95": interval(lambda a, b: calibration.flips(a, b).sum(), q_top, right, rng),
        "median_to_0.9": _finite(np.median(hits)),  # None: fewer than half the runs got there
        "median_to_0.9_5_95": [_finite(v) for v in np.percentile(medians, (5, 95), method="lower")],
        "reached_0.9": int(np.isfinite(hits).sum()),
        "reliability": s["reliability"],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, default=HERE / "baseline")
    args = parser.parse_args()

    from parlance.learner.experiments.report import source_commit, write_all
    from parlance.learner.experiments.runner import limit_threads, run_experiment
    from parlance.speech.source import simulation_source

    limit_threads()
    source = simulation_source()
    exp = experiment(args.iterations)
    result = run_experiment(exp, source, runs=args.runs, seed=0, jobs=args.jobs, progress=False)
    command = (f"python docs/results/calibration/baseline.py --runs {args.runs} "
               f"--iterations {args.iterations}")
    source_name = f"{source.name} ({len(source.words)} words, no take spoken twice in a run)"
    write_all(result, args.out, command, source_name, args.out / "reliability.png")
    rng = np.random.default_rng(20)
    rows = {c.label: figures(result.q[c.label], result.q_top[c.label], result.right[c.label], rng)
            for c in exp.curves}
    commit = source_commit()
    (args.out / "baseline.json").write_text(json.dumps({"command": command, "commit": commit,
                                                        "curves": rows}, indent=1))
    lines = [f"# {exp.title}", "", f"Command: `{command}`", "",
             f"Commit: {commit}; per-run data: [runs.csv](runs.csv) (q(ξ*)), [top.csv](top.csv) (top task's q "
             f"and whether it was the taught one); speech: {source_name}; wall time {result.wall:.0f} s.", "",
             f"{args.runs} runs a teacher, {args.iterations} answers, after answer {calibration.AFTER}; "
             f"in brackets the bootstrap 5-95 % interval over runs ({RESAMPLES} resamples).", "",
             "| teacher | confident steps | precision at 0.9 | confidently wrong runs | flips | median to q(ξ*) > 0.9 |",
             "|---|---|---|---|---|---|"]
    for label, r in rows.items():
        p = "–" if r["precision"] is None else f"{r['precision']:.4f}"
        never = f"> {args.iterations}"
        median, low, high = (never if v is None else f"{v:g}" for v in (r["median_to_0.9"], *r["median_to_0.9_5_95"]))
        lines.append(
            f"| {label} | {r['confident_steps']} | {p} [{r['precision_5_95'][0]:.4f}, {r['precision_5_95'][1]:.4f}] | "
            f"{r['confidently_wrong_runs']}/{r['runs']} [{r['confidently_wrong_5_95'][0]:g}, "
            f"{r['confidently_wrong_5_95'][1]:g}] | {r['flips']}/{r['runs']} [{r['flips_5_95'][0]:g}, "
            f"{r['flips_5_95'][1]:g}] | {median} [{low}, {high}] ({r['reached_0.9']}/{r['runs']} got there) |")
    lines += ["", "![reliability](reliability.png)", ""]
    (args.out / "baseline.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
