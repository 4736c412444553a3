"""Paired runs: a curve of the experiment runner, old (as shipped) vs discriminative_focus, on the
same runs (start, goal, words) and the same random stream (moves, takes: key = the curve's config),
interleaved run by run (the order alternating), CPU seconds of each run in this process.

python pair.py OUT EXPERIMENT "CURVE" [RUNS]  -> OUT/<curve>.csv (per run and variant) and
OUT/<curve>-q.csv (every run's q(goal) per answer, as runs.csv)."""
import csv, sys, time
from dataclasses import replace
import numpy as np
from parlance.learner.experiments.specs import get_experiment
from parlance.learner.experiments.runner import curve_run
from parlance.speech.source import simulation_source

out, name, label = sys.argv[1:4]
runs = range(int(sys.argv[4]) if len(sys.argv) > 4 else 20)
if len(sys.argv) > 5:  # FIRST LAST: these runs, in this order (LAST < FIRST: descending)
    a, b = int(sys.argv[4]), int(sys.argv[5])
    runs = range(a, b + 1) if a <= b else range(a, b - 1, -1)
src = simulation_source(None, replay=False, progress=False)
cfg = next(c for c in get_experiment(name).curves if c.label == label).config
variants = {"old": cfg, "new": replace(cfg, learner=replace(cfg.learner, discriminative_focus=True))}
slug = f"{name}-{label.replace(',', '').replace(' ', '-').lower()}" + (f"-{sys.argv[4]}-{sys.argv[5]}" if len(sys.argv) > 5 else "")
rows, traces = [], []


def first(q, level):
    hit = np.flatnonzero(q > level)
    return int(hit[0]) + 1 if len(hit) else ""


def write():
    with open(f"{out}/{slug}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0])); w.writeheader(); w.writerows(rows)
    with open(f"{out}/{slug}-q.csv", "w", newline="") as f:
        w = csv.writer(f); w.writerow(["curve", "run", "variant"] + [f"q{i + 1}" for i in range(len(traces[0]) - 3)])
        w.writerows(traces)


for r in runs:
    for v in (("old", "new") if r % 2 == 0 else ("new", "old")):
        t = time.process_time()
        res = curve_run(variants[v], src, 0, r, key=cfg)
        cpu = time.process_time() - t
        q = res.q_true
        after = slice(10, None)
        wrong = (res.top_goal != res.goal) & (res.q_top >= 0.9)
        right = (res.top_goal == res.goal) & (res.q_top >= 0.9)
        conf = res.q_top[after] >= 0.9
        flip = bool(right[after].any() and wrong[after][np.argmax(right[after]):].any())
        rows.append(dict(curve=label, run=r, variant=v, cpu=round(cpu, 3), to_05=first(q, 0.5), to_09=first(q, 0.9),
                         q100=f"{q[min(99, len(q) - 1)]:.6g}", q_end=f"{q[-1]:.6g}", q_mean=f"{q.mean():.6g}",
                         confident_steps=int(conf.sum()), confident_right=int((right[after]).sum()),
                         confidently_wrong=int(wrong[after].any()), flip=int(flip)))
        traces.append([label, r, v] + [f"{x:.4g}" for x in q])
        print(rows[-1], flush=True)
    write()
