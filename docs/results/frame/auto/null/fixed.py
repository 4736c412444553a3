"""The null prior of the frame-inferred learner, compared on fixed data: each run's steps are
made once by a learner (its own null prior), and at every step the belief under each null
prior in PRIORS is computed from that learner's scores (nothing else is refitted).

    python docs/results/frame/auto/null/fixed.py identical feedback 200 200 > identical-feedback.jsonl   # and guidance
    python docs/results/frame/auto/null/fixed.py closed feedback 100 100 > closed-feedback.jsonl         # and guidance
    python docs/results/frame/auto/null/summary.py                                                       # the table

Why it is exact: the null prior enters only the last line of
:meth:`learner.frame_posterior.FramePosterior.log_scores` (log(1 - p) on every "mean something"
score, log p on every "mean nothing" one); each frame's own scores, fixed share's weights (over
the "mean something" versions only) and the prequential terms do not see it. So on a fixed
history q under a prior p follows from the scores at the learner's own prior p0 by adding
log((1 - p) / (1 - p0)) and log(p / p0). Checked at every step: at p = p0 the formula gives the
learner's own q(task) and q(frame) (to 1e-9).

``identical``: run r is run r of `parlance simulate --frame auto --teacher-frame TEACHER
--synthetic 0 --runs RUNS --iterations N --seed 0` (SyntheticSource(separation=0), so its first
20 runs are the 20 x 200 of docs/results/frame/auto/identical-*.csv). ``closed``: run r is the
frame inferred's run r of `parlance experiment frame --seed 0` (curve_run: its start, goal,
words and the default's random stream whatever the prior; the simulation set, fresh takes). The
learner is LearnerConfig(frame="auto", null_prior=P0), P0 = ``--null-prior`` (default ½: the steps
of docs/results/frame/auto; another P0 gives that prior's closed loop on the same stream).

One JSON line a run; per prior p: ``max_top`` the highest q of any task, ``max_f`` per frame the
highest q(frame), ``claims`` the first answer where some frame passed 0.9 (None if never);
closed: ``first_goal`` the first answer with q(xi*) > 0.9, ``first_frame`` the first with
q(true frame) >= 0.99, ``wrong_after10`` the answers after 10 where a wrong task has q >= 0.9,
``q_goal_end``. Per run also ``crit_frame`` and ``crit_task``: the highest, over the answers, of
the null prior's log odds log(p / (1 - p)) below which some frame (task) has q > 0.9 (so a prior
p claims a frame in the run iff log(p / (1 - p)) < crit_frame; "-inf": at no prior).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

PRIORS = (0.5, 0.8, 0.9, 0.95, 0.97, 0.98, 0.99)


def rescored(frames, p0: float, p: float) -> tuple[np.ndarray, dict[str, float]]:
    """q(task) and q(frame) under null prior ``p`` from the scores made at ``p0``."""
    scores = frames.log_scores()
    da, db = np.log1p(-p) - np.log1p(-p0), np.log(p) - np.log(p0)
    shifted = {f: (a + da, b + db) for f, (a, b) in scores.items()}
    top = max(max(a.max(), b.max()) for a, b in shifted.values())
    mass = {f: (np.exp(a - top), np.exp(b - top)) for f, (a, b) in shifted.items()}
    total = sum(a.sum() + b.sum() for a, b in mass.values())
    q = sum(a + b for a, b in mass.values()) / total
    return q, {f: float((a.sum() + b.sum()) / total) for f, (a, b) in mass.items()}


def critical(frames, p0: float) -> tuple[float, float]:
    """The null prior's log odds log(p / (1 - p)) below which some frame, and some task, has
    q > 0.9 at this step (-inf: at no prior). With A the "mean something" mass and N the "mean
    nothing" mass (priors removed), q(x) = ((1 - p) A_x + p N_x) / ((1 - p) A + p N) > 0.9 iff
    (1 - p) (A_x - 0.9 A) > p (0.9 N - N_x)."""
    scores = frames.log_scores()
    a = {f: s - np.log1p(-p0) for f, (s, _) in scores.items()}
    b = {f: s - np.log(p0) for f, (_, s) in scores.items()}
    top = max(max(x.max(), y.max()) for x, y in zip(a.values(), b.values()))
    A = {f: np.exp(v - top) for f, v in a.items()}
    N = {f: np.exp(v - top) for f, v in b.items()}
    A_all, N_all = sum(v.sum() for v in A.values()), sum(v.sum() for v in N.values())

    def odds(ax, nx):
        num, den = ax - 0.9 * A_all, 0.9 * N_all - nx
        if num <= 0:
            return -np.inf
        return np.inf if den <= 0 else float(np.log(num) - np.log(den))

    frame = max(odds(A[f].sum(), N[f].sum()) for f in A)
    Ak, Nk = sum(A.values()), sum(N.values())
    k = int(np.argmax(Ak))
    return frame, odds(Ak[k], Nk[k])


def one_run(mode: str, teacher: str, r: int, runs: int, n: int, p0: float, priors) -> dict:
    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, run

    learner_config = LearnerConfig(frame="auto", null_prior=p0)
    per = {p: {"q_top": [], "top": [], "frames": []} for p in priors}
    crit = {"frame": -np.inf, "task": -np.inf}

    def each(learner, step):
        if learner.frames.n_learnt == 0:  # no signal yet: the null has nothing to be null about
            q, qf = learner.frames.posterior(), learner.frames.frame_probabilities()
            out = {p: (q, qf) for p in priors}
        else:
            out = {p: rescored(learner.frames, p0, p) for p in priors}
            for name, value in zip(("frame", "task"), critical(learner.frames, p0)):
                crit[name] = max(crit[name], value)
            q, qf = out[p0] if p0 in out else rescored(learner.frames, p0, p0)
            assert np.allclose(q, learner.frames.posterior(), atol=1e-9, rtol=0)
            assert all(abs(qf[f] - v) < 1e-9 for f, v in learner.frames.frame_probabilities().items())
        for p, (q, qf) in out.items():
            per[p]["q_top"].append(float(q.max()))
            per[p]["top"].append(int(q.argmax()))
            per[p]["frames"].append(qf)
            per[p].setdefault("q", []).append(q)

    if mode == "identical":
        from parlance.learner.teacher import SyntheticSource

        config = RunConfig(learner_config, iterations=n, teacher_frame=teacher)
        res = run(config, SyntheticSource(separation=0.0),
                  np.random.default_rng(np.random.SeedSequence(0).spawn(runs)[r]), each_step=each)
    else:
        from parlance.learner.experiments.runner import curve_run
        from parlance.learner.experiments.specs import _cfg

        res = curve_run(_cfg(n, frame="auto", teacher_frame=teacher, null_prior=p0), SOURCE[0], 0, r,
                        key=_cfg(n, frame="auto", teacher_frame=teacher), each_step=each)
    row = {"run": r, "goal": res.goal, "p0": p0,
           "crit_frame": crit["frame"] if np.isfinite(crit["frame"]) else str(crit["frame"]),
           "crit_task": crit["task"] if np.isfinite(crit["task"]) else str(crit["task"])}
    for p in priors:
        d = per[p]
        frames = {f: np.array([x[f] for x in d["frames"]]) for f in d["frames"][0]}
        claim = np.max([v for v in frames.values()], axis=0) > 0.9
        out = {"max_top": round(max(d["q_top"]), 6),
               "max_f": {f: round(float(v.max()), 6) for f, v in frames.items()},
               "claims": int(claim.argmax()) + 1 if claim.any() else None}
        if mode == "closed":
            qg = np.array([q[res.goal] for q in d["q"]])
            qtrue = frames[teacher]
            wrong = (np.array(d["q_top"]) >= 0.9) & (np.array(d["top"]) != res.goal)
            out.update(first_goal=int((qg > 0.9).argmax()) + 1 if (qg > 0.9).any() else None,
                       first_frame=int((qtrue >= 0.99).argmax()) + 1 if (qtrue >= 0.99).any() else None,
                       wrong_after10=int(wrong[10:].sum()), q_goal_end=round(float(qg[-1]), 6))
        row[str(p)] = out
    if mode == "closed":  # the learner's own q(xi*), against runs.csv (summary.py)
        row["q_goal_own"] = [float(f"{v:.4g}") for v in res.q_true]
    return row


SOURCE: list = []

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=("identical", "closed"))
    ap.add_argument("teacher")
    ap.add_argument("runs", type=int)
    ap.add_argument("iterations", type=int)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--null-prior", type=float, default=0.5)
    args = ap.parse_args()
    if args.mode == "closed":
        from parlance.speech.source import simulation_source

        SOURCE.append(simulation_source(None, replay=False, progress=False))
    priors = sorted(set(PRIORS) | {args.null_prior})
    for r in range(args.first, args.runs):
        print(json.dumps(one_run(args.mode, args.teacher, r, args.runs, args.iterations,
                                 args.null_prior, priors), separators=(",", ":")), flush=True)
