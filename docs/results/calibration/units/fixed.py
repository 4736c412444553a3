"""The word-units score against today's learner on the same fixed histories (issue 20, item 4).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 nice -n 10 \\
        python docs/results/calibration/units/fixed.py CASE [--runs 40] [--answers 100] [--out FILE]

The histories are runs 0..N-1 of `parlance simulate OPTIONS --seed 1218` (targets_run.py's CASES,
the same SeedSequence(1218).spawn(100)[i]), taught in closed loop by today's default learner
(``--by units``: by the units learner instead). Each history's steps are then given, step by step,
to both learners, which score them: q(taught task) after every answer, and whether the most
likely task is the taught one. One JSON line a run and learner (OUT), then a summary. The
teaching learner's figures are its own closed-loop belief (a replay gives the same: it is a
function of the steps); the other learner replays the steps.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from targets_run import CASES, config_of  # noqa: E402

LEARNERS = {"default": "", "units": "--score units"}


def score(config, steps, goal: int) -> dict:
    from parlance.learner.agent import Learner

    learner = Learner(config.learner)
    q_true, q_top, top = [], [], []
    t = time.process_time()
    for step in steps:
        learner.observe(*step)
        q = learner.posterior()
        q_true.append(float(q[goal])), q_top.append(float(q.max())), top.append(int(q.argmax()))
    return {"q_true": _r(q_true), "q_top": _r(q_top), "top_goal": top, "cpu_s": round(time.process_time() - t, 2)}


def _r(q) -> list[float]:
    return [float(f"{v:.6g}") for v in q]


def summarise(path: pathlib.Path) -> None:
    """Per learner, over the histories: median answers to q(taught) > 0.9, mean q after answers 50
    and 100, precision at 0.9 after answer 10, runs confidently wrong at some step."""
    from parlance.learner.simulation import first_above

    rows = [json.loads(line) for line in path.read_text().splitlines()]
    for name in sorted({r["learner"] for r in rows}):
        mine = sorted((r for r in rows if r["learner"] == name), key=lambda r: r["run"])
        q = np.array([r["q_true"] for r in mine])
        top = np.array([r["q_top"] for r in mine])[:, 10:]
        right = np.array([np.array(r["top_goal"]) == r["goal"] for r in mine])[:, 10:]
        conf = top >= 0.9
        at = lambda n: f"{q[:, n - 1].mean():.3f}" if q.shape[1] >= n else "–"
        print(f"{name:8s} {len(mine)} histories: median to 0.9 {np.median(first_above(q, 0.9)):g}, "
              f"mean q(50) {at(50)}, q(100) {at(100)}, precision at 0.9 "
              f"{(conf & right).sum() / max(conf.sum(), 1):.4f} ({conf.sum()} steps), "
              f"runs confidently wrong {(conf & ~right).any(axis=1).sum()}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", choices=list(CASES))
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--answers", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1218)
    parser.add_argument("--by", choices=list(LEARNERS), default="default")
    parser.add_argument("--out", type=pathlib.Path, default=None)
    parser.add_argument("--summary", action="store_true", help="only summarise OUT")
    args = parser.parse_args()

    from parlance.learner.simulation import run
    from parlance.speech.source import simulation_source
    from threadpoolctl import threadpool_limits

    source = simulation_source(None, progress=False)
    options = CASES[args.case].replace("--iterations 300", f"--iterations {args.answers}")
    configs = {name: config_of(f"{options} {extra}".strip()) for name, extra in LEARNERS.items()}
    out = args.out or HERE / f"fixed-{args.case}-by-{args.by}.jsonl"
    if args.summary:
        summarise(out)
        return 0
    done = {(json.loads(l)["run"], json.loads(l)["learner"]) for l in out.read_text().splitlines()} if out.exists() else set()
    seeds = np.random.SeedSequence(args.seed).spawn(100)
    for i in range(args.runs):
        if all((i, name) in done for name in configs):
            continue
        steps = []
        with threadpool_limits(1):
            t = time.process_time()
            r = run(configs[args.by], source, np.random.default_rng(seeds[i]),
                    each_step=lambda learner, step: steps.append(step))
            taught = {"q_true": _r(r.q_true), "q_top": _r(r.q_top), "top_goal": r.top_goal.tolist(),
                      "cpu_s": round(time.process_time() - t, 2)}  # the teaching learner's own belief
            for name, config in configs.items():
                row = {"case": args.case, "options": options, "by": args.by, "run": i, "goal": r.goal,
                       "learner": name, **(taught if name == args.by else score(config, steps, r.goal))}
                with out.open("a") as f:
                    f.write(json.dumps(row) + "\n")
        print(f"run {i} done", flush=True)
    summarise(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
