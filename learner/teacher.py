"""The simulated teacher, and a synthetic signal source for tests and quick runs.

A *signal source* has ``words`` (a tuple of names) and either

* ``takes_of(word)``: the signals of a finite set of recordings, (n, dim), and ``replay`` (may a
  take be spoken again within a run); ``speech.source.DatabaseSource`` is one; or
* ``draw(word, rng)`` alone: a new signal at every call, as :class:`SyntheticSource` draws
  from one Gaussian cluster per word.

A teacher never says a word the same way twice, and replayed takes make the robot confidently
wrong (docs/design.md, "Replayed recordings defeat it"), so the simulated teacher speaks each
take of a finite source at most once a run (:class:`FreshTakes`) and stops with
:class:`OutOfTakes` rather than replay one, unless the source allows replays.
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


class OutOfTakes(ValueError):
    """The teacher has spoken every take of a word in this run and would have to replay one."""


class FreshTakes:
    """The takes of a finite source a teacher has not spoken yet, per word, drawn uniformly
    without replacement with the run's Generator (one ``integers`` call a draw, as a draw with
    replacement makes). A source without ``takes_of`` draws a new signal every time; a source
    with ``replay`` set is drawn with replacement (the simulation before issue 20)."""

    def __init__(self, source):
        self.source = source
        self._unspoken: dict[str, list[int]] = {}   # word -> indices of its takes not yet spoken
        self.finite = hasattr(source, "takes_of") and not getattr(source, "replay", False)

    def draw(self, word: str, rng: np.random.Generator) -> np.ndarray:
        if not self.finite:
            return self.source.draw(word, rng)
        takes = self.source.takes_of(word)
        unspoken = self._unspoken.setdefault(word, list(range(len(takes))))
        if not unspoken:
            raise OutOfTakes(
                f"the simulated teacher has said all {len(takes)} takes of '{word}' in this run and "
                "would have to replay one, which makes the robot confidently wrong (docs/design.md); "
                "use a source with more takes (the default simulation set has 300 a word) or allow "
                "replayed takes (--replay)")
        i = int(rng.integers(len(unspoken)))
        take, unspoken[i] = unspoken[i], unspoken[-1]    # swap-remove: O(1), order-independent
        unspoken.pop()
        return takes[take].copy()

    def copy(self) -> "FreshTakes":
        """The same takes left, drawn on independently (several second sessions of one teacher)."""
        twin = FreshTakes(self.source)
        twin._unspoken = {w: list(left) for w, left in self._unspoken.items()}
        return twin

    def spoken(self, word: str) -> int:
        """How many takes of ``word`` were spoken so far (0 for an endless source)."""
        if word not in self._unspoken:
            return 0
        return len(self.source.takes_of(word)) - len(self._unspoken[word])


@dataclass
class Answer:
    meaning: int            # what the teacher meant (after mistakes)
    word: str | None        # the word spoken, or None when a button was pressed
    signal: np.ndarray | None
    button: str | None
    mistake: bool = False   # the meaning contradicts the task (what the learner may flag)


class SimulatedTeacher:
    """Teaches one goal in one frame, making a fraction ``mistakes`` of wrong answers.

    Each step it either presses the known button of its meaning (probability ``buttons``) or
    speaks one of the words assigned to that meaning, never both (the Fig. 8 protocol), in a
    take it has not spoken before (``takes``: the :class:`FreshTakes` to draw from, shared with
    an earlier session of the same teacher; default: new ones on ``source``).
    """

    def __init__(self, frame: Frame, optimal_for_goal: np.ndarray, words: dict[str, tuple[str, ...]],
                 source, mistakes: float = 0.0, buttons: float = 0.0, takes: FreshTakes | None = None):
        self.frame, self.optimal_for_goal, self.words = frame, optimal_for_goal, words
        self.source, self.mistakes, self.buttons = source, mistakes, buttons
        self.takes = FreshTakes(source) if takes is None else takes

    def answer(self, state: int, action: int, next_state: int, rng: np.random.Generator) -> Answer:
        meaning = intended_meaning(self.frame, self.optimal_for_goal, state, action, next_state, rng)
        if rng.random() < self.mistakes:
            others = [j for j in range(len(self.frame.meanings)) if j != meaning]
            if self.frame.name == "guidance":  # a mistake names an action that is not optimal
                others = [j for j in others if not self.optimal_for_goal[next_state, j]] or others
            meaning = int(rng.choice(others))
        name = self.frame.meanings[meaning]
        if self.frame.name == "feedback":   # 0: correct, for an optimal action
            mistake = meaning != (0 if self.optimal_for_goal[state, action] else 1)
        else:                               # a guidance word names an action in the next state
            mistake = not self.optimal_for_goal[next_state, meaning]
        if rng.random() < self.buttons:
            return Answer(meaning, None, None, name, mistake)
        word = self.words[name][int(rng.integers(len(self.words[name])))]
        return Answer(meaning, word, self.takes.draw(word, rng), None, mistake)
