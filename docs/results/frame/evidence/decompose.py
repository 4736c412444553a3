"""Why a feedback hypothesis outscores the guidance ones for a guidance teacher: the scores of
the true (goal, guidance) and the top wrong (task', feedback) taken apart at given answers, on
the steps record.py stored (the learner replayed on them: its belief is the run's).

    python docs/results/frame/evidence/decompose.py steps.npz [KAPPA0 ...]

Per hypothesis: the plug-in score (fitted log-likelihood + log prior, what EM maximises), the
Schwarz penalty, the null, and the Bayesian evidence of learner.engines.evidence (Cheeseman-
Stutz, proper NIW prior, kappa0 given) against its exact null; and the z's: the mean of
log max_j z_ij (what the labels cost at best) and EM's labels' entropy.
"""

from __future__ import annotations

import sys

import numpy as np

from parlance.learner.agent import Learner
from parlance.learner.engines import evidence
from parlance.learner.models import gaussian_prior
from parlance.learner.posterior import null_penalty

sys.path.insert(0, __import__("os").path.dirname(__file__))
from record import config_of  # noqa: E402


def replay(sas, signals, t):
    learner = Learner(config_of().learner)
    for (s, a, s2), x in zip(sas[:t], signals[:t]):
        learner.observe(int(s), int(a), int(s2), x, None)
    return learner


def parts(tp, k, prior):
    c = tp.class_of[k]
    X = tp.signals
    n, d = X.shape
    pen = null_penalty("gaussian", tp.n_meanings, d, n, True)
    score = tp.log_likelihood()[k]
    null = tp.null_log_likelihood()[k]
    W = tp.em_weights()[c][None]
    log_z = np.log(tp.hypothesis_z(k, learnt=True)).T[None]
    cs = evidence.cheeseman_stutz(X, log_z, W, prior)[0]
    # hard labels: the labelled evidence at argmax W and log z of those labels
    hard = np.zeros_like(W)
    hard[0, W[0].argmax(axis=0), np.arange(n)] = 1.0
    with np.errstate(divide="ignore"):
        hard_ev = evidence.tied_log_marginal(X, hard, prior)[0] + (hard * log_z).sum()
    zmax = np.log(np.exp(log_z[0]).max(axis=0)).mean()
    ent = -(np.where(W[0] > 0, W[0] * np.log(W[0]), 0)).sum(axis=0).mean()
    counts = np.round(W[0].sum(axis=1), 1)
    return dict(plugin=score + pen, penalty=pen, meaningful=score, null=null,
                cs=cs, hard=hard_ev, zmax=zmax, entropy=ent, counts=counts)


def main(argv):
    d = np.load(argv[0])
    kappas = [float(a) for a in argv[1:]] or [1.0]
    runs = sorted({int(k[1:].split("_")[0]) for k in d.files})
    for r in runs:
        goal, top, q_top = int(d[f"r{r}_goal"]), d[f"r{r}_top"], d[f"r{r}_q_top"]
        first = next(t for t in range(len(top)) if top[t] != goal and q_top[t] >= 0.9) + 1
        for t in (first - 6, first, first + 6):
            learner = replay(d[f"r{r}_sas"], d[f"r{r}_signals"], t)
            q = learner.posterior()
            wrong = int(np.argmax(q)) if int(np.argmax(q)) != goal else int(top[first - 1])
            fb, gd = learner.frames.by_frame["feedback"], learner.frames.by_frame["guidance"]
            X = gd.signals
            centre, cov = gaussian_prior(X)
            print(f"run {r} answer {t} (first confident {first}) n={len(X)} goal {goal} wrong {wrong} "
                  f"q(goal)={q[goal]:.3g} q(wrong)={q[wrong]:.3g} q(guidance)="
                  f"{learner.frame_probabilities()['guidance']:.3g}")
            for kappa0 in kappas:
                prior = evidence.default_prior(centre, cov, kappa0)
                null_ev = evidence.null_log_evidence(X, prior)
                for name, tp, k in (("true/guidance", gd, goal), ("wrong/feedback", fb, wrong),
                                    ("wrong/guidance", gd, wrong), ("true/feedback", fb, goal)):
                    p = parts(tp, k, prior)
                    print(f"  k0={kappa0:<5g} {name:15s} plugin-null {p['plugin'] - p['null']:8.1f} "
                          f"pen {p['penalty']:6.1f} BIC-score-null {p['meaningful'] - p['null']:8.1f} | "
                          f"CS-null {p['cs'] - null_ev:8.1f} hard-null {p['hard'] - null_ev:8.1f} | "
                          f"<log max z> {p['zmax']:.3f} H(W) {p['entropy']:.3f} N_j {p['counts']}")


if __name__ == "__main__":
    main(sys.argv[1:])
