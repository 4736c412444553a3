"""Instruction models p(n | z, theta) (II-A, III-A.4), one small protocol for all, one model a file.

Every model is configured in ``__init__``, learns in ``fit(X, W)`` from soft labels ``W``
(weights per signal and meaning: the EM weights) and answers ``log_likelihood(X)``: the log of
p(n_i | z = j, theta) per signal and meaning, up to a constant per signal.

A constant per signal never changes the comparison between task hypotheses: every hypothesis
scores the same signals, so the constant multiplies every likelihood L_k = prod_i ... by the
same factor prod_i c(n_i), which the normalisation of q cancels. That is what lets the
discriminative models use p(z | n) / p(z) = p(n | z) / p(n) as their likelihood.

- :mod:`~learner.models.gaussian`: the paper's Gaussian classifier (tied, shrunk covariance).
- :mod:`~learner.models.svm`: an RBF SVM with Platt's probabilities.
- :mod:`~learner.models.logistic`: logistic regression.
- :mod:`~learner.models.discriminative`: what the last two share (hard labels in, p(z|n)/p(z) out).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from parlance.learner.models.gaussian import (GaussianModel, gaussian_log_density, gaussian_log_prior,
                                     gaussian_params, gaussian_prior)
from parlance.learner.models.logistic import LogisticModel
from parlance.learner.models.svm import SVMModel, platt_sigmoid


class InstructionModel(Protocol):
    def fit(self, X: np.ndarray, W: np.ndarray) -> "InstructionModel": ...

    def log_likelihood(self, X: np.ndarray) -> np.ndarray: ...

    def log_prior(self) -> float:
        """log p(theta) of the fitted parameters (0 for models fitted by plain likelihood)."""
        ...


CLASSIFIERS = {"gaussian": GaussianModel, "svm": SVMModel, "logreg": LogisticModel}


def make_model(name: str, **params) -> InstructionModel:
    try:
        return CLASSIFIERS[name](**params)
    except KeyError:
        raise ValueError(f"unknown classifier '{name}': use one of {', '.join(CLASSIFIERS)}") from None


__all__ = ["InstructionModel", "CLASSIFIERS", "make_model", "GaussianModel", "SVMModel",
           "LogisticModel", "gaussian_prior", "gaussian_params", "gaussian_log_prior",
           "gaussian_log_density", "platt_sigmoid"]
