"""Per-run data for the learnt reliability: simulate's runs (same seeds: SeedSequence(seed).spawn),
one JSON line per run as it finishes, so that a slow machine still leaves every finished run.

    PYTHONPATH=$PWD python docs/results/reliability/runs.py OUT.jsonl --mistakes 0.2 [--learn] [--runs 20]
"""

import argparse
import json

import numpy as np
from threadpoolctl import threadpool_limits

from learner.agent import LearnerConfig
from learner.simulation import RunConfig, first_above, run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--mistakes", type=float, default=0.2)
    p.add_argument("--learn", action="store_true")
    p.add_argument("--frame", default="feedback")
    p.add_argument("--iterations", type=int, default=150)
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--first", type=int, default=0)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    from speech.source import DatabaseSource

    source = DatabaseSource.from_dir(None)
    config = RunConfig(learner=LearnerConfig(frame=args.frame, learn_reliability=args.learn),
                       iterations=args.iterations, mistakes=args.mistakes)
    seeds = np.random.SeedSequence(args.seed).spawn(args.first + args.runs)
    for r in range(args.first, args.first + args.runs):
        with threadpool_limits(1):
            res = run(config, source, np.random.default_rng(seeds[r]))
        after10 = slice(10, None)
        confident = res.q_top[after10] >= 0.9
        row = {"run": r, "learn": args.learn, "mistakes_rate": args.mistakes, "goal": res.goal,
               "mistake_share": float(res.mistakes.mean()),
               "believed_error": float(1 - res.agreement[-1]),
               "first_above_0.9": float(first_above(res.q_true, 0.9)),
               "q_final": float(res.q_true[-1]),
               "confident_steps": int(confident.sum()),
               "confident_right": int((confident & (res.top_goal[after10] == res.goal)).sum()),
               "flags_right": float(((res.flags > 0.5) == res.mistakes).mean()),
               "agreement": [None if np.isnan(a) else round(float(a), 4) for a in res.agreement],
               "q_true": [round(float(q), 4) for q in res.q_true]}
        with open(args.out, "a") as f:
            f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
