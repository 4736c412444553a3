"""Equivalence classes (II-C): the steps, and the hypotheses that share one model.

Per step, every hypothesis falls in one of the frame's few codes (:mod:`learner.frames`), and
its z depends on it only through that code. Hypotheses whose codes agree on every step so far
label the steps alike, so they share one instruction model and one score: a *class*. Classes
only ever split (a new step's code can tell two members apart, never join two classes), so
every per-class array is reindexed by the parent of each new class, here and in the objects
that hold per-class state of their own (:meth:`Classes.on_split`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


class Columns:
    """A (rows, meanings, columns) array that grows by columns and is reindexed by rows."""

    def __init__(self, m: int):
        self.data = np.zeros((1, m, 16))
        self.n = 0

    def append(self, column: np.ndarray) -> None:
        if self.n == self.data.shape[2]:
            grown = np.zeros(self.data.shape[:2] + (2 * self.n,))
            grown[:, :, : self.n] = self.data
            self.data = grown
        self.data[:, :, self.n] = column
        self.n += 1

    def take(self, rows: np.ndarray) -> None:
        self.data = self.data[rows]

    @property
    def view(self) -> np.ndarray:
        return self.data[:, :, : self.n]


class Classes:
    """The answered steps, by class: each step's table of z times the known likelihoods (Eq. 6)
    for every code, each class's code at every step, log z of every learnt signal, and the
    evidence of the steps whose signal is not learnt (buttons alone, a frozen model's words).

    ``possible`` is False for a class that some step has ruled out (alpha = 0)."""

    def __init__(self, n_hypotheses: int, n_meanings: int, n_codes: int):
        self.n_meanings, self.n_codes = n_meanings, n_codes
        self.class_of = np.zeros(n_hypotheses, dtype=np.int64)
        self._codes = np.zeros((16, 1), dtype=np.int64)  # (capacity >= steps, classes): :attr:`codes`
        self.tables: list[np.ndarray] = []       # per step: z of every code, times p(d | z)
        self.known_rows: list[np.ndarray] = []   # per step: p(d | z) (buttons, a frozen model)
        self.learnt_steps: list[int] = []        # steps whose signal the model learns from
        self.log_z = Columns(n_meanings)         # (classes, M, learnt signals)
        self.log_other = np.zeros(1)             # per class: evidence of steps without a learnt signal
        self.possible = np.ones(1, bool)         # per class: no step has ruled it out (alpha = 0)
        self.learnt_buttons = np.zeros(1)        # per class: buttons' evidence on steps with a learnt signal
        self._followers: list[Callable[[np.ndarray], None]] = []

    @property
    def n_steps(self) -> int:
        return len(self.tables)

    @property
    def n_classes(self) -> int:
        return self._codes.shape[1]

    @property
    def codes(self) -> np.ndarray:
        """(steps, classes): each class's code at every step (rows grow in place, by doubling)."""
        return self._codes[: self.n_steps]

    @property
    def n_learnt(self) -> int:
        return self.log_z.n

    def on_split(self, take: Callable[[np.ndarray], None]) -> None:
        """Call ``take(parent)`` whenever the classes split: per-class state held elsewhere."""
        self._followers.append(take)

    def admits(self, table: np.ndarray, codes: np.ndarray) -> bool:
        """Whether some task stays possible after a step with this table and these codes."""
        return bool((self.possible[self.class_of] & (table[codes].sum(axis=1) > 0)).any())

    def add(self, table: np.ndarray, known_row: np.ndarray, codes: np.ndarray) -> np.ndarray:
        """Record one step (``codes``: every hypothesis's code) and return its z per class (C, M);
        then :meth:`learn` or :meth:`keep` says what its evidence is."""
        z = table[self._split(codes)]  # (classes, M)
        self.possible &= z.sum(axis=1) > 0
        self.tables.append(table)
        self.known_rows.append(known_row)
        return z

    def learn(self, z: np.ndarray) -> None:
        """The last step's signal is learnt: its z joins the EM's columns."""
        self.learnt_steps.append(self.n_steps - 1)
        with np.errstate(divide="ignore"):
            self.log_z.append(np.log(z))
        with np.errstate(divide="ignore"):  # 0 without a button
            self.learnt_buttons = self.learnt_buttons + np.log(z.sum(axis=1))

    def keep(self, z: np.ndarray) -> None:
        """The last step has no learnt signal: its evidence is known now, once for all."""
        with np.errstate(divide="ignore"):
            self.log_other = self.log_other + np.log(z.sum(axis=1))

    def step_rows(self, t: int) -> np.ndarray:
        """(classes, M): step ``t``'s z times the known likelihoods, for every class."""
        return self.tables[t][self.codes[t]]

    def hypothesis_rows(self, hypothesis: int) -> np.ndarray:
        """(steps, M): z times the known likelihoods of every step, for one hypothesis."""
        c = self.class_of[hypothesis]
        return np.stack([t[code] for t, code in zip(self.tables, self.codes[:, c])])

    def _split(self, codes: np.ndarray) -> np.ndarray:
        """Split the classes by the new step's ``codes`` and record each class's code there
        (returned): a new row of :attr:`codes`, written in place (no copy of the others)."""
        key = self.class_of * self.n_codes + codes
        uniq, inverse = np.unique(key, return_inverse=True)
        parent, code = uniq // self.n_codes, uniq % self.n_codes
        self.class_of = inverse.ravel()
        if len(parent) != self.n_classes or not np.array_equal(parent, np.arange(len(parent))):
            kept = np.empty((len(self._codes), len(parent)), dtype=np.int64)
            kept[: self.n_steps] = self.codes[:, parent]
            self._codes = kept
            self.log_other = self.log_other[parent]
            self.learnt_buttons = self.learnt_buttons[parent]
            self.possible = self.possible[parent]
            self.log_z.take(parent)
            for take in self._followers:
                take(parent)
        row = self.n_steps
        if row == len(self._codes):
            self._codes = np.vstack([self._codes, np.zeros_like(self._codes)])
        self._codes[row] = code
        return code
