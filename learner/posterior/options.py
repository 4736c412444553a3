"""The task posterior's options, checked once, before anything is built."""

from __future__ import annotations

from parlance.learner.engines import gaussian
from parlance.learner.models import make_model

SCORES = ("batch", "prequential", "units")
EM_OPTIONS = ("full", "none")


def check_options(*, em: str, score: str, start: str, alpha: float, button_error: float,
                  classifier: str, known, fixed, max_iter: int, null_prior: float,
                  learn_reliability: bool) -> None:
    """Raise ValueError with a message a person understands for any option out of range."""
    if em not in EM_OPTIONS:
        raise ValueError(f"unknown EM option '{em}': use 'full' or 'none'")
    if score not in SCORES:
        raise ValueError(f"unknown score '{score}': use {', '.join(SCORES)}")
    if start not in gaussian.STARTS:
        raise ValueError(f"unknown EM start '{start}': use {' or '.join(gaussian.STARTS)}")
    if not 0.0 <= alpha < 0.5:
        raise ValueError(f"alpha must be in [0, 0.5), got {alpha}")
    if not 0.0 <= button_error < 0.5:
        raise ValueError(f"button_error must be in [0, 0.5), got {button_error}")
    if score != "batch" and (classifier != "gaussian" or em != "none"):
        raise ValueError(f"the {score} score is defined for the Gaussian model with em='none'")
    if score == "units" and fixed is not None:
        raise ValueError("the units score does not adapt a reused model (reuse it frozen)")
    if known is not None and fixed is not None:
        raise ValueError("a reused model is either frozen (known) or adapted (fixed), not both")
    if max_iter < 0:
        raise ValueError(f"max_iter must be at least 0, got {max_iter}")
    if not 0.0 < null_prior < 1.0:
        raise ValueError(f"null_prior must be in (0, 1), got {null_prior}")
    if learn_reliability and score != "batch":
        raise ValueError("the learnt reliability is defined for the batch score")
    if learn_reliability and not (alpha > 0 and button_error > 0):
        raise ValueError("a learnt reliability needs alpha > 0 and button_error > 0: they are "
                         "its priors' means")
    make_model(classifier)  # fail early on an unknown name
