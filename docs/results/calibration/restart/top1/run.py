"""``--em-restart`` with only the most likely class restarted (batch.SCORE_RESTART_TOP = 1), the
same runs as targets_run.py's restart cases (a report: 100 runs a case).

    OMP_NUM_THREADS=1 python docs/results/calibration/restart/top1/run.py restart-mistakes20 restart-words3 \\
        --runs 100 --out /tmp/top1
    python docs/results/calibration/targets.py --raw /tmp/top1 --out /tmp/top1/csv
    RESTART_DIR=/tmp/top1/csv python docs/results/calibration/restart/paired.py mistakes20 words3
"""

import pathlib
import runpy
import sys

from parlance.learner.posterior import batch

batch.SCORE_RESTART_TOP = 1   # read at each step by PluginEM._restarted
sys.argv = ["targets_run.py", *sys.argv[1:]]
runpy.run_path(str(pathlib.Path(__file__).resolve().parents[2] / "targets_run.py"), run_name="__main__")
