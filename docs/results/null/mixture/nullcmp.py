"""Compare the null models on the runner's runs of one curve. usage: EXP 'CURVE' ITER RUNS MODEL [same-word|noise] [takes]"""
import os, sys, json, numpy as np
os.environ["OMP_NUM_THREADS"] = "1"
sys.path.insert(0, os.getcwd())
from dataclasses import replace
from threadpoolctl import threadpool_limits
import learner.posterior as post
from learner.experiments.specs import EXPERIMENTS
from learner.experiments.runner import config_key, run_rng, run_words, shared_rng
from learner.simulation import first_above, run
from speech.source import DatabaseSource
exp, label, iters, runs, model = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
mode = sys.argv[6] if len(sys.argv) > 6 else ""
post.NULL_MODEL = model
curves = {c.label: c.config for c in EXPERIMENTS[exp].curves}
shipped = curves[label]
config = replace(shipped, iterations=iters)
source = DatabaseSource.from_dir(os.environ.get("DB"), replay=True)
if mode == "noise":
    from learner.teacher import SyntheticSource
    source = SyntheticSource(separation=0.0)
out = []
for r in range(runs):
    start, goal = (int(v) for v in shared_rng(0, r).integers(624, size=2))
    words = run_words(shipped, source, 0, r)
    if mode == "same-word":
        words = {m: words["correct"] for m in words}
    with threadpool_limits(1):
        res = run(config, source, run_rng(0, config_key(shipped), r), start=start, goal=goal, words=words)
    hit = first_above(res.q_true, 0.9)
    wrong = [t for t in range(10, len(res.q_true)) if (mode in ("same-word", "noise") or res.top_goal[t] != goal) and res.q_top[t] > 0.9]
    out.append({"run": r, "to": int(hit) if np.isfinite(hit) else None, "q_end": float(res.q_true[-1]),
                "wrong": len(wrong), "max_top_after10": float(np.max(res.q_top[10:]))})
    print(r, out[-1], flush=True)
to = [o["to"] if o["to"] is not None else np.inf for o in out]
print(f"SUMMARY {exp} | {label} | {model} {mode}: median to 0.9 {np.median(to)} reached {sum(np.isfinite(to))}/{runs} "
      f"mean q_end {np.mean([o['q_end'] for o in out]):.3f} runs wrong {sum(o['wrong']>0 for o in out)} "
      f"max top {max(o['max_top_after10'] for o in out):.3f}", flush=True)
json.dump(out, open(f"/tmp/lead/nc-{exp}-{model}-{mode or 'plain'}-{label.replace(' ','_').replace(',','').replace('%','')}.json", "w"))
