"""Predicted wall of `experiment all --runs R` on W idle workers from a timing-runs.csv measured
with fewer runs (each curve's measured runs cycled to R): list scheduling, each free worker taking
the next task, in run_experiments' order, and, for comparison, experiment by experiment as at
e10f356 (each experiment's tasks longest first by e10f356's cost guess, waiting for its last)."""
import csv, sys, heapq, collections
from parlance.learner.experiments.specs import EXPERIMENTS, NAMES
from parlance.learner.experiments import runner

path, R, W = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
measured = collections.defaultdict(dict)
for row in csv.DictReader(open(path)):
    measured[row["experiment"], row["curve"]][int(row["run"])] = float(row["cpu_s"])
names = ("fig4", "table1", *NAMES[2:])
todo = []
for k, name in enumerate(names):   # the tasks each experiment computes (the others are reused)
    for t in runner.tasks_of(EXPERIMENTS[name], R, 0):
        s = 0.0
        for c in t.curves:
            runs = measured.get((name, c))
            if runs:
                keys = sorted(runs)
                s += runs[keys[t.r % len(keys)]]
        if s > 0:
            todo.append((k, t, s))
def old_cost(t):
    weight = {"gaussian": 1.0, "svm": 6.0, "logreg": 2.0}
    return sum(weight[c.learner.classifier] * (1 + 2 * (c.learner.frame == "guidance")) * c.iterations ** 1.5 for c in t.configs)
def schedule(tasks):
    free = [0.0] * W; end = 0.0
    for _, _, s in tasks:
        t = heapq.heappop(free) + s; end = max(end, t); heapq.heappush(free, t)
    return end
total = sum(s for _, _, s in todo)
pool = sorted(todo, key=lambda x: (0, -x[1].cost) if x[1].cost >= runner.LONG_RUN else (1 + x[0], -x[1].cost))
print(f"{len(todo)} tasks, {total:.0f} CPU s, CPU / {W} = {total / W:.0f} s")
print(f"one pool, run_experiments' order: {schedule(pool):.0f} s")
print(f"one pool, cost order only: {schedule(sorted(todo, key=lambda x: -x[1].cost)):.0f} s")
seq = sum(schedule(sorted([x for x in todo if x[0] == k], key=lambda x: -old_cost(x[1]))) for k in range(len(names)))
print(f"experiment by experiment (e10f356): {seq:.0f} s, before the parent's writing between experiments")
