"""Paired summary of pair.py's CSVs: CPU and figures, old vs discriminative_focus, run by run."""
import csv, glob, sys
import numpy as np

out = []
for path in sorted(glob.glob(f"{sys.argv[1]}/*.csv")):
    if path.endswith("-q.csv"):
        continue
    rows = list(csv.DictReader(open(path)))
    by = {v: {int(r["run"]): r for r in rows if r["variant"] == v} for v in ("old", "new")}
    runs = sorted(set(by["old"]) & set(by["new"]))
    if not runs:
        continue
    g = lambda v, k: np.array([float(by[v][r][k]) if by[v][r][k] != "" else np.nan for r in runs])
    cpu_o, cpu_n = g("old", "cpu"), g("new", "cpu")
    t9o, t9n = g("old", "to_09"), g("new", "to_09")
    d9 = t9n - t9o
    q100o, q100n, qeo, qen = g("old", "q100"), g("new", "q100"), g("old", "q_end"), g("new", "q_end")
    cs = lambda v: int(g(v, "confident_steps").sum()); cr = lambda v: int(g(v, "confident_right").sum())
    traces = {}
    qpath = path[:-4] + "-q.csv"
    import os
    for row in (csv.reader(open(qpath)) if os.path.exists(qpath) else []):
        if row[0] == "curve":
            continue
        traces[(row[2], int(row[1]))] = np.array(row[3:], float)
    dq = np.array([np.abs(traces["new", r] - traces["old", r]).max() for r in runs
                   if ("new", r) in traces and ("old", r) in traces] or [np.nan])
    label = rows[0]["curve"]
    out.append(f"### {path.split('/')[-1][:-4]} ({label}), {len(runs)} paired runs\n")
    out.append(f"- CPU s: old {cpu_o.sum():.0f}, new {cpu_n.sum():.0f} (saved {cpu_o.sum() - cpu_n.sum():.0f}, x{cpu_n.sum() / cpu_o.sum():.2f}); per-run ratio median x{np.median(cpu_n / cpu_o):.2f} [{(cpu_n / cpu_o).min():.2f}, {(cpu_n / cpu_o).max():.2f}]")
    med = lambda a: np.nanmedian(a) if np.isfinite(a).any() else np.nan
    out.append(f"- answers to q(goal) > 0.9: median old {med(t9o):g} ({np.isfinite(t9o).sum()}/{len(runs)}), new {med(t9n):g} ({np.isfinite(t9n).sum()}/{len(runs)}); paired new - old: {int((d9 == 0).sum())} equal, "
               f"{int((d9 < 0).sum())} earlier, {int((d9 > 0).sum())} later, {int((np.isnan(d9) & ~(np.isnan(t9o) & np.isnan(t9n))).sum())} reached by one only; differences {sorted(int(x) for x in d9[np.isfinite(d9) & (d9 != 0)])}")
    out.append(f"- q(goal) at 100: mean old {q100o.mean():.4f}, new {q100n.mean():.4f}; paired |diff| max {np.abs(q100n - q100o).max():.2g}, runs identical at 100: {int((q100n == q100o).sum())}/{len(runs)}")
    out.append(f"- q(goal) at the end: mean old {qeo.mean():.4f}, new {qen.mean():.4f}; paired |diff| max {np.abs(qen - qeo).max():.2g}")
    out.append(f"- per run, largest |q_new - q_old| over the answers: median {np.median(dq):.2g}, max {dq.max():.2g}; runs whose trace (4 digits) is identical: {int((dq == 0).sum())}/{np.isfinite(dq).sum()} with traces")
    out.append(f"- after answer 10: confident steps old {cs('old')} (precision {cr('old') / max(cs('old'), 1):.4f}), new {cs('new')} ({cr('new') / max(cs('new'), 1):.4f}); confidently wrong old {int(g('old', 'confidently_wrong').sum())}, new {int(g('new', 'confidently_wrong').sum())}; flips old {int(g('old', 'flip').sum())}, new {int(g('new', 'flip').sum())}\n")
print("\n".join(out))
