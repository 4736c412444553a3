"""The score's EM restarted from the signals' own groups (``LearnerConfig.em_restart``) against
the default, on fixed data: the stored runs of docs/results/reliability/histories.py (the
default learner's closed loop, feedback, 150 answers) rescored step by step, the same steps
for both, so only the score differs (a paired comparison).

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/calibration/restart/fixed.py \\
        rescore /tmp/relrep/h OUT.csv --seed 0 --rates 0.2 --variants default,restart
    .venv/bin/python docs/results/calibration/restart/fixed.py summary OUT.csv

One CSV row per run and variant: answers to q(goal) > 0.9 (first_above, -1: never), the steps
after answer 10 where a wrong task holds q >= 0.9, whether the run flips (confident on the
goal, later on another task), the confident steps and the right ones among them, q(goal) at
answers 50, 100, 150, and whether the default's q(goal) is the loop's own (a check: the stored
q_goal to 1e-9). Variants set batch.py's knobs (``VARIANTS``).
"""

import argparse
import csv
import glob
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "reliability"))
import histories  # noqa: E402

# name: (em_restart, knobs of learner/posterior/batch.py)
VARIANTS = {"default": (False, {}), "both": (True, {}),
            "groups5": (True, {"SCORE_RESUME": False, "SCORE_RESTART_ITER": 5}),   # the first try
            "resume": (True, {"SCORE_GROUPS": False}), "groups": (True, {"SCORE_RESUME": False}),
            "both60": (True, {"SCORE_RESTART_NATS": 60.0}),
            "both60top16": (True, {"SCORE_RESTART_NATS": 60.0, "SCORE_RESTART_TOP": 16}),
            # stop 31: the groups start only where the best class's fit hears this share as mistakes
            "gate04": (True, {"SCORE_GROUPS_GATE": 0.04}), "gate07": (True, {"SCORE_GROUPS_GATE": 0.07})}
AFTER, LEVEL = 10, 0.9
FIELDS = ["seed", "rate", "run", "goal", "variant", "first_above", "wrong_steps", "flip",
          "confident", "right", "q50", "q100", "q150", "loop_q", "cpu"]


def trajectory(run: dict, variant: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(q(goal), the top task, its q) after every answer, as ``variant`` scores the run's steps."""
    from parlance.learner.agent import Learner, LearnerConfig
    from parlance.learner.posterior import batch

    restart, knobs = VARIANTS[variant]
    kept = {k: getattr(batch, k) for k in knobs}
    for k, v in knobs.items():
        setattr(batch, k, v)
    try:
        t0 = time.process_time()
        learner = Learner(LearnerConfig(frame="feedback", em_restart=restart))
        goal = int(run["goal"])
        n = len(run["states"])
        q_goal, top, q_top = np.empty(n), np.empty(n, int), np.empty(n)
        for t in range(n):
            b = str(run["buttons"][t])
            learner.observe(int(run["states"][t]), int(run["actions"][t]), int(run["next_states"][t]),
                            run["signals"][t], None if b == "" else b, trace=False)
            q = learner.posterior()
            q_goal[t], top[t] = q[goal], int(np.argmax(q))
            q_top[t] = q[top[t]]
        return q_goal, top, q_top, time.process_time() - t0
    finally:
        for k, v in kept.items():
            setattr(batch, k, v)


def row(run: dict, variant: str) -> dict:
    q_goal, top, q_top, cpu = trajectory(run, variant)
    goal = int(run["goal"])
    right = top == goal
    late = slice(AFTER, None)
    confident = q_top[late] >= LEVEL
    wrong = confident & ~right[late]
    good = confident & right[late]
    first_good = np.argmax(good) if good.any() else len(good)
    flip = bool((wrong & (np.arange(len(good)) > first_good)).any())
    above = np.flatnonzero(q_goal > LEVEL)
    return {"seed": int(run["seed"]), "rate": float(run["rate"]), "run": int(run["run"]), "goal": goal,
            "variant": variant, "first_above": int(above[0]) + 1 if len(above) else -1,
            "wrong_steps": int(wrong.sum()), "flip": int(flip), "confident": int(confident.sum()),
            "right": int(good.sum()), "q50": round(float(q_goal[49]), 6), "q100": round(float(q_goal[99]), 6),
            "q150": round(float(q_goal[-1]), 6),
            "loop_q": int(np.allclose(q_goal, run["q_goal"], atol=1e-9, rtol=0)),
            "cpu": round(cpu, 2)}


def rescore(args) -> None:
    from threadpoolctl import threadpool_limits

    done = set()
    if os.path.exists(args.out):
        with open(args.out) as f:
            done = {(r["seed"], r["rate"], r["run"], r["variant"]) for r in csv.DictReader(f)}
    new = not os.path.exists(args.out)
    with open(args.out, "a", newline="") as f, threadpool_limits(1):
        w = csv.DictWriter(f, FIELDS)
        if new:
            w.writeheader()
        for rate in args.rates:
            paths = [histories.path_of(args.dir, args.seed, rate, r) for r in range(args.first, args.first + args.runs)]
            for path in paths:
                if not os.path.exists(path):
                    continue
                run = histories.load(path)
                for variant in args.variants:
                    key = (str(args.seed), str(float(rate)), str(int(run["run"])), variant)
                    if key in done:
                        continue
                    w.writerow(row(run, variant))
                    f.flush()


def _median_interval(values, rng, n=2000):
    values = np.asarray(values, float)
    boots = np.median(rng.choice(values, (n, len(values))), axis=1)
    return float(np.median(values)), float(np.quantile(boots, 0.05)), float(np.quantile(boots, 0.95))


def summary(args) -> None:
    with open(args.csv) as f:
        rows = list(csv.DictReader(f))
    rng = np.random.default_rng(0)
    groups = sorted({(r["seed"], r["rate"]) for r in rows})
    for seed, rate in groups:
        by = {}
        for r in rows:
            if (r["seed"], r["rate"]) == (seed, rate):
                by.setdefault(r["variant"], {})[int(r["run"])] = r
        common = sorted(set.intersection(*(set(v) for v in by.values())))
        print(f"seed {seed}, mistakes {float(rate):.0%}: {len(common)} runs scored by every variant")
        for variant, runs in by.items():
            rs = [runs[i] for i in common]
            fa = np.array([int(r["first_above"]) for r in rs])
            fa_m = np.where(fa < 0, 10**6, fa)   # never: above any answer
            med, lo, hi = _median_interval(fa_m, rng)
            conf = sum(int(r["confident"]) for r in rs)
            right = sum(int(r["right"]) for r in rs)
            wrong = sum(int(r["wrong_steps"]) for r in rs)
            print(f"  {variant:10s} median to 0.9 {med:g} [{lo:g}, {hi:g}] (never {int((fa < 0).sum())}), "
                  f"precision {right / max(conf, 1):.4f} ({conf} confident), wrong >= 0.9 steps {wrong} "
                  f"in {sum(int(r['wrong_steps']) > 0 for r in rs)} runs, flips {sum(int(r['flip']) for r in rs)}, "
                  f"q(150) {np.mean([float(r['q150']) for r in rs]):.3f}, loop_q {sum(int(r['loop_q']) for r in rs)}, "
                  f"cpu {np.mean([float(r['cpu']) for r in rs]):.2f} s")
        if "default" in by:
            for variant in by:
                if variant == "default":
                    continue
                d = np.array([int(by["default"][i]["first_above"]) for i in common])
                v = np.array([int(by[variant][i]["first_above"]) for i in common])
                both = (d > 0) & (v > 0)
                diff = v[both] - d[both]
                flip = lambda name: np.array([int(by[name][i]["flip"]) for i in common])
                count = lambda name, key: np.array([int(by[name][i][key]) for i in common])
                boots = rng.integers(len(common), size=(2000, len(common)))
                df = flip(variant)[boots].sum(axis=1) - flip("default")[boots].sum(axis=1)
                prec = lambda name: count(name, "right")[boots].sum(axis=1) / np.maximum(count(name, "confident")[boots].sum(axis=1), 1)
                dp = prec(variant) - prec("default")
                print(f"  {variant} - default: flips {int(flip(variant).sum() - flip('default').sum()):+d} "
                      f"[{np.quantile(df, 0.05):+g}, {np.quantile(df, 0.95):+g}], precision "
                      f"[{np.quantile(dp, 0.05):+.4f}, {np.quantile(dp, 0.95):+.4f}] (bootstrap 5-95 %, runs in pairs)")
                print(f"  {variant} - default, answers to 0.9 (both reach): mean {diff.mean():+.2f}, "
                      f"earlier {int((diff < 0).sum())}, later {int((diff > 0).sum())}, same {int((diff == 0).sum())}; "
                      f"reach only default {int(((d > 0) & (v < 0)).sum())}, only {variant} {int(((d < 0) & (v > 0)).sum())}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("rescore")
    r.add_argument("dir")
    r.add_argument("out")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--rates", type=lambda s: [float(x) for x in s.split(",")], default=[0.2, 0.1])
    r.add_argument("--runs", type=int, default=100)
    r.add_argument("--first", type=int, default=0)
    r.add_argument("--variants", type=lambda s: s.split(","), default=["default", "both"])
    s = sub.add_parser("summary")
    s.add_argument("csv")
    args = p.parse_args(argv)
    rescore(args) if args.command == "rescore" else summary(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
