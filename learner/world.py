"""The pick-and-place world of the paper (III-A.1), fully tabulated."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

ACTIONS = ("left", "right", "grasp", "release")
LEFT, RIGHT, GRASP, RELEASE = range(4)
COLOURS = ("red", "green", "blue")
N_POSITIONS = 4
MAX_HEIGHT = 2


@dataclass(frozen=True)
class State:
    """A readable state: arm position 0..3, the held cube (or None), four stacks bottom-up."""

    arm: int
    held: str | None
    stacks: tuple[tuple[str, ...], ...]

    def render(self) -> str:
        """One line, e.g. ``arm@1 holding blue | red,green | - | - | -``."""
        hand = f"holding {self.held}" if self.held else "empty"
        piles = " | ".join(",".join(s) if s else "-" for s in self.stacks)
        return f"arm@{self.arm} {hand} | {piles}"

    def to_dict(self) -> dict:
        return {"arm": self.arm, "held": self.held, "stacks": [list(s) for s in self.stacks]}


def _arrangements() -> list[tuple[str | None, tuple[tuple[str, ...], ...]]]:
    """Every placement of the three cubes: at most one held, stacks at most two high."""
    out = []
    for held in (None, *COLOURS):
        free = [c for c in COLOURS if c != held]
        # Assign each free cube a position, then every order within each position.
        for positions in itertools.product(range(N_POSITIONS), repeat=len(free)):
            piles: list[list[str]] = [[] for _ in range(N_POSITIONS)]
            for cube, p in zip(free, positions):
                piles[p].append(cube)
            if any(len(p) > MAX_HEIGHT for p in piles):
                continue
            for orders in itertools.product(*(itertools.permutations(p) for p in piles)):
                out.append((held, tuple(orders)))
    return sorted(set(out), key=lambda a: (a[0] or "", a[1]))


class World:
    """An arm over four positions in a row with three distinguishable cubes (624 states).

    Observation: a state index ``s`` in ``0..623``; ``decode(s)`` gives the readable
    :class:`State` (arm position, held cube, stacks bottom-up). ``s = arrangement * 4 + arm``.

    Actions (``ACTIONS``, in this order): 0 ``left`` moves the arm one position left, 1 ``right``
    one position right (no wrap-around), 2 ``grasp`` takes the top cube of the stack under the
    arm, 3 ``release`` puts the held cube on top of that stack. An action that cannot be done
    fails and leaves the state unchanged: rotating past position 0 or 3, grasping with a full
    gripper or over an empty position, releasing with an empty gripper or onto a stack of two.

    There is no reward here: a task (a goal state) lives in :mod:`learner.planning`.

    ``next_state[s, a]`` is the whole transition table; ``succeeds[s, a]`` says whether the
    action changed the state. Both are read-only.
    """

    n_actions = len(ACTIONS)

    def __init__(self) -> None:
        self._arrangements = _arrangements()
        self._index = {a: i for i, a in enumerate(self._arrangements)}
        self.n_states = len(self._arrangements) * N_POSITIONS
        table = np.empty((self.n_states, self.n_actions), dtype=np.int64)
        for s in range(self.n_states):
            for a in range(self.n_actions):
                table[s, a] = self.encode(self._step(self.decode(s), a))
        table.setflags(write=False)
        self.next_state = table
        self.succeeds = table != np.arange(self.n_states)[:, None]
        self.succeeds.setflags(write=False)

    def decode(self, index: int) -> State:
        if not 0 <= int(index) < self.n_states:
            raise ValueError(f"state index {index} is outside 0..{self.n_states - 1}")
        held, stacks = self._arrangements[int(index) // N_POSITIONS]
        return State(arm=int(index) % N_POSITIONS, held=held, stacks=stacks)

    def encode(self, state: State) -> int:
        key = (state.held, tuple(tuple(s) for s in state.stacks))
        if key not in self._index or not 0 <= state.arm < N_POSITIONS:
            raise ValueError(f"not a state of this world: {state}")
        return self._index[key] * N_POSITIONS + state.arm

    def render(self, index: int) -> str:
        return self.decode(index).render()

    @staticmethod
    def _step(state: State, action: int) -> State:
        arm, held, stacks = state.arm, state.held, [list(s) for s in state.stacks]
        if action == LEFT and arm > 0:
            arm -= 1
        elif action == RIGHT and arm < N_POSITIONS - 1:
            arm += 1
        elif action == GRASP and held is None and stacks[arm]:
            held = stacks[arm].pop()
        elif action == RELEASE and held is not None and len(stacks[arm]) < MAX_HEIGHT:
            stacks[arm].append(held)
            held = None
        return State(arm, held, tuple(tuple(s) for s in stacks))


@lru_cache(maxsize=1)
def default_world() -> World:
    """The world is immutable, so one instance per process serves everyone."""
    return World()
