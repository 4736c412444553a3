"""Plain records that cross the boundary of `sessions`: what is stored, as Python values."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pending:
    """The step the robot has performed and the teacher has not answered yet:
    from ``previous_state`` the robot did ``action`` and is now in ``state``."""

    previous_state: int
    action: int
    state: int


@dataclass(frozen=True)
class SessionRecord:
    id: str
    name: str
    frame: str
    modality: str
    seed: int
    start_state: int
    secret_goal: int | None
    reused_from: str | None
    reused_model_id: int | None
    step: int
    """Number of answered steps; the pending step is step number ``step``."""
    pending: Pending
    shows: int
    """How many times the robot was asked to "show me" (seeds the action after each show)."""
    created: float
    updated: float
    action_selection: str | None = None
    """How the robot chooses its actions (a name of `learner.selection.STRATEGIES`); None for
    sessions stored before it was a choice, which used "egreedy"."""
    owner: int | None = None
    """The account (`sessions.accounts.User.id`) it belongs to; None only in a file migrated
    from schema 2 before its first account was made."""
    last_answered: float | None = None
    """When the latest answered step was answered (None before the first): with ``step``, what
    tells a server that the session was answered, or an answer undone, through another one."""


@dataclass(frozen=True)
class NewStep:
    """An answer to the pending step, as the service hands it to the store."""

    n: int
    previous_state: int
    action: int
    state: int
    button: str | None
    signal: np.ndarray | None
    audio: bytes | None
    audio_type: str | None
    time: float
    confidence: float
    """The learner's top goal probability after this step (for the history plot)."""
    secret_p: float | None
    """The posterior probability of the secret goal after this step (None without one)."""


@dataclass(frozen=True)
class StepRecord:
    """An answered step as read back (the recording itself is fetched separately)."""

    n: int
    previous_state: int
    action: int
    state: int
    button: str | None
    signal: np.ndarray | None
    has_audio: bool
    audio_type: str | None
    time: float
    confidence: float
    secret_p: float | None
