"""The teacher's reliability under stop 32's defaults: the loop's own answer after answer 150.

    OMP_NUM_THREADS=1 nice -n 5 python docs/results/reliability/histories.py record /tmp/relrep2/h --seed 0 --runs 100
    python docs/results/calibration/gate/reliability.py /tmp/relrep2/h

histories.py records, per run of `parlance simulate --mistakes M --iterations 150 --seed 0` (the
default learner, now with the restart and the gate), the robot's believed error rate after the
last answer as the loop asked it (1 - ``reliability().agreement``). Per rate: the share of runs
within 0.05 of that run's own share of mistakes (issue 20: >= 0.9), with a bootstrap 5-95 %
interval over runs, and the median error.
"""

from __future__ import annotations

import glob
import sys

import numpy as np


def main(directory: str) -> int:
    rng = np.random.default_rng(1218)
    rows = {}
    for path in sorted(glob.glob(f"{directory}/*.npz")):
        with np.load(path) as run:
            rows.setdefault(float(run["rate"]), []).append(
                (1.0 - float(run["agreement"])) - float(run["mistakes"].mean()))
    for rate, errors in sorted(rows.items()):
        errors = np.array(errors)
        within = (np.abs(errors) <= 0.05).astype(float)
        boots = within[rng.integers(len(within), size=(2000, len(within)))].mean(axis=1)
        print(f"mistakes {rate:.1f}: {len(within)} runs, within 0.05: {within.mean():.2f} "
              f"[{np.quantile(boots, 0.05):.2f}, {np.quantile(boots, 0.95):.2f}], "
              f"believed - actual: median {np.median(errors):+.3f}, worst {errors[np.argmax(np.abs(errors))]:+.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1]))
