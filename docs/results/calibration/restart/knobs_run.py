"""targets_run.py with batch.py's restart knobs set: ``KNOB=VALUE ... --`` then targets_run.py's own
arguments (the same runs as its restart cases; a knob is read at each step by PluginEM._restarted).

    OMP_NUM_THREADS=1 python docs/results/calibration/restart/knobs_run.py SCORE_GROUPS_GATE=0.04 -- \\
        restart-mistakes20 --runs 200 --out /tmp/gate04
"""

import ast
import pathlib
import runpy
import sys

from parlance.learner.posterior import batch

split = sys.argv.index("--")
for knob in sys.argv[1:split]:
    name, value = knob.split("=", 1)
    if not hasattr(batch, name):
        raise SystemExit(f"no knob {name} in learner/posterior/batch.py")
    setattr(batch, name, ast.literal_eval(value))
sys.argv = ["targets_run.py", *sys.argv[split + 1:]]
runpy.run_path(str(pathlib.Path(__file__).resolve().parents[1] / "targets_run.py"), run_name="__main__")
