"""The learners of the sessions being taught, kept in memory, and the per-session locks.

A session's belief is a pure function of its stored steps, so a learner can be dropped at
any time and rebuilt by replaying them. Replay only observes the steps and asks for the
posterior once at the end: the default learner runs EM lazily in ``posterior()``, so a
replay costs one EM per equivalence class, not one per stored step.

Several servers can share one database (PostgreSQL), so a session may be answered, or an
answer withdrawn, through another process: a learner is served only if it has observed exactly
the stored steps, which `stamp` tells apart by their count and the time of the latest (an
undone and re-answered step has another time); otherwise it is replayed.

The cache is bounded by memory (the learners' arrays), not by a count: a session with a
long history costs more than a fresh one, and a fixed count either thrashes or overflows.
"""

from __future__ import annotations

import sys
import threading
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from parlance.learner.separation import STALL_WINDOW
from parlance.server.settings import LEARNER_MEMORY_BYTES
from parlance.sessions import SessionNotFound, SessionRecord, SessionStore
from parlance.speech.params import N_BASE

DEFAULT_MEMORY_BYTES = LEARNER_MEMORY_BYTES
MEASURE_EVERY = 8
"""Steps between two measurements of a learner being taught (a step adds ~20 kB at most)."""


def learner_nbytes(learner) -> int:
    """The bytes of the arrays a learner holds, less those every learner shares (the world's
    tables and the planner's optimal actions, which are cached once per process)."""
    shared = {id(getattr(learner, "optimal", None)), id(getattr(learner, "world", None))}
    world = getattr(learner, "world", None)
    if world is not None:
        shared.update(id(v) for v in vars(world).values())
    seen: set[int] = set(shared)
    total = 0
    stack = [learner]
    while stack:
        obj = stack.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            total += obj.nbytes
        elif isinstance(obj, dict):
            stack.extend(obj.values())
        elif isinstance(obj, (list, tuple, set, frozenset)):
            stack.extend(obj)
        elif isinstance(obj, (int, float, str, bytes, bool, type(None))):
            total += sys.getsizeof(obj) if isinstance(obj, bytes) else 0
        elif hasattr(obj, "__dict__") and not isinstance(obj, type) and not callable(obj):
            stack.extend(vars(obj).values())
    return total


def stamp(record: SessionRecord) -> tuple[int, float | None]:
    """What identifies a session's stored steps: how many, and when the latest was answered."""
    return record.step, record.last_answered


class LearnerCache:
    """Learners by session id, least recently used first out once their arrays pass
    ``max_bytes`` (the one in use is never evicted). ``factory(record, reused)`` builds an
    empty learner for a session; the store gives its steps to replay."""

    def __init__(self, store: SessionStore, factory: Callable, reused_model: Callable,
                 max_bytes: int = DEFAULT_MEMORY_BYTES):
        self.store = store
        self.factory = factory
        self.reused_model = reused_model
        self.max_bytes = int(max_bytes)
        self._learners: OrderedDict[str, object] = OrderedDict()
        self._sizes: dict[str, int] = {}
        self._stamps: dict[str, tuple] = {}
        self._guard = threading.Lock()
        self.replays = 0
        """Learners rebuilt from the store so far (a measure of thrashing)."""

    def __len__(self) -> int:
        with self._guard:
            return len(self._learners)

    @property
    def nbytes(self) -> int:
        with self._guard:
            return sum(self._sizes.values())

    def get(self, record: SessionRecord):
        """The session's learner, up to date with its stored steps (call under its lock). A
        learner behind by steps answered through another server observes just those; one
        whose steps are no longer all stored (an answer undone there) is replayed."""
        with self._guard:
            learner = self._learners.get(record.id)
            if learner is not None:
                self._learners.move_to_end(record.id)
            seen = self._stamps.get(record.id)
        if learner is not None and seen == stamp(record) and learner.n_steps == record.step:
            return learner
        steps = []
        if learner is not None and seen is not None and seen[0] == learner.n_steps < record.step:
            steps = self.store.steps(record.id, since=max(seen[0] - 1, 0))
            if seen[0] > 0:  # the latest step it saw is still stored as it saw it
                if steps and steps[0].n == seen[0] - 1 and steps[0].time == seen[1]:
                    steps = steps[1:]
                else:
                    learner = None
        else:
            learner = None
        rebuilt = learner is None
        if learner is None:
            reused = None
            if record.reused_model_id is not None:
                reused = self.reused_model(self.store.model(record.reused_model_id)["model"])
            learner = self.factory(record, reused)
            steps = self.store.steps(record.id)
            self.replays += 1
        # a rebuilt learner records its belief for the stall guard only where the guard reads it
        traced_from = len(steps) - STALL_WINDOW if rebuilt else 0
        for i, s in enumerate(steps):
            try:
                learner.observe(s.previous_state, s.action, s.state, signal=s.signal,
                                button=s.button, trace=i >= traced_from)
            except ValueError as exc:  # a step this learner cannot take: the file is damaged
                raise self.store.unreadable(record.id, f"step {s.n}: {exc}") from exc
        if steps:
            seen = (learner.n_steps, steps[-1].time)
        elif learner.n_steps == 0:
            seen = (0, None)
        self.put(record.id, learner, seen)
        return learner

    def put(self, session_id: str, learner, steps_stamp: tuple) -> None:
        """Keep ``learner``, which has observed the steps ``steps_stamp`` identifies."""
        size = learner_nbytes(learner)
        with self._guard:
            self._stamps[session_id] = steps_stamp
            self._learners[session_id] = learner
            self._learners.move_to_end(session_id)
            self._sizes[session_id] = size
            total = sum(self._sizes.values())
            while total > self.max_bytes and len(self._learners) > 1:
                old, _ = self._learners.popitem(last=False)
                total -= self._sizes.pop(old)
                self._stamps.pop(old, None)

    def touch(self, session_id: str, learner, answered_at: float) -> None:
        """After a learner observed the answer stored as answered at ``answered_at`` (its
        arrays grew): re-measured every `MEASURE_EVERY` steps (walking its arrays costs ~1 ms,
        a fifth of a short step)."""
        steps_stamp = (learner.n_steps, answered_at)
        if learner.n_steps % MEASURE_EVERY == 0 or session_id not in self._sizes:
            self.put(session_id, learner, steps_stamp)
        else:
            with self._guard:
                if session_id in self._learners:
                    self._learners.move_to_end(session_id)
                    self._stamps[session_id] = steps_stamp

    def forget(self, session_id: str) -> None:
        with self._guard:
            self._learners.pop(session_id, None)
            self._sizes.pop(session_id, None)
            self._stamps.pop(session_id, None)


class SessionLocks:
    """One lock per existing session, so that its steps are answered one at a time. A lock
    is made only for a session the store has: asking for an unknown id allocates nothing."""

    def __init__(self, store: SessionStore):
        self.store = store
        self._locks: dict[str, threading.Lock] = {}
        self._guard = threading.Lock()

    def __len__(self) -> int:
        with self._guard:
            return len(self._locks)

    def __call__(self, session_id: str) -> threading.Lock:
        with self._guard:
            lock = self._locks.get(session_id)
        if lock is not None:
            return lock
        if not self.store.exists(session_id):
            raise SessionNotFound(session_id)
        with self._guard:
            return self._locks.setdefault(session_id, threading.Lock())

    def drop(self, session_id: str) -> None:
        """After the session is deleted."""
        with self._guard:
            self._locks.pop(session_id, None)


def warm_up_learners() -> None:
    """Pay the learner's one-off costs (imports, first calls, planning tables) at start-up, so
    that the first teacher's first answer is as fast as the rest: two steps in each frame, and
    with the frame inferred."""
    from parlance.learner.agent import AUTO
    from parlance.learner.posterior import reliability
    from parlance.learner.frames import FRAMES
    from parlance.server.teaching.factory import make_learner
    from parlance.server.teaching.views import buttons_of

    reliability.warm_up()   # the report's compiled loops
    rng = np.random.default_rng(0)
    for frame in (*FRAMES, AUTO):
        learner = make_learner(frame, "both", None)
        state = 0
        for _ in range(2):
            action = learner.choose_action(state, rng)
            nxt = int(learner.world.next_state[state, action])
            learner.observe(state, action, nxt, signal=rng.normal(size=N_BASE),
                            button=buttons_of(frame)[0])
            learner.posterior()
            learner.step_meanings()
            state = nxt
