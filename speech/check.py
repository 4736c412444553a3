"""How separable the words of a speech database are, as the learner would see them.

A Gaussian classifier (the paper's Gaussian Bayesian classifier, III-A.4: one mean per word,
equal priors) evaluated by stratified k-fold cross-validation. Its words share one covariance,
as the learner's instruction model does by default (`learner/models/gaussian.py`, tied): the
check then measures what the learner can tell apart. A covariance per word is reported beside
it (`accuracy_own_covariance`): with ~6 training takes of a word in 20 dimensions each is
mostly shrinkage, and it underrates real speakers (docs/speech.md). Covariances are Ledoit-Wolf
shrinkage estimates, because a raw sample covariance of so few takes would be singular.
"""

from __future__ import annotations

import numpy as np

SUBSETS = {
    "yes/no": ("yes", "no"),
    "left/right/grasp/release": ("left", "right", "grasp", "release"),
}
FOLDS = 5


class GaussianWords:
    """Gaussian per word: fit(X, y) -> self; predict(X) -> most likely word. ``tied``: one
    covariance shared by all words (the within-word scatter), else one per word."""

    def __init__(self, tied: bool = True):
        self.tied = tied

    def fit(self, X: np.ndarray, y: np.ndarray) -> "GaussianWords":
        from sklearn.covariance import LedoitWolf

        self.classes_ = np.unique(y)
        self.means_, self.precisions_, self.log_dets_ = [], [], []
        if self.tied:
            self.means_ = [X[y == c].mean(axis=0) for c in self.classes_]
            residuals = X - np.stack(self.means_)[np.searchsorted(self.classes_, y)]
            est = LedoitWolf(assume_centered=True).fit(residuals)
            log_det = np.linalg.slogdet(est.covariance_)[1]
            self.precisions_ = [est.precision_] * len(self.classes_)
            self.log_dets_ = [log_det] * len(self.classes_)
            return self
        for c in self.classes_:
            est = LedoitWolf().fit(X[y == c])
            self.means_.append(est.location_)
            self.precisions_.append(est.precision_)
            self.log_dets_.append(np.linalg.slogdet(est.covariance_)[1])
        return self

    def score_samples(self, X: np.ndarray) -> np.ndarray:
        """(samples, words) log-likelihoods, up to a shared constant."""
        cols = []
        for mean, prec, log_det in zip(self.means_, self.precisions_, self.log_dets_):
            d = X - mean
            cols.append(-0.5 * (np.einsum("ij,jk,ik->i", d, prec, d) + log_det))
        return np.stack(cols, axis=1)

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.classes_[np.argmax(self.score_samples(X), axis=1)]


def cross_validated_predictions(signals: dict[str, np.ndarray], seed: int = 0, make=GaussianWords):
    """(true labels, predicted labels) over all takes, each predicted by a classifier
    ``make()`` (fit(X, y) -> self, predict(X)) trained on the other folds."""
    from sklearn.model_selection import StratifiedKFold

    words = sorted(signals)
    X = np.concatenate([signals[w] for w in words])
    y = np.concatenate([[w] * len(signals[w]) for w in words])
    folds = min(FOLDS, min(len(signals[w]) for w in words))
    if folds < 2:
        raise ValueError("every word needs at least 2 takes to cross-validate")
    predicted = np.empty_like(y)
    for train, test in StratifiedKFold(folds, shuffle=True, random_state=seed).split(X, y):
        predicted[test] = make().fit(X[train], y[train]).predict(X[test])
    return y, predicted


def cross_validated_accuracy(signals: dict[str, np.ndarray], seed: int = 0, make=GaussianWords) -> float:
    y, predicted = cross_validated_predictions(signals, seed, make)
    return float(np.mean(y == predicted))


def own_covariances() -> GaussianWords:
    """The paper's III-A.4 classifier: a covariance per word."""
    return GaussianWords(tied=False)

def separability(signals: dict[str, np.ndarray], seed: int = 0) -> dict:
    """{"accuracy": over all words, "accuracy_own_covariance": the same with a covariance per
    word, "per_word": {word: accuracy}, "subsets": {"yes/no": ..., "left/right/grasp/release":
    ...} (classifiers trained on the subset's words only; present when all its words are)}."""
    y, predicted = cross_validated_predictions(signals, seed)
    report = {
        "accuracy": float(np.mean(y == predicted)),
        "accuracy_own_covariance": cross_validated_accuracy(signals, seed, own_covariances),
        "per_word": {w: float(np.mean(predicted[y == w] == w)) for w in sorted(signals)},
        "subsets": {},
    }
    for name, words in SUBSETS.items():
        if all(w in signals for w in words):
            report["subsets"][name] = cross_validated_accuracy({w: signals[w] for w in words}, seed)
    return report


def within_between(signals: dict[str, np.ndarray]) -> tuple[float, float]:
    """Mean Euclidean distance between signals of two takes of the same word, and of two
    different words: the raw margin the classifier works with."""
    words = sorted(signals)
    X = np.concatenate([signals[w] for w in words])
    y = np.concatenate([[i] * len(signals[w]) for i, w in enumerate(words)])
    d = np.linalg.norm(X[:, None] - X[None], axis=-1)
    same = y[:, None] == y[None]
    off = ~np.eye(len(X), dtype=bool)
    return float(d[same & off].mean()), float(d[~same].mean())


def speaker_dirs(root) -> dict:
    """{speaker: folder}. A database (DIR/<word>/<take>) is one speaker named after DIR; a
    development set (DIR/<speaker>/<word>/<take>: no audio directly in its word-level folders,
    only sub-folders) is one speaker per sub-folder."""
    import pathlib

    from parlance.speech.errors import DatabaseError

    root = pathlib.Path(root)
    if not root.is_dir():
        raise DatabaseError(f"The speech database {root} does not exist or is not a folder.")
    children = sorted(p for p in root.iterdir() if p.is_dir())
    nested = children and all(
        any(q.is_dir() for q in c.iterdir()) and not any(q.is_file() for q in c.iterdir())
        for c in children
    )
    return {c.name: c for c in children} if nested else {root.name: root}


def check_database(path, extractor, seeds: int = 1, also: dict | None = None) -> dict:
    """`separability` and `within_between` of one speaker's database, with its size, the
    extraction time per recording (no cache) and the skipped takes. With seeds > 1, also the
    accuracy for each of cross-validation seeds 0..seeds-1 (`accuracy_by_seed`): one take is
    0.005 of a 192-take speaker, and the split alone moves the accuracy by about that. ``also``
    ({key: classifier factory}): each one's accuracy (seed 0) as ``report[key]``."""
    import time

    from parlance.speech.database import SpeechDatabase

    db = SpeechDatabase(path, extractor, cache=False)
    start = time.perf_counter()
    loaded = db.load()
    elapsed = time.perf_counter() - start
    n = sum(len(s) for s in loaded.signals.values())
    report = separability(loaded.signals)
    if seeds > 1:
        report["accuracy_by_seed"] = [report["accuracy"]] + [
            cross_validated_accuracy(loaded.signals, seed) for seed in range(1, seeds)]
    for key, make in (also or {}).items():
        report[key] = cross_validated_accuracy(loaded.signals, 0, make)
    within, between = within_between(loaded.signals)
    report.update(
        database=str(db.path), words=len(loaded.signals), recordings=n,
        extraction_ms_per_recording=1000 * elapsed / n,
        within=within, between=between, within_between_ratio=within / between,
        skipped=[s.as_json() for s in loaded.skipped],
    )
    return report
