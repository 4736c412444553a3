"""Would the signals alone tell when the groups start fits (one word a meaning) and when not?

The bisection of batch's groups start splits the signals along their principal direction; the
share of the scatter along it that the split explains is 1 for two tight words and about 2/pi for
one blob. 60 draws a case: 2k words of the simulation set (k a meaning), 100 signals, half a
meaning. Prints the share's 0, 5, 25, 50, 75, 95, 100th percentiles for k = 1, 3, 6.

    OMP_NUM_THREADS=1 python docs/results/calibration/restart/gate/gate_stat.py > docs/results/calibration/restart/gate/gate_stat.txt
"""

import numpy as np
from parlance.speech.source import simulation_source
src = simulation_source(None, progress=False)
words = sorted(src.words)
rng = np.random.default_rng(0)
def ratio(X):
    mean = X.mean(0); C = (X-mean).T @ (X-mean)
    d = np.linalg.eigh(C)[1][:, -1]; p = (X-mean) @ d
    s = p > 0; n1, n2 = s.sum(), (~s).sum()
    between = n1*n2/len(p) * (p[s].mean()-p[~s].mean())**2
    return between / (p @ p)
for k in (1, 3, 6):
    out = []
    for t in range(60):
        w = rng.choice(len(words), 2*k, replace=False)
        X = np.array([src.draw(words[w[rng.integers(k) + k*(i % 2)]], rng) for i in range(100)])
        out.append(ratio(X))
    out = np.array(out)
    print(k, np.percentile(out, [0, 5, 25, 50, 75, 95, 100]).round(3))
