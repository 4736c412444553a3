"""Reusing a learnt instruction model for a new task (III-B.5).

A reused model is kept as the data it was fitted on (the old session's signals and the
meanings its best hypothesis gave them) plus the classifier's name: refitting on load gives
the same model for every classifier, and the data is plain JSON.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from parlance.learner.models import make_model


@dataclass
class ReusedModel:
    frame: str
    classifier: str
    signals: np.ndarray            # (n, D)
    weights: np.ndarray            # (n, M): p(meaning) of each signal under the old best hypothesis
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        self.signals = np.asarray(self.signals, dtype=float)
        self.weights = np.asarray(self.weights, dtype=float)
        if self.signals.ndim != 2 or self.weights.shape != (len(self.signals), self.weights.shape[-1]):
            raise ValueError("a reused model needs signals (n, D) and weights (n, M)")
        if len(self.signals) == 0:
            raise ValueError("a reused model needs at least one signal: the session had no words")
        self._model = make_model(self.classifier, **self.params).fit(self.signals, self.weights)

    def log_likelihood(self, X: np.ndarray) -> np.ndarray:
        """p(n | z, theta_frozen): the frozen model as a known signal source."""
        return self._model.log_likelihood(np.atleast_2d(X))

    def meaning_probabilities(self, X: np.ndarray) -> np.ndarray:
        """p(meaning | signal): which meaning the model gives a word, e.g. to show the teacher."""
        prior = np.maximum(self.weights.mean(axis=0), 1e-12)
        a = self.log_likelihood(X) + np.log(prior)
        a = np.exp(a - a.max(axis=1, keepdims=True))
        return a / a.sum(axis=1, keepdims=True)

    def to_dict(self) -> dict:
        return {"frame": self.frame, "classifier": self.classifier, "params": self.params,
                "signals": self.signals.tolist(), "weights": self.weights.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "ReusedModel":
        return cls(frame=d["frame"], classifier=d["classifier"], signals=np.array(d["signals"]),
                   weights=np.array(d["weights"]), params=dict(d.get("params", {})))
