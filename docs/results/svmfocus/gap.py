"""Per step: full EM's scores vs the kept models' estimate (last refresh's fits + window evidence)."""
import sys, time, numpy as np
from dataclasses import replace
from parlance.learner.experiments.specs import get_experiment
from parlance.learner.experiments.runner import curve_run
from parlance.speech.source import simulation_source
from parlance.learner.posterior import batch, refresh
from parlance.learner.engines import discriminative
src = simulation_source(None, replay=False, progress=False)
exp = get_experiment(sys.argv[1]); label = sys.argv[2]; runs = [int(x) for x in sys.argv[3].split(",")]
cfg = [c for c in exp.curves if c.label == label][0].config
orig = batch.PluginEM._discriminative
state = {}
rows = []
def wrap(self, X, log_z, weights, log_other):
    out = orig(self, X, log_z, weights, log_other)
    n = len(X); model = self.new_model()
    if n >= refresh.FOCUS_FROM and refresh.refresh_point(n) == n:
        _, _, _, kept = discriminative.em_scores(model, X, self.fixed, log_z, weights.copy(), em=self.em,
                                                 tol=self.tol, max_iter=self.max_iter, keep=True)
        state["r"] = (n, out.scores.copy(), kept, log_z.shape[0])
    elif "r" in state and n > state["r"][0] and state["r"][3] == log_z.shape[0]:
        r, sr, kept, _ = state["r"]
        added, _ = kept.window_scores(X[r:], log_z[:, :, r:])
        est = sr + added
        tot = log_other + out.scores; best = tot[np.isfinite(tot)].max()
        dist = best - tot; dist_r = (log_other + sr); dist_r = dist_r[np.isfinite(dist_r)].max() - dist_r
        gap = out.scores - est   # > 0: full EM better than the estimate
        ok = np.isfinite(gap)
        rows.append((state["run"], n, n - r, dist[ok], gap[ok], dist_r[ok]))
    return out
batch.PluginEM._discriminative = wrap
for r in runs:
    state.clear(); state["run"] = r
    curve_run(cfg, src, 0, r)
import pickle; pickle.dump(rows, open(sys.argv[4], "wb"))
allgap = np.concatenate([g for *_, g, _ in rows]); alld = np.concatenate([d for _, _, _, d, _, _ in rows])
for lim in (5, 10, 15, 30):
    sel = alld < lim
    print(f"classes within {lim} of best (full EM): gap full-est max {allgap[sel].max():.2f} q99 {np.quantile(allgap[sel], .99):.2f} min {allgap[sel].min():.2f}")
# the worst case: a class within 10 of best whose estimate was far
est_d = np.concatenate([d + g for _, _, _, d, g, _ in rows])
print("classes within 10 of best by full EM: their estimate's distance max", (est_d[alld < 10]).max())
