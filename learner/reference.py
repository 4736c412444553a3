"""The plain reference: Algorithm 2 as a loop over every hypothesis, refitting from scratch.

This is how the original code works (every classifier refitted every step). It is slow and
obviously correct; the tests and ``parlance bench learner`` compare the vectorised
:class:`learner.posterior.TaskPosterior` with it.
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from learner.em import fit_em, normalise
from learner.frames import Frame, known_signal_likelihood
from learner.models import make_model


def reference_log_likelihood(optimal: np.ndarray, frame: Frame, steps: list[tuple],
                             classifier: str = "gaussian", em: str = "full", score: str = "batch",
                             alpha: float = 0.1, button_error: float = 0.1,
                             model_params: dict | None = None, tol: float = 1e-4,
                             max_iter: int = 20) -> np.ndarray:
    """log L_k for every hypothesis; ``steps`` are ``(state, action, next_state, signal, button)``."""
    table = frame.code_table(alpha)
    words = [i for i, st in enumerate(steps) if st[3] is not None]
    X = np.array([steps[i][3] for i in words], dtype=float)
    out = np.empty(optimal.shape[0])
    for k in range(optimal.shape[0]):
        z = np.empty((len(steps), len(frame.meanings)))
        for i, (s, a, s2, _, button) in enumerate(steps):
            code = frame.codes(optimal[k : k + 1], s, a, s2)[0]
            z[i] = table[code]
            if button is not None:
                z[i] *= known_signal_likelihood(frame, button, button_error)
        other = [i for i in range(len(steps)) if i not in set(words)]
        total = float(np.log(z[other].sum(axis=1)).sum())
        if words and score == "batch":
            _, _, ev = fit_em(make_model(classifier, **(model_params or {})), X, z[words],
                              em=em, tol=tol, max_iter=max_iter)
            total += ev
        elif words:  # prequential: each signal scored by the one-step model of those before it
            for t in range(1, len(words)):
                model = make_model(classifier, **(model_params or {}))
                model.fit(X[:t], normalise(z[words[:t]]))
                ll = model.log_likelihood(X[t : t + 1])[0]
                with np.errstate(divide="ignore"):
                    total += float(logsumexp(ll + np.log(z[words[t]])))
        out[k] = total
    return out
