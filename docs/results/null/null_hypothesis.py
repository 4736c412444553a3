"""Measurements behind the null hypothesis ("the signals carry no meaning", docs/design.md).

    python docs/results/null/null_hypothesis.py runs  SOURCE FRAME RUNS ITERATIONS [VARIANTS_JSON] [--out F]
    python docs/results/null/null_hypothesis.py gains SOURCE FRAME RUNS ITERATIONS [--out F]

SOURCE is ``noise`` (every word sounds the same: SyntheticSource(separation=0)), ``speech``
(the shipped database, or ``--speech-dir DIR``) or ``one-word`` (recorded takes of one word,
word r mod 24 of the database, whatever the meaning: a real teacher who says the same word
every time). Run r is seeded by (0, r) (runs) or (1, r) (gains): the same start, goal and words
for every variant.

* ``runs``: closed-loop teaching, per variant (a JSON list of LearnerConfig overrides, default
  ``[{}]``): the top task's highest q after step 10, the runs confidently wrong (a wrong task
  above 0.9 after step 10; with noise or one word, any task), the iterations to q(ξ*) > 0.9 per run, and the mean "I can't tell
  yet" mass at steps 10, 20, 40.
* ``gains``: per step (with the first variant's options), the score of the taught task and of the best other task with the
  signals meaning something (without the BIC penalty) less that of "they mean nothing", with
  the penalty beside them: what the penalty must exceed for noise and stay below for speech.

``--out`` writes every run's numbers as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time


class OneWord:
    """A database's takes of one word, drawn whatever word the teacher means."""

    def __init__(self, source, word: str):
        self.source, self.word, self.words = source, word, source.words

    def draw(self, word, rng):
        return self.source.draw(self.word, rng)


def _source(kind: str, r: int = 0, speech_dir: str | None = None):
    if kind in ("speech", "one-word"):
        from parlance.speech.source import DatabaseSource

        source = DatabaseSource.from_dir(speech_dir, replay=True)
        return source if kind == "speech" else OneWord(source, source.words[r % len(source.words)])
    from parlance.learner.teacher import SyntheticSource

    return SyntheticSource(separation=0.0)


def _teach(kind: str, frame: str, seed: tuple, iterations: int, options: dict, each_step=None,
           mistakes: float = 0.0, words: int = 1, speech_dir: str | None = None):
    """One closed-loop session (:func:`learner.simulation.run`); ``each_step(learner, goal)``
    gives a row per step."""
    import numpy as np
    from threadpoolctl import threadpool_limits

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, run

    with threadpool_limits(1):
        rng = np.random.default_rng(seed)
        start, goal = int(rng.integers(624)), int(rng.integers(624))
        config = RunConfig(LearnerConfig(frame=frame, **options), iterations=iterations,
                           words_per_meaning=words, mistakes=mistakes)
        rows = []
        run(config, _source(kind, seed[1], speech_dir), rng, start=start, goal=goal,
            each_step=lambda learner, _: rows.append(each_step(learner, goal)))
        return rows


def _run_row(learner, goal):
    q = learner.posterior()
    top = int(q.argmax())
    return float(q[goal]), float(q[top]), top != goal, learner.unknown_probability()


def _gain_row(learner, goal):
    import numpy as np

    from parlance.learner.posterior import null_penalty

    tp = learner.posterior_
    penalty = null_penalty("gaussian", tp.n_meanings, tp.signals.shape[1], tp.n_learnt)
    meaningful = tp.log_likelihood() + penalty
    meaningless = tp.null_log_likelihood().max()
    return (float(meaningful[goal] - meaningless), float(np.delete(meaningful, goal).max() - meaningless),
            penalty)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["runs", "gains"])
    parser.add_argument("source", choices=["noise", "speech", "one-word"])
    parser.add_argument("frame", choices=["feedback", "guidance"])
    parser.add_argument("runs", type=int)
    parser.add_argument("iterations", type=int)
    parser.add_argument("variants", nargs="?", default="[{}]")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--mistakes", type=float, default=0.0, help="the teacher's mistake rate")
    parser.add_argument("--words", type=int, default=1, help="words per meaning")
    parser.add_argument("--speech-dir", default=None, help="a database instead of the shipped one")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import numpy as np
    from joblib import Parallel, delayed

    from parlance.learner.simulation import first_above

    dump = {}
    if args.what == "gains":
        res = np.array(Parallel(n_jobs=args.jobs)(
            delayed(_teach)(args.source, args.frame, (1, r), args.iterations,
                            json.loads(args.variants)[0], _gain_row,
                            args.mistakes, args.words, args.speech_dir)
            for r in range(args.runs)))                                  # (runs, steps, 3)
        for n in (5, 10, 15, 20, 25, 30, 35, 40, 50, 60, 80, 100, 150, 200):
            if n <= args.iterations:
                g = res[:, n - 1]
                print(f"{args.source} {args.frame} m={args.mistakes} w={args.words} n={n:3d}: taught task median {np.median(g[:, 0]):6.1f} "
                      f"min {g[:, 0].min():6.1f} | best other max {g[:, 1].max():6.1f} "
                      f"median {np.median(g[:, 1]):6.1f} | BIC {g[0, 2]:5.1f}")
        dump["gains"] = res.round(2).tolist()
    else:
        for options in json.loads(args.variants):
            clock = time.time()
            res = np.array(Parallel(n_jobs=args.jobs)(
                delayed(_teach)(args.source, args.frame, (0, r), args.iterations, options, _run_row,
                            args.mistakes, args.words, args.speech_dir)
                for r in range(args.runs)))                              # (runs, steps, 4)
            q_true, q_top, wrong, unknown = res[..., 0], res[..., 1], res[..., 2] > 0, res[..., 3]
            if args.source != "speech":  # words that carry no meaning: no task is right
                wrong = np.ones_like(wrong)
            hits = first_above(q_true, 0.9)
            late = slice(10, None)
            print(f"{args.source} {args.frame} m={args.mistakes} w={args.words} {options}: top task's q after step 10 at most "
                  f"{q_top[:, late].max():.3f}; runs confidently wrong after step 10: "
                  f"{int(((q_top > 0.9) & wrong)[:, late].any(axis=1).sum())}/{args.runs}; iterations to "
                  f"q(ξ*) > 0.9: median {np.median(hits)}, per run {hits.tolist()}; I can't tell yet at "
                  f"10/20/40: {[round(float(unknown[:, min(k, args.iterations) - 1].mean()), 2) for k in (10, 20, 40)]} "
                  f"({time.time() - clock:.0f} s)", flush=True)
            dump[json.dumps(options)] = {"q_true": q_true.round(4).tolist(), "q_top": q_top.round(4).tolist(),
                                         "top_wrong": wrong.astype(int).tolist(),
                                         "q_unknown": unknown.round(4).tolist()}
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"args": vars(args), **dump}, f)


if __name__ == "__main__":
    main()
