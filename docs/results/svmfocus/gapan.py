"""Reads gap.py's pickle: for the classes near the best by full EM, how far the kept models' estimate put them;
for a focus (and the same at the refresh) the share of class-steps excluded, the nearest excluded class, and
the belief's total variation against full EM at each step (the scores alone, no closed loop)."""
import pickle, sys, numpy as np
rows = pickle.load(open(sys.argv[1], "rb"))
D, E, W, N = [], [], [], []
for run, n, w, dist, gap, dist_r in rows:
    e = dist + gap; e = e - e.min()
    D.append(dist); E.append(e); W.append(np.full(len(dist), w)); N.append(np.full(len(dist), n))
D, E, W, N = map(np.concatenate, (D, E, W, N))
for lim in (2, 5, 10, 15):
    sel = D < lim
    print(f"full-EM within {lim}: estimate distance max {E[sel].max():.1f} q99 {np.quantile(E[sel], .99):.1f}  (of {sel.sum()})")
for foc in (10, 15, 20, 30):
    out = E > foc
    print(f"focus {foc}: share of class-steps excluded {out.mean():.2f}; the excluded's full-EM distance min {D[out].min() if out.any() else np.nan:.1f}")
R = np.concatenate([dr for *_, dr in rows])
print("full-EM within 10: their distance at the refresh max", R[D < 10].max().round(1), "within 5:", R[D < 5].max().round(1))
for foc, wide in ((15, 15), (20, 20), (20, 30), (15, 30), (20, 40)):
    out = (E > foc) & (R > wide)
    print(f"focus {foc} wide {wide}: excluded {out.mean():.2f}; nearest excluded (full EM) {D[out].min() if out.any() else np.nan:.1f}")
from scipy.special import softmax
for foc, wide in ((10, 10), (15, 15), (20, 20), (30, 30)):
    tvs = []
    for run, n, w, dist, gap, dist_r in rows:
        e = dist + gap; e = e - e.min()
        out = (e > foc) & (dist_r > wide)
        qf = softmax(-dist); qa = softmax(np.where(out, -(dist + gap), -dist))
        tvs.append(0.5 * np.abs(qf - qa).sum())
    tvs = np.array(tvs)
    print(f"focus {foc} wide {wide}: belief TV vs full EM max {tvs.max():.2e} median {np.median(tvs):.1e}")
