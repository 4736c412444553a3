"""The null hypothesis: the learnt signals mean nothing ("I can't tell yet").

Every task hypothesis comes in two versions: the learnt signals mean something (Algorithm 2's
score), or they mean nothing (one Gaussian for every learnt signal; known buttons and a frozen
reused model keep their meaning). The prior is ``null_prior`` on "they mean nothing", uniform
over tasks within each; q(xi) sums both versions. Without it, with words that all sound the
same the luckiest labelling of the noise could take q above 0.9 (docs/design.md).

A task's instruction model has more parameters than the one Gaussian and, fitted by EM, they
always explain some noise: the "mean something" score carries the Schwarz (BIC) penalty
1/2 k log n for them. It is the same for every task, so it changes nothing between tasks. The
null's own scores are :func:`learner.engines.gaussian.null_score` (batch) and
:class:`learner.posterior.prequential.PrequentialScore` (prequential).
"""

from __future__ import annotations

import numpy as np


def extra_parameters(classifier: str, n_meanings: int, dim: int, tied: bool = True) -> int:
    """How many more parameters a task's instruction model has than the null's one model."""
    if classifier != "gaussian":
        return (n_meanings - 1) * (dim + 1)           # a weight vector and bias per extra meaning
    per_meaning = dim if tied else dim + dim * (dim + 1) // 2
    return (n_meanings - 1) * per_meaning


def null_penalty(classifier: str, n_meanings: int, dim: int, n_signals: int, tied: bool = True,
                 n_fixed: int = 0) -> float:
    """The Schwarz (BIC) penalty 1/2 k log n of a task's k extra parameters, in nats.

    Only for the Gaussian, whose score is a density of the signals like the null's. SVM and
    logistic regression score p(z | n) / p(z), a ratio against "no meaning" (0) already, which
    gains at most log(1 / p(z)) per signal: a penalty counted in parameters would swamp it
    (measured: Fig. 4's SVM fell from q(200) = 0.97 to 0.18).

    With a reused session's ``n_fixed`` labelled signals the parameters are mostly known before
    the new signals arrive, and what the new ones pay is the Occam factor of what they add:
    1/2 k log((n_fixed + n) / n_fixed)."""
    if n_signals < 1 or classifier != "gaussian":
        return 0.0
    k = extra_parameters(classifier, n_meanings, dim, tied)
    if n_fixed:
        return 0.5 * k * np.log((n_fixed + n_signals) / n_fixed)
    return 0.5 * k * np.log(n_signals)


def joint(meaningful: np.ndarray, meaningless: np.ndarray, null_prior: float,
          with_null: bool) -> tuple[np.ndarray, np.ndarray]:
    """p(xi_k, the signals mean something) and p(xi_k, they mean nothing), normalised together,
    from the log scores of each task; without the null (``with_null`` False) the second is 0."""
    if not with_null:
        top = meaningful.max()
        if not np.isfinite(top):  # cannot happen: add_step refuses such a step
            raise ValueError("no task is possible")
        q = np.exp(meaningful - top)
        return q / q.sum(), np.zeros_like(q)
    a = meaningful + np.log1p(-null_prior)
    b = meaningless + np.log(null_prior)
    top = max(a.max(), b.max())
    qa, qb = np.exp(a - top), np.exp(b - top)
    total = qa.sum() + qb.sum()
    return qa / total, qb / total
