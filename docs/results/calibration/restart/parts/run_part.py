"""targets_run.py with one part of ``--em-restart`` switched off (learner/posterior/batch.py):

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 nice -n 10 python \\
        docs/results/calibration/restart/parts/run_part.py SCORE_GROUPS /tmp/parts/resume \\
        restart-words3 restart-mistakes20 --runs 50 --seed 1218
    python docs/results/calibration/targets.py --raw /tmp/parts/resume --out docs/results/calibration/restart/parts/resume

SCORE_GROUPS off: EM only goes on from where it stopped ("resume"); SCORE_RESUME off: EM only
from the signals' groups, 50 iterations ("groups").
"""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

from parlance.learner.posterior import batch  # noqa: E402

import targets_run  # noqa: E402

if __name__ == "__main__":
    knob, out = sys.argv[1], sys.argv[2]
    if knob not in ("SCORE_GROUPS", "SCORE_RESUME"):
        raise SystemExit("the part to switch off: SCORE_GROUPS or SCORE_RESUME")
    setattr(batch, knob, False)
    sys.argv = ["targets_run.py", *sys.argv[3:], "--out", out]
    sys.exit(targets_run.main())
