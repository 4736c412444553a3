"""Fixed data for the reliability estimators: fresh.py's runs, their steps stored once.

``record`` runs ``parlance simulate --mistakes M --iterations 150 --seed S``'s runs r (as
fresh.py, the default learner) and stores per run every step (state, action, next state,
signal, button), the true mistakes and the goal, and the query's answers after answer 150
(``reliability()``, ``mistake_probabilities()``) as the learner gave them in the loop; one
.npz a run in DIR (kept out of git: ~2.8 MB per 100 runs; a run already there is skipped).
``rebuild`` gives the learner of a stored run after its last step (``Learner.replay``, as the
server rebuilds a session) so that every estimator reads the same histories:
estimators.py.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/reliability/histories.py record DIR --seed 0 --runs 100
"""

import argparse
import os
import sys

import numpy as np

RATES = (0.0, 0.1, 0.2)


def path_of(directory: str, seed: int, rate: float, r: int) -> str:
    return os.path.join(directory, f"s{seed}-m{round(rate * 100):02d}-r{r:03d}.npz")


def record(args) -> None:
    from threadpoolctl import threadpool_limits

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, first_above, run
    from parlance.speech.source import simulation_source

    os.makedirs(args.dir, exist_ok=True)
    source = simulation_source(None, progress=False)
    seeds = np.random.SeedSequence(args.seed).spawn(args.first + args.runs)
    for r in range(args.first, args.first + args.runs):
        for rate in args.rates:
            out = path_of(args.dir, args.seed, rate, r)
            if os.path.exists(out):
                continue
            config = RunConfig(learner=LearnerConfig(frame="feedback"), iterations=args.iterations,
                               mistakes=rate)
            steps, seen = [], {}

            def each_step(learner, step):
                steps.append(step)
                if learner.n_steps == args.iterations:   # one query, after the last answer
                    seen["reliability"] = learner.reliability()
                    seen["flags"] = learner.mistake_probabilities()

            with threadpool_limits(1):
                res = run(config, source, np.random.default_rng(seeds[r]), each_step=each_step)
            believed = seen["reliability"]
            np.savez_compressed(
                out + ".tmp.npz", rate=rate, run=r, seed=args.seed, goal=res.goal,
                states=np.array([s[0] for s in steps]), actions=np.array([s[1] for s in steps]),
                next_states=np.array([s[2] for s in steps]),
                signals=np.stack([s[3] for s in steps]),
                buttons=np.array(["" if s[4] is None else s[4] for s in steps]),
                mistakes=res.mistakes, q_goal=res.q_true, q_unknown=res.q_unknown,
                first_above=first_above(res.q_true, 0.9),
                agreement=believed.agreement, word_error=believed.word_error,
                mistake_probabilities=seen["flags"])
            os.replace(out + ".tmp.npz", out)
            print(f"seed {args.seed} rate {rate} run {r}: share {res.mistakes.mean():.3f} "
                  f"believed {1 - believed.agreement:.3f}", flush=True)


def load(path: str) -> dict:
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def rebuild(run: dict):
    """The learner after the run's last step, from its steps alone."""
    from parlance.learner.agent import Learner, LearnerConfig

    learner = Learner(LearnerConfig(frame="feedback"))
    learner.replay((int(s), int(a), int(n), x, None if b == "" else str(b)) for s, a, n, x, b in
                   zip(run["states"], run["actions"], run["next_states"], run["signals"], run["buttons"]))
    return learner


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir")
    r.add_argument("--rates", type=lambda s: [float(x) for x in s.split(",")], default=list(RATES))
    r.add_argument("--runs", type=int, default=100)
    r.add_argument("--first", type=int, default=0)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--iterations", type=int, default=150)
    args = p.parse_args(argv)
    record(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
