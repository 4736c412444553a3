"""The simulated teacher, and a synthetic signal source for tests and quick runs.

A *signal source* is anything with ``words`` (a tuple of names) and ``draw(word, rng)``
returning one recording of that word as a signal vector. :class:`SyntheticSource` draws from
one Gaussian cluster per word; ``speech.source.DatabaseSource`` draws real recordings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parlance.learner.frames import Frame, intended_meaning


class SyntheticSource:
    """One isotropic unit-variance Gaussian cluster per word in ``dim`` dimensions, with centres
    drawn at distance ``separation`` (in standard deviations) on average from each other."""

    def __init__(self, n_words: int = 24, separation: float = 4.0, dim: int = 20, seed: int = 0):
        self.n_words, self.separation, self.dim, self.seed = n_words, separation, dim, seed
        rng = np.random.default_rng(seed)
        # Two random unit-variance directions are sqrt(2 * dim) apart on average.
        self.centres = rng.normal(size=(n_words, dim)) * separation / np.sqrt(2 * dim)
        self.words = tuple(f"word{i:02d}" for i in range(n_words))
        self._index = {w: i for i, w in enumerate(self.words)}

    def draw(self, word: str, rng: np.random.Generator) -> np.ndarray:
        return self.centres[self._index[word]] + rng.normal(size=self.dim)


def assign_words(frame: Frame, words: tuple[str, ...], per_meaning: int,
                 rng: np.random.Generator) -> dict[str, tuple[str, ...]]:
    """The teacher's private vocabulary: ``per_meaning`` distinct words for each meaning."""
    needed = per_meaning * len(frame.meanings)
    if needed > len(words):
        raise ValueError(f"{needed} words are needed ({per_meaning} per meaning) but the source has {len(words)}")
    chosen = rng.choice(len(words), size=needed, replace=False)
    return {m: tuple(words[i] for i in chosen[k * per_meaning:(k + 1) * per_meaning])
            for k, m in enumerate(frame.meanings)}


@dataclass
class Answer:
    meaning: int            # what the teacher meant (after mistakes)
    word: str | None        # the word spoken, or None when a button was pressed
    signal: np.ndarray | None
    button: str | None


class SimulatedTeacher:
    """Teaches one goal in one frame, making a fraction ``mistakes`` of wrong answers.

    Each step it either presses the known button of its meaning (probability ``buttons``) or
    speaks one of the words assigned to that meaning, never both (the Fig. 8 protocol).
    """

    def __init__(self, frame: Frame, optimal_for_goal: np.ndarray, words: dict[str, tuple[str, ...]],
                 source, mistakes: float = 0.0, buttons: float = 0.0):
        self.frame, self.optimal_for_goal, self.words = frame, optimal_for_goal, words
        self.source, self.mistakes, self.buttons = source, mistakes, buttons

    def answer(self, state: int, action: int, next_state: int, rng: np.random.Generator) -> Answer:
        meaning = intended_meaning(self.frame, self.optimal_for_goal, state, action, next_state, rng)
        if rng.random() < self.mistakes:
            others = [j for j in range(len(self.frame.meanings)) if j != meaning]
            if self.frame.name == "guidance":  # a mistake names an action that is not optimal
                others = [j for j in others if not self.optimal_for_goal[next_state, j]] or others
            meaning = int(rng.choice(others))
        name = self.frame.meanings[meaning]
        if rng.random() < self.buttons:
            return Answer(meaning, None, None, name)
        word = self.words[name][int(rng.integers(len(self.words[name])))]
        return Answer(meaning, word, self.source.draw(word, rng), None)
