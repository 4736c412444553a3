"""Learner variants tried against issue 11's two missed targets (README.md here).

Run in a clone of the commit with knobs.patch applied; the knobs are environment variables read
where the learner uses them, so a variant keeps every run's configuration, and so its seeds:
run r of a variant is taught from the same start and goal, with the same words, moves and
takes as run r of the committed figure, until their beliefs differ.

    PCW=30   the classes still moving after EM's 5 iterations and within 30 nats of the best
             run on to convergence (PCM: at most 50 more iterations)
    PA=0.05  the teacher's assumed error rate alpha (default 0.1)
    PF, PS   the prior's floor (x the centred spread; 0.1) and the BIC penalty's scale (1)
    DB=DIR   a speech database instead of the shipped one

    python variants.py closed CASE FIRST N TAG OUT.jsonl   # closed loop, the knobs as set
    python variants.py replay CASE FIRST N OUT.jsonl       # the current learner's runs (closed), rescored with PCW=30 (replay)
    python variants.py mixture FIRST N OUT.jsonl           # K Gaussians per meaning on Table I's histories
    python variants.py clusters FIRST N OUT.jsonl          # a word-cluster model on Table I's histories
    python variants.py trajectory CASE R AT                # EM's scores at answer AT of run R, uncapped
    python variants.py table runs.jsonl                    # the summary table (README.md)

CASE is a case of scripts/sample_spread.py (fig7-full-em-20, table1-gaussian-6). Each row: the
answers to q(ξ*) > 0.9 (inf: never), q(ξ*) at 100 and at the end, and the highest q of a task
other than the taught one after answer 10 (above 0.9: confidently wrong at some step).
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

CASES = {"fig7-full-em-20": ("fig7", "full EM, 20% mistakes"),
         "table1-gaussian-6": ("table1", "Gaussian, 6 words")}


def _curve(case: str):
    from learner.experiments.specs import get_experiment

    experiment, label = CASES[case]
    return next(c for c in get_experiment(experiment).curves if c.label == label).config


def _row(r: int, q: np.ndarray, wrong: np.ndarray) -> list:
    from learner.simulation import first_above

    return [r, float(first_above(q, 0.9)), float(q[min(99, len(q) - 1)]), float(q[-1]),
            float(wrong[10:].max())]


def closed(case: str, first: int, n: int, tag: str, out: str) -> None:
    from learner.experiments.runner import curve_run
    from speech.source import DatabaseSource

    config, source = _curve(case), DatabaseSource.from_dir(os.environ.get("DB") or None, replay=True)
    with open(out, "a") as f:
        for r in range(first, first + n):
            res = curve_run(config, source, 0, r)
            wrong = np.where(res.top_goal != res.goal, res.q_top, 0.0)
            f.write(json.dumps([case, tag, "closed", *_row(r, res.q_true, wrong)]) + "\n")
            f.flush()


def _history(config, source, r, each_step=None):
    """Run r taught by the learner as it is (no knob set): its goal, steps and beliefs."""
    from learner.experiments.runner import curve_run

    steps, beliefs = [], []

    def record(learner, step):
        steps.append(step)
        beliefs.append(learner.posterior())
        if each_step is not None:
            each_step(learner)

    for knob in ("PCW", "PA", "PF", "PS"):
        os.environ.pop(knob, None)
    return curve_run(config, source, 0, r, each_step=record).goal, steps, np.array(beliefs)


def _scores(goal: int, beliefs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q(ξ*) per step, and the most likely task's q at the steps where it is a wrong one (else 0)."""
    q, other = beliefs[:, goal], np.delete(beliefs, goal, axis=1).max(axis=1)
    return q, np.where(other > q, other, 0.0)


def replay(case: str, first: int, n: int, out: str) -> None:
    from learner.agent import Learner
    from speech.source import DatabaseSource

    config, source = _curve(case), DatabaseSource.from_dir(None, replay=True)
    with open(out, "a") as f:
        for r in range(first, first + n):
            goal, steps, beliefs = _history(config, source, r)
            f.write(json.dumps([case, "current", "closed", *_row(r, *_scores(goal, beliefs))]) + "\n")
            os.environ["PCW"] = "30"
            learner, rescored = Learner(config.learner), []
            for step in steps:
                learner.observe(*step)
                rescored.append(learner.posterior())
            os.environ.pop("PCW")
            f.write(json.dumps([case, "converge30", "replay", *_row(r, *_scores(goal, np.array(rescored)))]) + "\n")
            f.flush()


def mixture_score(X: np.ndarray, Z: np.ndarray, K: int, kappa: float = 0.01, nu: float = 1.0,
                  iters: int = 60) -> float:
    """Penalised log evidence of K Gaussians per meaning (one covariance shared by all, the
    learner's prior), by EM from a k-means split of each meaning's signals."""
    from scipy.special import logsumexp
    from sklearn.cluster import KMeans

    from learner.models.gaussian import gaussian_prior

    n, D = X.shape
    M = Z.shape[1]
    m0, S0 = gaussian_prior(X)
    logz = np.log(np.maximum(Z, 1e-300))
    R = np.zeros((n, M, K))
    label = Z.argmax(1)
    for j in range(M):
        idx = np.flatnonzero(label == j)
        c = KMeans(K, n_init=3, random_state=0).fit_predict(X[idx]) if len(idx) >= K else np.arange(len(idx)) % K
        R[idx, j, c] = 1.0
    R = R * (Z / Z.sum(1, keepdims=True))[:, :, None] + 1e-3 / (M * K)
    R /= R.sum(axis=(1, 2), keepdims=True)
    prev = -np.inf
    for _ in range(iters):
        Nk = R.sum(0)
        mu = (np.einsum("ijk,id->jkd", R, X) + kappa * m0) / (Nk + kappa)[..., None]
        scatter = (nu * S0 + kappa * M * K * np.outer(m0, m0) + X.T @ X
                   - np.einsum("jk,jkd,jke->de", Nk + kappa, mu, mu))
        cov = scatter / (nu + n)
        pi = (Nk + 1e-9) / (Nk.sum(1, keepdims=True) + K * 1e-9)
        P = np.linalg.inv(cov)
        logdet = np.linalg.slogdet(cov)[1]
        d = X[:, None, None, :] - mu[None]
        ll = (-0.5 * (np.einsum("ijkd,de,ijke->ijk", d, P, d) + logdet + D * np.log(2 * np.pi))
              + np.log(pi)[None] + logz[:, :, None])
        total = logsumexp(ll.reshape(n, -1), axis=1)
        rm = mu - m0
        prior = -0.5 * kappa * np.einsum("jkd,de,jke->", rm, P, rm) - 0.5 * nu * (logdet + np.trace(P @ S0))
        score = total.sum() + prior
        R = np.exp(ll - total[:, None, None])
        if abs(score - prev) < 1e-3:
            break
        prev = score
    return float(score)


def _table1_at_100(first: int, n: int):
    """Table I's 6-word runs taught by the learner as it is: per run, its goal, q(ξ*) at 100
    and the task posterior after answer 100."""
    from learner.agent import Learner
    from speech.source import DatabaseSource

    config, source = _curve("table1-gaussian-6"), DatabaseSource.from_dir(None, replay=True)
    for r in range(first, first + n):
        goal, steps, beliefs = _history(config, source, r)
        learner = Learner(config.learner)
        for step in steps[:100]:
            learner.observe(*step)
        yield r, goal, float(beliefs[99, goal]), learner.posterior_


def mixture(first: int, n: int, out: str) -> None:
    """At answer 100 of Table I's 6-word runs: the taught task's margin over the best of the 20
    classes the learner scores highest, with a Gaussian per meaning and with K per meaning."""
    with open(out, "a") as f:
        for r, goal, q100, tp in _table1_at_100(first, n):
            ll, cls = tp.log_likelihood(), tp.class_of
            taught = int(cls[goal])
            candidates = list(dict.fromkeys([taught] + [int(cls[k]) for k in np.argsort(-ll)]))[:21]
            first_of = {c: int(np.flatnonzero(cls == c)[0]) for c in candidates}
            margins = {"gaussian": ll[goal] - max(ll[first_of[c]] for c in candidates if c != taught)}
            for K in (2, 3, 6):
                score = {}
                for c in candidates:
                    score[c] = mixture_score(tp.signals, tp.hypothesis_z(first_of[c], learnt=True), K)
                margins[f"K={K}"] = score[taught] - max(v for c, v in score.items() if c != taught)
            f.write(json.dumps(["table1-gaussian-6", "mixture", "replay", r, q100,
                                {k: round(float(v), 2) for k, v in margins.items()}]) + "\n")
            f.flush()


def cluster_scores(log_z: np.ndarray, cluster: np.ndarray, K: int, iters: int = 50) -> np.ndarray:
    """Per class (log_z: (classes, M, n)), the log evidence of a word-cluster model: every
    meaning a categorical over K clusters of the signals (uniform Dirichlet, MAP by EM from z).
    The clusters are the same for every hypothesis, so a labelling cannot reshape them."""
    from scipy.special import logsumexp

    onehot = np.eye(K)[cluster]
    z = np.exp(log_z)
    W = np.nan_to_num(z / z.sum(1, keepdims=True), nan=1.0 / log_z.shape[1])
    prev = None
    for _ in range(iters):
        counts = W @ onehot + 1.0
        a = log_z + np.log(counts / counts.sum(2, keepdims=True))[:, :, cluster]
        total = logsumexp(a, axis=1)
        score = total.sum(1)
        W = np.exp(a - total[:, None, :])
        if prev is not None and np.abs(score - prev).max() < 1e-4:
            break
        prev = score
    return score


def clusters(first: int, n: int, out: str) -> None:
    """At answer 100 of Table I's 6-word runs: the taught task's margin over the best other
    class, with the learner's Gaussian and with the word-cluster model (k-means on the
    standardised signals, K = 8, 12, 16, 24), and q(ξ*) under the cluster model alone."""
    from sklearn.cluster import KMeans

    with open(out, "a") as f:
        for r, goal, q100, tp in _table1_at_100(first, n):
            ll, cls = tp.log_likelihood(), tp.class_of
            taught = int(cls[goal])
            per_class = np.array([ll[np.flatnonzero(cls == c)[0]] for c in range(tp.n_classes)])
            margins = {"gaussian": per_class[taught] - np.delete(per_class, taught).max()}
            X = tp.signals
            for K in (8, 12, 16, 24):
                cluster = KMeans(K, n_init=5, random_state=0).fit_predict((X - X.mean(0)) / X.std(0))
                score = cluster_scores(tp._classes.log_z.view, cluster, K)
                margins[f"clusters K={K}"] = score[taught] - np.delete(score, taught).max()
                per_task = score[cls]  # q(ξ*) under this model alone: uniform prior, no null
                margins[f"q clusters K={K}"] = float(np.exp(per_task[goal] - np.logaddexp.reduce(per_task)))
            f.write(json.dumps(["table1-gaussian-6", "clusters", "replay", r, q100,
                                {k: round(float(v), 2) for k, v in margins.items()}]) + "\n")
            f.flush()


def trajectory(case: str, r: int, at: int) -> None:
    """At answer ``at`` of run r (the learner as it is): EM's score from theta^0 (the unambiguous
    steps, as the learner starts) and after 5, 20 and 200 iterations, for the taught task and
    the three the learner scores highest (scripts/em_trajectory.py's uncapped EM)."""
    from speech.source import DatabaseSource

    sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts"))
    from em_trajectory import score_trajectory

    config, source = _curve(case), DatabaseSource.from_dir(None, replay=True)
    learners = []
    goal = _history(replace(config, iterations=at), source, r, learners.append)[0]
    tp = learners[-1].posterior_
    ll = tp.log_likelihood()
    print(f"run {r}, answer {at}: taught task {goal}, q = {learners[-1].posterior()[goal]:.3f}")
    for k in dict.fromkeys([goal, *(int(k) for k in np.argsort(-ll)[:3])]):
        scores = score_trajectory(tp.signals, tp.hypothesis_z(k, learnt=True), 200, "unambiguous")
        print(f"  task {k}{' (taught)' if k == goal else ''}: from theta^0 {scores[0]:.1f}, after 5 "
              f"{scores[5]:.1f}, 20 {scores[20]:.1f}, 200 {scores[200]:.1f}")


def table(path: str) -> None:
    rows = [json.loads(line) for line in open(path)]
    runs = [r for r in rows if r[1] not in ("mixture", "clusters")]
    groups = {}
    for r in runs:
        groups.setdefault(tuple(r[:3]), []).append(r)
    print("| case | variant | mode | runs | median to 0.9 | mean q(100) | never above 0.9 | q(100) < 0.5 | a wrong task above 0.9 after 10 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (case, variant, mode), g in sorted(groups.items()):
        to, q100, wrong = (np.array([r[i] for r in g]) for i in (4, 5, 7))
        print(f"| {case} | {variant} | {mode} | {len(g)} | {np.median(to):g} | {q100.mean():.3f} | "
              f"{int(np.isinf(to).sum())} | {int((q100 < 0.5).sum())} | {int((wrong > 0.9).sum())} |")
    for r in (r for r in rows if r[1] == "mixture"):
        print(f"mixture, run {r[3]}: q(100) {r[4]:.3f}, taught task's margin (nats) {r[5]}")
    cl = [r for r in rows if r[1] == "clusters"]
    if cl:
        print(f"\nclusters, {len(cl)} histories: the taught task's margin over the best other class at answer 100 (nats)")
        print("| model | taught task first | margin: min / median | where q(100) < 0.5: taught task first |")
        print("|---|---|---|---|")
        for model in (k for k in cl[0][5] if not k.startswith("q ")):
            m = np.array([r[5][model] for r in cl])
            lost = np.array([r[4] < 0.5 for r in cl])
            print(f"| {model} | {int((m > 0).sum())} of {len(m)} | {m.min():.1f} / {np.median(m):.1f} | "
                  f"{int((m[lost] > 0).sum())} of {int(lost.sum())} |")
        print("\nmean q(ξ*) at 100: the learner " + f"{np.mean([r[4] for r in cl]):.3f}" + "".join(
            f"; {k[2:]} alone {np.mean([r[5][k] for r in cl]):.3f}" for k in cl[0][5] if k.startswith("q ")))


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from threadpoolctl import threadpool_limits

    what, *args = sys.argv[1:]
    clock = time.process_time()
    with threadpool_limits(1):
        {"closed": lambda c, f, n, t, o: closed(c, int(f), int(n), t, o),
         "replay": lambda c, f, n, o: replay(c, int(f), int(n), o),
         "mixture": lambda f, n, o: mixture(int(f), int(n), o),
         "trajectory": lambda c, r, a: trajectory(c, int(r), int(a)),
         "clusters": lambda f, n, o: clusters(int(f), int(n), o),
         "table": table}[what](*args)
    print(f"({time.process_time() - clock:.0f} CPU s)", file=sys.stderr)
