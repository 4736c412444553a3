"""Per rate, over the runs of each JSON-lines file of fixed.py (paired with the first rate)."""
import json, sys, numpy as np
for f in sys.argv[1:]:
    rows = [json.loads(l) for l in open(f)]
    rates = [k for k in rows[0] if k not in ("run", "goal")]
    print(f, len(rows), "runs")
    follows = {g: sum(r[g]["frame_end"].get("guidance", 0) > 0.5 for r in rows) for g in rates}
    for g in rates:
        firsts = [r[g]["first"] if r[g]["first"] is not None else 10**4 for r in rows]
        base = [r[rates[0]]["first"] if r[rates[0]]["first"] is not None else 10**4 for r in rows]
        wrong = sum(r[g]["wrong_after10"] for r in rows)
        endw = sum(r[g]["end_wrong"] for r in rows)
        fe = np.mean([max(r[g]["frame_end"].values()) for r in rows])
        print(f"  rate {g}: median first {np.median(firsts)}, paired median diff {np.median(np.array(firsts)-np.array(base))}, max diff {max(np.array(firsts)-np.array(base))}, wrong steps after 10 {wrong}, end wrong {endw}, mean top q(frame) end {fe:.3f}, q_end {np.mean([r[g]['q_end'] for r in rows]):.3f}, q(guidance) > 0.5 at the end {follows[g]}")
