"""At a closed-loop run's flip: the taught task's and the top task's scores, and what EM reaches
for each from its own start and from the signals' groups, both to convergence.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python docs/results/calibration/restart/at_flip.py \\
        restart-words6 10:204 11:135 16:135 17:91

Arguments: a targets_run.py case, then RUN:ANSWER pairs (the answer of the run's first flip, from
targets/CASE-steps.csv). The run is run again (seed 1218, its own SeedSequence) and stopped there.
Evidences are log L + the known signals' part (the scale of the belief).
"""

import csv
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import targets_run  # noqa: E402


class Stop(Exception):
    pass


def main(argv: list[str]) -> int:
    from threadpoolctl import threadpool_limits

    from parlance.learner.engines import gaussian_few
    from parlance.learner.simulation import run
    from parlance.speech.source import simulation_source

    case, stops = argv[0], dict(tuple(map(int, a.split(":"))) for a in argv[1:])
    config = targets_run.config_of(targets_run.CASES[case])
    source = simulation_source(None, progress=False)
    seeds = np.random.SeedSequence(1218).spawn(max(stops) + 1)
    with open(HERE / "targets" / f"{case}-runs.csv") as f:
        goals = {int(r["run"]): int(r["goal"]) for r in csv.DictReader(f)}
    for r, answer in stops.items():
        def each_step(learner, step):
            if learner.n_steps != answer:
                return
            tp, q, goal = learner.posterior_, learner.posterior(), goals[r]
            top = int(q.argmax())
            rows = [tp.class_of[goal], tp.class_of[top]]
            em, plugin = tp._scores()[3], tp._plugin
            log_z, other = tp._classes.log_z.view[rows], tp._classes.log_other[rows]
            data = plugin._data(tp.signals, tp._origin, tp.n_learnt)
            shared = gaussian_few.prepare(data)
            _, own = plugin._converged(data, log_z, "unambiguous", None, 1e-6, 300)
            start = gaussian_few.mapped(gaussian_few.groups(data, len(tp.frame.meanings), 1e-3, 0, shared), log_z)
            _, grouped = plugin._converged(data, log_z, "z", (start, np.full(2, np.inf)), 1e-6, 300, shared)
            show = lambda e: f"{e[0] + other[0]:.1f} / {e[1] + other[1]:.1f}"
            print(f"{case} run {r} answer {answer}: q(goal) {q[goal]:.3f}, top task {top} q {q[top]:.3f}; "
                  f"taught / top: score {show(em.scores[rows])} | converged from its start {show(own)}, "
                  f"from the groups {show(grouped)}", flush=True)
            raise Stop

        try:
            with threadpool_limits(1):
                run(config, source, np.random.default_rng(seeds[r]), each_step=each_step)
        except Stop:
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
