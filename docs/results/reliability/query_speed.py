"""The report's query (``reliability()`` and ``mistake_probabilities()``, what the server asks
after each answer) before and after a change, in one process: the package at a base commit is
imported as ``parlance_base`` (a copy whose imports are renamed), both posteriors take the same
steps, and every query is asked of both, alternating which goes first.

    git archive e10f356 | tar -x -C /tmp/base/parlance_base   # then rename its imports:
    grep -rl parlance --include=*.py /tmp/base/parlance_base | xargs sed -i -E \\
        's/\\bparlance\\./parlance_base./g; s/from parlance import/from parlance_base import/g'
    PYTHONPATH=/tmp/base OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python \\
        docs/results/reliability/query_speed.py bench 50,100,200,400,1000
    PYTHONPATH=/tmp/base ... query_speed.py runs --runs 12 --rates 0,0.1,0.2

``bench``: `parlance bench learner`'s history and posterior (gaussian-em, feedback), the steps
it times at each m (a whole cycle of focused EM's refreshes); per m the medians of the update
(both), of each query and of update + query, and the largest differences of what is reported.
``sweep``: the same history, every step asked, the differences only. ``runs``: seeded
simulations (`parlance simulate`'s learner, the simulation set's signals), asked after every
answer, each run's beliefs compared (bit for bit) and its reports (the differences).
"""

import argparse
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

FIELDS = ("agreement", "word_error", "button_error")


def _ms(f):
    """(CPU ms, f()): the process's CPU time, which the other processes' load moves less than
    the wall clock's (the lead's simulations share the two cores)."""
    t = time.process_time()
    out = f()
    return (time.process_time() - t) * 1e3, out


def _query(tp):
    return tp.reliability(), tp.mistake_probabilities()


class Diff:
    """The largest differences of the reported numbers, and the flags (p > 0.5) that differ."""

    def __init__(self):
        self.fields = dict.fromkeys(FIELDS, 0.0)
        self.mistakes, self.flags, self.counts, self.asked = 0.0, 0, 0, 0

    def add(self, old, new):
        (r_old, p_old), (r_new, p_new) = old, new
        for f in FIELDS:
            self.fields[f] = max(self.fields[f], abs(getattr(r_old, f) - getattr(r_new, f)))
        self.counts += (r_old.words, r_old.buttons) != (r_new.words, r_new.buttons)
        if len(p_old):
            self.mistakes = max(self.mistakes, float(np.abs(p_old - p_new).max()))
        self.flags += int(((p_old > 0.5) != (p_new > 0.5)).sum())
        self.asked += 1

    def __str__(self):
        fields = "  ".join(f"{f} {v:.1e}" for f, v in self.fields.items())
        return (f"max |diff| {fields}  mistake p {self.mistakes:.1e}  flags differing {self.flags}"
                f"  counts differing {self.counts}  ({self.asked} queries)")


def _posteriors(frame_name):
    import parlance.learner.posterior as new
    import parlance_base.learner.posterior as old
    from parlance.learner.agent import Learner
    from parlance.learner.frames import FRAMES
    from parlance_base.learner.frames import FRAMES as OLD_FRAMES

    optimal = Learner().optimal
    return (old.TaskPosterior(optimal, OLD_FRAMES[frame_name], em="full", score="batch"),
            new.TaskPosterior(optimal, FRAMES[frame_name], em="full", score="batch"))


def bench(args):
    from parlance.learner.bench import _refresh_gap, teaching_history
    from parlance.learner.frames import FRAMES

    sizes = sorted(int(s) for s in args.sizes.split(","))
    timed = {m: max(5, _refresh_gap(m)) for m in sizes}
    steps, _ = teaching_history(sizes[-1] + timed[sizes[-1]] + 1, frame=FRAMES[args.frame])
    old, new = _posteriors(args.frame)
    done, flip = 0, 0
    for m in sizes:
        while done < m:
            for tp in (old, new):
                tp.add_step(*steps[done])
            done += 1
        for tp in (old, new):
            tp.log_likelihood()
        times = {k: [] for k in ("update_old", "update_new", "query_old", "query_new")}
        diff = Diff()
        for _ in range(timed[m]):
            order = (("old", old), ("new", new))[:: 1 - 2 * (flip % 2)]
            flip += 1
            for name, tp in order:
                t, _ = _ms(lambda: (tp.add_step(*steps[done]), tp.log_likelihood()))
                times[f"update_{name}"].append(t)
            assert np.array_equal(old.posterior(), new.posterior()), "the beliefs differ"
            out = {}
            for name, tp in order:
                t, out[name] = _ms(lambda: _query(tp))
                times[f"query_{name}"].append(t)
            diff.add(out["old"], out["new"])
            done += 1
        med = {k: float(np.median(v)) for k, v in times.items()}
        step_old = float(np.median(np.add(times["update_old"], times["query_old"])))
        step_new = float(np.median(np.add(times["update_new"], times["query_new"])))
        print(f"m={m:4d}  update {med['update_old']:6.2f} / {med['update_new']:6.2f} ms  query "
              f"{med['query_old']:6.2f} -> {med['query_new']:5.2f} ms (x{med['query_new'] / med['query_old']:.2f})"
              f"  update + query {step_old:6.2f} -> {step_new:6.2f} ms  ({len(times['query_new'])} steps,"
              f" {new.n_classes} classes)", flush=True)
        print(f"        {diff}", flush=True)


def sweep(args):
    from parlance.learner.bench import teaching_history
    from parlance.learner.frames import FRAMES

    steps, _ = teaching_history(args.steps, frame=FRAMES[args.frame])
    old, new = _posteriors(args.frame)
    diff, at = Diff(), 0
    for step in steps:
        for tp in (old, new):
            tp.add_step(*step)
        diff.add(_query(old), _query(new))
        at += 1
        if at in (50, 100, 200, 400, 1000) or at == len(steps):
            print(f"{args.frame} steps 1-{at}: {diff}", flush=True)


def runs(args):
    import parlance.learner.simulation as new_sim
    import parlance_base.learner.simulation as old_sim
    from parlance.learner.agent import LearnerConfig
    from parlance.speech.source import simulation_source
    from parlance_base.learner.agent import LearnerConfig as OldConfig
    from parlance_base.speech.source import simulation_source as old_source

    sources = {"old": old_source(None, progress=False), "new": simulation_source(None, progress=False)}
    seeds = np.random.SeedSequence(args.seed).spawn(args.runs)
    total = Diff()
    for rate in (float(r) for r in args.rates.split(",")):
        diff, ms = Diff(), {"old": [], "new": []}
        for r in range(args.runs):
            asked, results = {}, {}
            for name, sim, config in (("old", old_sim, OldConfig), ("new", new_sim, LearnerConfig)):
                learner_config = config(frame=args.frame, learn_reliability=args.learn)
                run_config = sim.RunConfig(learner=learner_config, iterations=args.iterations,
                                           mistakes=rate, buttons=args.buttons)
                asked[name] = []

                def hook(learner, step, name=name):
                    t, out = _ms(lambda: _query(learner))
                    ms[name].append(t)
                    asked[name].append(out)

                results[name] = sim.run(run_config, sources[name], np.random.default_rng(seeds[r]),
                                        each_step=hook)
            for field in ("q_true", "q_top", "top_goal", "q_unknown", "actions", "mistakes"):
                assert np.array_equal(getattr(results["old"], field), getattr(results["new"], field)), field
            for a, b in zip(asked["old"], asked["new"]):
                diff.add(a, b)
                total.add(a, b)
        print(f"{args.frame} mistakes {rate:.2f} buttons {args.buttons} learn {args.learn}: {args.runs} runs"
              f" x {args.iterations} (beliefs identical)  query median {np.median(ms['old']):.2f} -> "
              f"{np.median(ms['new']):.2f} ms\n        {diff}", flush=True)
    print(f"all: {total}")


def main():
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="what", required=True)
    b = sub.add_parser("bench")
    b.add_argument("sizes")
    b.add_argument("--frame", default="feedback")
    s = sub.add_parser("sweep")
    s.add_argument("--steps", type=int, default=1000)
    s.add_argument("--frame", default="feedback")
    r = sub.add_parser("runs")
    r.add_argument("--runs", type=int, default=12)
    r.add_argument("--rates", default="0,0.1,0.2")
    r.add_argument("--iterations", type=int, default=150)
    r.add_argument("--buttons", type=float, default=0.0)
    r.add_argument("--frame", default="feedback")
    r.add_argument("--learn", action="store_true")
    r.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    with threadpool_limits(1):
        {"bench": bench, "sweep": sweep, "runs": runs}[args.what](args)


if __name__ == "__main__":
    sys.exit(main())
